"""The paper's runs as measurements of the claims tier, and the numbers of its comparison table as
claims.

Every `drilljax.studies.paper.runs` run, ensemble, fixed point and linear model is a `Measurement` named
``paper.KEY``; every claim of `drilljax.studies.paper.claims.CLAIMS` gives the record one to three claims (a
value; an ensemble's mean with its standard error and number of starts; a pair of values), under
the claim's own id. `comparison_rows` rebuilds `drilljax.studies.paper.reproduce.compare`'s table from the
record, which is how ``docs/paper-comparison.md`` quotes it.
"""

from __future__ import annotations

import math

from drilljax.studies.paper import claims as paper_claims
from drilljax.studies.paper import runs as paper
from drilljax.studies.paper.reproduce import (
    command,
    comparison_row,
    ensemble_summary,
    modal_summary,
    run_overrides,
    steady_summary,
)
from drilljax.studies.tier.record import Claim, Estimate, Measurement, Variant
from drilljax.studies.tier.runner import case_of, run_summary, start_of, to_host

# Measurements too long for the default test run (`pytest -m slow` re-measures them); each has a
# shorter counterpart in CI (`CI_COUNTERPARTS`).
SLOW = {"rob-clearance"}
TOPIC = {"rob": "rob", "da": "da", "st": "da", "long": "long", "kxy": "kxy"}


def _topic(key: str) -> str:
    return TOPIC.get(key.split("-")[0], "modal")


def _run(r: paper.Run) -> Measurement:
    def fn(v: Variant) -> dict:
        case = case_of(r.case, run_overrides(r, False), v)
        y0 = start_of(case, v, None if r.ensemble is None else 0, paper.ENSEMBLE_SEED)
        return run_summary(case, y0)

    return Measurement(f"paper.{r.key}", fn, "transient", "ci", _topic(r.key), command(r), r.label)


def _ensemble(e: paper.Ensemble) -> Measurement:
    from drilljax.design.sweep import sweep

    def fn(v: Variant) -> dict:
        case = case_of(e.case, run_overrides(e, False), v)
        ds = sweep(case, {e.axis: list(e.values)}, ensemble=e.members, seed=paper.ENSEMBLE_SEED, progress=False)
        return ensemble_summary(ds)

    tier = "slow" if e.key in SLOW else "ci"
    return Measurement(f"paper.{e.key}", fn, "ensemble", tier, _topic(e.key), command(e), e.label)


def _steady(r: paper.SteadyRun) -> Measurement:
    from drilljax.analysis.steady import steady_metrics

    def fn(v: Variant) -> dict:
        return steady_summary(to_host(steady_metrics(case_of(r.case, r.overrides, v))))

    return Measurement(f"paper.{r.key}", fn, "linear", "ci", "rob", command(r), r.label)


def _modal(r: paper.ModalRun) -> Measurement:
    def fn(v: Variant) -> dict:
        return modal_summary(case_of(r.case, r.overrides, v), r.rpm)

    return Measurement(f"paper.{r.key}", fn, "linear", "ci", "modal", command(r), r.label)


MEASUREMENTS = ([_run(r) for r in paper.RUNS] + [_ensemble(e) for e in paper.ENSEMBLES]
                + [_steady(r) for r in paper.STEADY_RUNS] + [_modal(r) for r in paper.MODAL_RUNS])
KEYS = {m.name.removeprefix("paper."): m.name for m in MEASUREMENTS}


def _strings(obj, seen=None) -> set[str]:
    """The string constants a claim's measure function (and the closures it holds) refers to."""
    seen = set() if seen is None else seen
    if id(obj) in seen:
        return set()
    seen.add(id(obj))
    out = set()
    codes = [getattr(obj, "__code__", None)]
    while codes:  # the function's code and the code objects nested in it (comprehensions)
        code = codes.pop()
        if code is not None:
            out |= {c for c in code.co_consts if isinstance(c, str)}
            codes += [c for c in code.co_consts if hasattr(c, "co_consts")]
    for cell in getattr(obj, "__closure__", None) or ():
        v = cell.cell_contents
        out |= {v} if isinstance(v, str) else _strings(v, seen) if callable(v) else set()
    return out


def _needs(c: paper_claims.Claim) -> tuple[str, ...]:
    keys = sorted(k for k in _strings(c.measure) if k in KEYS)
    if not keys:
        raise ValueError(f"claim {c.id}: its measure names no run of drilljax.studies.paper.runs")
    return tuple(KEYS[k] for k in keys)


def _reader(c: paper_claims.Claim, part: str):
    def read(results):
        value = c.measure({k: results[name] for k, name in KEYS.items() if name in results})
        if c.kind in ("mean", "paired"):
            mean, se, n = value
            return {"": Estimate(mean, se), ".stderr": Estimate(se, se / math.sqrt(2 * (n - 1))),
                    ".starts": int(n)}[part]
        if c.kind == "exceeds":
            return float(value[{"": 0, ".versus": 1}[part]])
        if c.kind == "trend":
            if value is None:
                raise ValueError(f"claim {c.id}: the runs give no value")
            return bool(value)
        return float(value)

    return read


PARTS = {"value": ("",), "trend": ("",), "exceeds": ("", ".versus"), "mean": ("", ".stderr", ".starts"),
         "paired": ("", ".stderr", ".starts")}


def _claims() -> list[Claim]:
    out = []
    for c in paper_claims.CLAIMS:
        needs = _needs(c)
        for part in PARTS[c.kind]:
            text = {"": c.text, ".versus": f"{c.text}: the run it is compared with",
                    ".stderr": f"{c.text}: standard error", ".starts": f"{c.text}: starts"}[part]
            unit = "" if part == ".starts" else c.unit
            out.append(Claim(c.id + part, text, unit, needs, _reader(c, part)))
    return out


CLAIMS = _claims()


def recorded_value(c: paper_claims.Claim, record: dict[str, dict]):
    """What `c.measure` gave when the record was made, from the record's entries of `c`."""
    v = {part: record[c.id + part]["value"] for part in PARTS[c.kind]}
    if c.kind == "exceeds":
        return v[""], v[".versus"]
    if c.kind in ("mean", "paired"):
        return v[""], v[".stderr"], v[".starts"]
    return v[""]


def comparison_rows(record: dict[str, dict]) -> list[dict]:
    """The rows of `drilljax.studies.paper.reproduce.compare` for every paper claim, from the record's values."""
    return [comparison_row(c, recorded_value(c, record)) for c in paper_claims.CLAIMS]


__all__ = ["CLAIMS", "MEASUREMENTS", "comparison_rows", "recorded_value"]
