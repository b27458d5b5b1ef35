"""Sweep grids: axes of case values (``KEY=LO:HI:N`` or ``KEY=V1,V2,...``), checked against the
case schema and at every corner of the grid box before anything runs. Plain Python (no JAX), so
that the command line reports a bad grid at once. Every problem is a `SweepError` whose message is
one line naming the key."""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

from drilljax.errors import CaseError, SweepError
from drilljax.io.casefile import (
    all_keys,
    apply_override,
    check_duration,
    check_value,
    read_case_dict,
    resolve,
    schema_at,
    suggest,
    to_toml,
)
from drilljax.io.schema import ARRAY_TABLES, NAMED_TABLES, Key

# Sweep methods (`drilljax.design.sweep.METHODS`) and whether an ensemble of random starts means
# anything for them: a steady state does not depend on the start.
RANDOM_START = {"transient": True, "steady": False}


@dataclass(frozen=True)
class Axis:
    """One grid axis: a case key and its values (SI), with the key's unit once checked."""

    key: str
    values: tuple[float, ...]
    unit: str = ""

    @classmethod
    def range(cls, key: str, lo: float, hi: float, n: int) -> Axis:
        """``n`` evenly spaced values from `lo` to `hi` (``n = 1``: `lo`)."""
        step = (hi - lo) / (n - 1) if n > 1 else 0.0
        return cls(key, tuple(hi if i == n - 1 and n > 1 else lo + i * step for i in range(n)))

    @property
    def size(self) -> int:
        return len(self.values)


def _number(key: str, name: str, p: str) -> float:
    try:
        v = float(p)
    except ValueError:
        raise SweepError(f"--grid {key}: {name} {p.strip()!r} is not a number") from None
    if not math.isfinite(v):
        raise SweepError(f"--grid {key}: {name} must be finite, got {p.strip()}")
    return v


def parse_grid(text: str) -> Axis:
    """Parse ``KEY=LO:HI:N`` (LO < HI, N >= 1; N = 1 means LO) or ``KEY=V1,V2,...`` (those
    values, in that order, each once)."""
    form = "must read KEY=LO:HI:N or KEY=V1,V2,..."
    if "=" not in text:
        raise SweepError(f"--grid {text}: {form}")
    key, spec = (s.strip() for s in text.split("=", 1))
    if key and ":" not in spec:
        values = [_number(key, "value", p) for p in spec.split(",")]
        if len(set(values)) != len(values):
            raise SweepError(f"--grid {key}: values must differ, got {spec}")
        return Axis(key, tuple(values))
    parts = spec.split(":")
    if not key or len(parts) != 3:
        raise SweepError(f"--grid {text}: {form}")
    lo, hi = (_number(key, name, p) for name, p in zip(("LO", "HI"), parts[:2], strict=True))
    try:
        n = int(parts[2])
    except ValueError:
        raise SweepError(f"--grid {key}: N must be an integer, got {parts[2].strip()!r}") from None
    if n < 1:
        raise SweepError(f"--grid {key}: N must be at least 1, got {n}")
    if not lo < hi:
        raise SweepError(f"--grid {key}: LO must be smaller than HI, got {lo:g} >= {hi:g}")
    return Axis.range(key, lo, hi, n)


def as_axes(grid) -> list[Axis]:
    """The `Axis` list of a grid given as ``{key: values}``, or as a list of `Axis` or
    ``"KEY=..."`` strings."""
    if isinstance(grid, Mapping):
        axes = []
        for k, vals in grid.items():
            vals = [vals] if isinstance(vals, (int, float)) else list(vals)
            axes.append(Axis(k, tuple(float(v) for v in vals)))
    else:
        axes = [parse_grid(a) if isinstance(a, str) else a for a in grid]
    if not axes:
        raise SweepError("--grid: give at least one axis KEY=LO:HI:N or KEY=V1,V2,...")
    seen = set()
    for a in axes:
        if a.key in seen:
            raise SweepError(f"--grid {a.key}: given more than once")
        seen.add(a.key)
        if a.size < 1:
            raise SweepError(f"--grid {a.key}: no values")
    return axes


def check_axis(axis: Axis, resolved: dict | None = None) -> Axis:
    """Check that `axis` names a float of the case schema that is not fixed when the case is built
    (`Key.static`), a table entry that `resolved` (the resolved case dict, if given) has, and
    admissible values (finite, within the key's bounds); returns it with its unit."""
    key = axis.key
    parts = key.split(".")
    spec = schema_at(parts)
    if parts[0] in ARRAY_TABLES or parts[:2] == ["impactors", "stations"]:
        table = ".".join(parts[:2]) if parts[0] == "impactors" else parts[0]
        raise SweepError(f"--grid {key}: {table} is an array of tables, whose entries --grid cannot "
                         "name; sweep the case file's values with one --set per run")
    if not isinstance(spec, Key):
        raise SweepError(f"--grid {key}: unknown key{suggest(key, all_keys(resolved))}")
    if spec.kind == "floats":
        raise SweepError(f"--grid {key}: a list of numbers, which --grid cannot sweep; set it with --set "
                         "(one sweep per list)")
    if spec.kind != "float":
        raise SweepError(f"--grid {key}: not a number ({spec.kind}); only float values can be swept")
    if spec.static:
        raise SweepError(f"--grid {key}: fixed when the case is built (it shapes the program), "
                         "so it cannot be swept; set it with --set")
    if resolved is not None and parts[0] in NAMED_TABLES and parts[1] not in resolved[parts[0]]:
        names = list(resolved[parts[0]])
        raise SweepError(f"--grid {key}: the case has no {parts[0][:-1]} {parts[1]!r}"
                         f"{suggest(parts[1], names)} (it has {', '.join(names)})")
    for v in axis.values:
        try:
            check_value(key, spec, v)
        except CaseError as e:
            raise SweepError(f"--grid {e}") from None
    return Axis(key, axis.values, spec.unit)


def check_corners(raw: dict, axes: Sequence[Axis]) -> None:
    """Validate the case at every corner of the grid box (e.g. an inner diameter swept past
    the outer one) with the case-file checks; `raw` is the case dict before validation."""
    ends = [sorted({min(a.values), max(a.values)}) for a in axes]
    corners = itertools.product(*ends) if len(axes) <= 10 else (
        tuple(v if i == j else a.values[0] for j, a in enumerate(axes)) for i in range(len(axes)) for v in ends[i])
    for corner in corners:
        d = raw
        try:
            for a, v in zip(axes, corner, strict=True):
                d = apply_override(d, f"{a.key}={v!r}")
            resolve(d)
        except CaseError as e:
            at = ", ".join(f"{a.key}={v:g}" for a, v in zip(axes, corner, strict=True))
            raise SweepError(f"--grid: the design {at} is invalid: {e}") from None


def check_run_duration(duration, save_rate: float) -> float:
    """A sweep's ``--duration`` as a float, or a `SweepError` (`drilljax.io.casefile.check_duration`)."""
    try:
        return check_duration(duration, save_rate, "--duration")
    except CaseError as e:
        raise SweepError(str(e)) from None


def checkpoint_dir(out) -> Path:
    """Where a sweep writing `out` keeps its finished chunks until it is done: ``OUT.partial/``
    (`drilljax.design.checkpoint`)."""
    return Path(str(out) + ".partial")


def check_options(method: str, ensemble: int | None, chunk: int | None) -> None:
    """Check a sweep's method, ensemble size and chunk size (`drilljax.design.sweep.sweep`)."""
    if method not in RANDOM_START:
        raise SweepError(f"--method: unknown method {method!r}; choose from {', '.join(RANDOM_START)}")
    if ensemble is not None and (isinstance(ensemble, bool) or int(ensemble) != ensemble or ensemble < 1):
        raise SweepError(f"--ensemble: must be a positive integer, got {ensemble}")
    if ensemble is not None and not RANDOM_START[method]:
        raise SweepError(f"--ensemble: the {method} method does not depend on the start; leave --ensemble out")
    if chunk is not None and (isinstance(chunk, bool) or int(chunk) != chunk or chunk < 1):
        raise SweepError(f"--chunk: must be a positive integer, got {chunk}")


@dataclass(frozen=True)
class SweepInput:
    """A sweep's checked input: the resolved case dict (its duration and window set), the checked
    axes, and the case as TOML (stored in the dataset's attributes)."""

    resolved: dict
    axes: tuple[Axis, ...]
    case_toml: str


def prepare(source, overrides: Sequence[str], grid: Sequence[str], duration: float | None = None) -> SweepInput:
    """Read the case with its ``KEY=VALUE`` overrides, set ``simulation.duration`` (shortening
    the window to fit), parse the grid and check it against the case; raises `CaseError` or
    `SweepError` (one line) before anything is computed or written."""
    axes = as_axes(grid)  # syntax first: a malformed --grid is reported before the case is read
    raw = read_case_dict(source)
    for o in overrides:
        raw = apply_override(raw, o)
    if duration is not None:
        sim = resolve(raw)["simulation"]
        duration = check_run_duration(duration, sim["save_rate"])
        raw = {**raw, "simulation": {**raw.get("simulation", {}), "duration": duration,
                                     "window": min(sim["window"], duration)}}
    resolved = resolve(raw)
    axes = tuple(check_axis(a, resolved) for a in axes)
    check_corners(raw, axes)
    return SweepInput(resolved, axes, to_toml(resolved))
