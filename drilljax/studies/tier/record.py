"""The claims record: every simulated number the documentation states, how it is measured, and
the tolerance within which CI must measure it again.

A **measurement** (`Measurement`) is a named function that runs drilljax and returns a nested
dict of numbers and flags; a **claim** (`Claim`) is one number read from one or more
measurements. The record (``docs/claims.toml``, written by this module, read by the tests) holds
each claim's value, the commit at which it was measured, its uncertainty and how that was
measured, and the resulting tolerance. The documents quote a claim with a marker right before
the number, ``<!--c ID-->14.3``, invisible when the Markdown is rendered; a test checks that
every marked number is the recorded value rounded as shown, and the claims tier re-measures the
values (`check`).

Uncertainty, by the kind of measurement:

- ``transient``: the measurement is repeated under `TRANSIENT_VARIANTS`, tighter solver
  tolerances and round-off-sized perturbations of the initial state. For a settled, regular
  motion they move a number by the solver's error; for chaotic motion each variant is a fresh
  draw of where the motion lands, so their spread is the run-to-run spread that a different
  rounding (another CPU, another XLA) would give.
- ``linear``: modal and fixed-point results, repeated under `LINEAR_VARIANTS` (a finer pipe mesh,
  a larger modal basis): the discretisation's convergence bound.
- ``ensemble``: means over random starts carry their standard error from the measurement itself.

In every case the recorded uncertainty ``u`` is the root-mean-square difference between a
re-measurement and the record (for variants, ``RMS(x_i - x_0)``; for an ensemble mean of
standard error ``s``, ``sqrt(2) s``: two independent ensembles), and the tolerance is
``K u`` (`K_TRANSIENT` for transient variants, `K_SIGMA` otherwise; the entry records its
``k``). A flag (a yes/no claim) must come out the same; the record notes whether every
variant agreed.

```bash
python -m drilljax.studies.tier list                # measurements and their claims
python -m drilljax.studies.tier measure NAME ...    # record them (values, uncertainty)
python -m drilljax.studies.tier check NAME ...      # re-measure and compare with the record
```
"""

from __future__ import annotations

import dataclasses
import math
import os
import re
import subprocess
import time
import tomllib
from collections.abc import Callable
from pathlib import Path
from typing import NamedTuple

import numpy as np
import tomli_w

ROOT = Path(__file__).resolve().parents[3]
RECORD = ROOT / "docs" / "claims.toml"
DOCUMENTS = ("README.md", "docs/*.md", "optimize/README.md")
FORMAT = 1
# Tolerance in units of the recorded uncertainty u (the RMS difference of a re-measurement from
# the record), set so that a fresh draw fails by chance with a two-sided probability of
# CHANCE = 0.25 %. From n variants the ratio of a new difference to u is Student t with n degrees
# of freedom: K_TRANSIENT = t(3) quantile (the three transient variants), K_SIGMA = t(6)
# quantile ~ 5 for an ensemble's standard error (its starts) and the linear variants, whose
# differences are a convergence bound, not draws. The variants of a regular motion differ by
# the solver's error alone, so there K is a multiple of that error.
CHANCE = 0.0025
K_SIGMA = 5.0
K_TRANSIENT = 9.46  # scipy.stats.t.ppf(1 - CHANCE / 2, 3) = 9.4649
# A number whose variants all agree to the last bit still rounds differently from one LAPACK or
# XLA build to another: relative round-off of float64 accumulated over the solves
# (condition numbers up to ~1e6 times eps ~ 2e-16).
ROUND_OFF = 1e-10
# A time simulation rounds differently on another CPU: paper.da-none's amplitude at D (10 s, a
# regular stick-slip cycle) came out 14.616246367822 mm on the recording VM and 14.616246361457
# mm in CI, at the same commit: a relative difference of 4.4e-10, the floor of a transient's u.
CROSS_BUILD = 4.4e-10
MARKER = re.compile(r"<!--c ([A-Za-z0-9_.:/+-]+)-->\s*([-+]?\d+(?:\.\d+)?(?:e[-+]?\d+)?)")


@dataclasses.dataclass(frozen=True)
class Variant:
    """A re-measurement of every case of a measurement: the solver's `rtol` and `atol` times
    `tol` (and its step budget over `tol`), the first section's (the pipe's) elements times
    `pipe_mesh`, the modal basis times `modes`, and a perturbation `nudge` of the initial state (m,
    added to every impactor's lateral position, or to the string's lateral modal coordinates where
    there are no impactors)."""

    name: str
    tol: float = 1.0
    nudge: float = 0.0
    pipe_mesh: int = 1
    modes: float = 1.0

    def apply(self, resolved: dict) -> dict:
        """A resolved case dict (`drilljax.load_case_dict`) with this variant's changes, as a new dict."""
        d = {**resolved, "sections": {k: dict(v) for k, v in resolved["sections"].items()},
             "simulation": dict(resolved["simulation"])}
        sim = d["simulation"]
        sim["rtol"], sim["atol"] = sim["rtol"] * self.tol, sim["atol"] * self.tol
        # A fifth-order solve takes about tol^(-1/5) times the steps; the budget grows by 1/tol.
        sim["max_steps"] = int(round(sim["max_steps"] / self.tol))
        d["sections"][next(iter(d["sections"]))]["elements"] *= self.pipe_mesh
        for k in ("lateral_modes", "torsional_modes"):
            sim[k] = int(round(self.modes * sim[k]))
        return d


BASE = Variant("base")
TRANSIENT_VARIANTS = (
    Variant("rtol / 10", tol=0.1),
    Variant("start + 1 nm", nudge=1e-9),
    Variant("start - 1 nm", nudge=-1e-9),
)
LINEAR_VARIANTS = (Variant("pipe mesh x 2", pipe_mesh=2), Variant("modes x 1.5", modes=1.5))
KINDS = {"transient": TRANSIENT_VARIANTS, "linear": LINEAR_VARIANTS, "ensemble": ()}


class Estimate(NamedTuple):
    """A reading with its own standard error: an ensemble's mean, or the standard error itself."""

    value: float
    stderr: float


@dataclasses.dataclass(frozen=True)
class Measurement:
    """``fn(variant) -> nested dict`` of numbers and flags (JSON-ready).

    `kind` chooses the variants (module docstring); `tier` ``"ci"`` is re-measured by the
    default test run, ``"slow"`` by ``pytest -m slow`` only; `topic` groups measurements into
    test files; `command` says how to run the same thing by hand."""

    name: str
    fn: Callable[[Variant], dict]
    kind: str
    tier: str
    topic: str
    command: str
    doc: str = ""
    # Absolute floor of a claim's u (in the claim's unit) where the variants cannot move the
    # measurement and its numbers are differences of transients (validation.convergence).
    floor: float = 0.0

    def __post_init__(self):
        if self.kind not in KINDS or self.tier not in ("ci", "slow"):
            raise ValueError(f"measurement {self.name}: kind {self.kind!r}, tier {self.tier!r}")


@dataclasses.dataclass(frozen=True)
class Claim:
    """A number (or flag) read from the results of `needs` (measurement names) by `read`
    (``results -> value``, with ``results[name]`` the nested dict of measurement ``name``): a
    float, an `Estimate` (a float with its standard error), a bool or an int (exact).
    `ci` names the claim that CI measures in its place where this one's measurements are slow."""

    id: str
    text: str
    unit: str
    needs: tuple[str, ...]
    read: Callable[[dict], object]
    ci: str | None = None


def at(name: str, path: str, scale: float = 1.0) -> Callable[[dict], object]:
    """A `Claim.read` that takes ``results[name]`` at the dotted `path` (times `scale`): a dict
    key may itself hold dots (``widths.0.5.max_re``: the longest key that matches is taken), a
    list entry is taken by its index."""

    def read(results):
        x, parts = results[name], path.split(".")
        while parts:
            if isinstance(x, dict):
                n = next((n for n in range(len(parts), 0, -1) if ".".join(parts[:n]) in x), None)
                if n is None:
                    raise KeyError(f"{name}: no {'.'.join(parts)} in {sorted(x)}")
                x, parts = x[".".join(parts[:n])], parts[n:]
            else:
                x, parts = x[int(parts[0])], parts[1:]
        return x if isinstance(x, (bool, int)) else float(x) * scale

    return read


def git_commit() -> str:
    try:
        out = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"], capture_output=True,
                             text=True, check=True).stdout.strip()
        dirty = subprocess.run(["git", "-C", str(ROOT), "status", "--porcelain", "--untracked-files=no"],
                               capture_output=True, text=True, check=True).stdout.strip()
        return out + ("+" if dirty else "")
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def _value(x):
    """A claim's reading as ``(value, standard error or None)``: a flag as ``(bool, None)``, an
    int as ``(int, None)``."""
    if isinstance(x, Estimate):
        return float(x.value), float(x.stderr)
    if isinstance(x, (bool, np.bool_)):
        return bool(x), None
    if isinstance(x, (int, np.integer)):
        return int(x), None
    return float(x), None


# --- the record ------------------------------------------------------------------------------------


def load_record(path: Path = RECORD) -> dict[str, dict]:
    """``{claim id: entry}`` of the record file (empty if there is none)."""
    if not path.exists():
        return {}
    data = tomllib.loads(path.read_text())
    if data.get("format") != FORMAT:
        raise ValueError(f"{path}: record format {data.get('format')!r}, expected {FORMAT}")
    return {c["id"]: c for c in data.get("claim", [])}


def save_record(entries: dict[str, dict], path: Path = RECORD) -> None:
    header = ("# The claims record: every simulated number that README.md, docs/ and optimize/README.md state.\n"
              "# Written by `python -m drilljax.studies.tier measure`; do not edit by hand. Each entry: the\n"
              "# value, its unit, the measurements that give it and the command that runs them, the commit at\n"
              "# which it was recorded, its uncertainty u (the RMS difference of a re-measurement from the\n"
              "# record) and how that was measured, and the tolerance k u within which CI must find it\n"
              "# (drilljax/studies/tier/record.py says how k is chosen).\n")
    body = tomli_w.dumps({"format": FORMAT, "chance": CHANCE,
                          "claim": [entries[k] for k in sorted(entries)]})
    tmp = path.with_suffix(f".{os.getpid()}.tmp")  # processes measuring side by side each write whole files
    tmp.write_text(header + body)
    tmp.replace(path)


# --- measuring -------------------------------------------------------------------------------------


def run_measurement(m: Measurement, variants: bool = True) -> dict:
    """``{variant name: results}`` of a measurement: the base run, and with `variants` its kind's
    re-measurements; also the wall time of the base run under ``"__seconds__"``."""
    t = time.perf_counter()
    out = {BASE.name: m.fn(BASE)}
    seconds = time.perf_counter() - t
    if variants:
        for v in KINDS[m.kind]:
            out[v.name] = m.fn(v)
    return out | {"__seconds__": seconds}


def assess(claim: Claim, measurements: dict[str, Measurement], runs: dict[str, dict]) -> dict:
    """The record entry of `claim` from `runs` (measurement name -> `run_measurement` output)."""
    base = {n: runs[n][BASE.name] for n in claim.needs}
    value, stderr = _value(claim.read(base))
    kinds = {measurements[n].kind for n in claim.needs}
    entry = dict(id=claim.id, text=claim.text, unit=claim.unit, needs=list(claim.needs),
                 command=" ; ".join(measurements[n].command for n in claim.needs),
                 tier="slow" if any(measurements[n].tier == "slow" for n in claim.needs) else "ci")
    if claim.ci:
        entry["ci"] = claim.ci
    if isinstance(value, (bool, int)) and not isinstance(value, float):
        names = sorted({v for n in claim.needs for v in runs[n] if v != BASE.name and not v.startswith("__")})
        agree = [_value(claim.read({n: runs[n].get(v, runs[n][BASE.name]) for n in claim.needs}))[0] == value
                 for v in names]
        what = "a flag" if isinstance(value, bool) else "a count"
        return entry | dict(value=value, uncertainty_from=f"{what}, exact: every one of {len(names)} variants agrees"
                            if all(agree) else f"{what}, exact: {agree.count(False)} of {len(names)} variants disagree")
    k = K_SIGMA
    if stderr is not None:
        u, how = math.sqrt(2.0) * stderr, "ensemble: sqrt(2) x the standard error over random starts"
    else:
        variants = [v for v in (KINDS[k] for k in kinds) for v in v]
        names = sorted({v.name for v in variants})
        diffs = []
        for name in names:
            x = claim.read({n: runs[n].get(name, runs[n][BASE.name]) for n in claim.needs})
            diffs.append(_value(x)[0] - value)
        diffs = np.asarray(diffs, dtype=float)
        u = float(np.sqrt(np.mean(diffs**2))) if diffs.size else 0.0
        how = f"{'/'.join(sorted(kinds))}: RMS change under " + ", ".join(names)
        k = K_TRANSIENT if "transient" in kinds else K_SIGMA
        rel = CROSS_BUILD if "transient" in kinds else ROUND_OFF
        floor = max([rel * abs(value)] + [measurements[n].floor for n in claim.needs])
        if u < floor:
            u, how = floor, how + (f" (below the round-off floor {rel:g} x |value|)" if floor == rel * abs(value)
                                   else f" (below the measurement's round-off floor {floor:g} {claim.unit})")
        elif u == 0.0:  # the value is 0 and so is every variant (no impacts, say): exact
            how += " (exact: every one gives 0)"
    if not math.isfinite(value):
        raise ValueError(f"claim {claim.id}: the measured value is {value}")
    return entry | dict(value=value, uncertainty=u, uncertainty_from=how, k=k, tolerance=k * u)


def compare(entry: dict, measured) -> str | None:
    """``None`` if `measured` (a claim's reading) agrees with its record `entry`, else why not."""
    value, _ = _value(measured)
    if isinstance(entry["value"], (bool, int)) and not isinstance(entry["value"], float):
        return None if value == entry["value"] else f"recorded {entry['value']}, measured {value}"
    if not (isinstance(value, float) and math.isfinite(value)):
        return f"recorded {entry['value']:.6g} {entry['unit']}, measured {value}"
    if abs(value - entry["value"]) <= entry["tolerance"]:
        return None
    off = (f"off by {abs(value - entry['value']) / entry['uncertainty']:.1f} u" if entry["uncertainty"] > 0
           else "the record is exact")
    return (f"recorded {entry['value']:.6g} {entry['unit']} (tolerance {entry['tolerance']:.3g}), measured "
            f"{value:.6g}: {off}")


# --- the documents ---------------------------------------------------------------------------------


def documents() -> list[Path]:
    out = []
    for pattern in DOCUMENTS:
        out += sorted(ROOT.glob(pattern))
    return out


def quotes() -> list[tuple[str, int, str, str]]:
    """Every marked number in the documents: ``(file, line, claim id, number as written)``."""
    out = []
    for path in documents():
        for i, line in enumerate(path.read_text().splitlines(), 1):
            out += [(str(path.relative_to(ROOT)), i, m[1], m[2]) for m in MARKER.finditer(line)]
    return out


def where_quoted(claim_id: str) -> list[str]:
    return [f"{f}:{n}" for f, n, c, _ in quotes() if c == claim_id]


def shown_as(value: float, written: str) -> bool:
    """Whether `written` is `value` rounded to the digits `written` shows (``14.3`` for 14.296;
    ``+2.1`` for 2.07; ``5.2e3`` for 5170)."""
    mant, _, exp = written.lower().partition("e")
    decimals = len(mant.split(".")[1]) if "." in mant else 0
    scale = 10.0 ** int(exp) if exp else 1.0
    return round(value / scale, decimals) == round(float(mant), decimals)


def written_as(value: float, like: str) -> str:
    """`value` written with the digits, exponent and sign style of `like` (the inverse of `shown_as`)."""
    mant, _, exp = like.lower().partition("e")
    decimals = len(mant.split(".")[1]) if "." in mant else 0
    scale = 10.0 ** int(exp) if exp else 1.0
    text = f"{value / scale:.{decimals}f}" + (f"e{exp}" if exp else "")
    return ("+" + text) if like.startswith("+") and value >= 0 else text
