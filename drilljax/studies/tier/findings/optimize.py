"""The optimisation studies' results (topic "optimize"): the designs `optimize/` found, kept in
``optimize/results.toml``, re-verified here by a second implementation of the studies'
independent re-simulation: fresh random starts (seed ``study seed + 1000003``, the scripts'),
tolerances / 10, the smoothing widths gap, sliding and angular halved, 32 / 8 modes; every design
from the same starts, and the paired differences ``best - other`` with their standard errors.

CI re-verifies each design on the first few of those starts (`CI_STARTS`); the slow tier on all
of them, the figures ``optimize/README.md`` states. That each study, run again, still meets its
requirement is a slow test (``tests/test_optimize.py``), not a claim: it states no number.
"""

from __future__ import annotations

import tomllib

import numpy as np

from drilljax.design.objectives import objective
from drilljax.io.casefile import load_case_dict
from drilljax.model.build import build
from drilljax.simulation.metrics import amplitude, bit_speed_stats, rms_radius
from drilljax.simulation.simulate import check, simulate
from drilljax.studies.tier.findings.common import mean_estimate, measure_command
from drilljax.studies.tier.record import ROOT, Claim, Measurement, Variant
from drilljax.studies.tier.runner import start_of

RESULTS = ROOT / "optimize" / "results.toml"
CI_STARTS = 2  # each a run of every design (and, in a robust study, at each of its operating points)
VERIFY_SEED_OFFSET = 1000003  # the scripts' verification seed is their training seed plus this


def results() -> dict:
    """The studies' recorded designs and verification settings (``optimize/results.toml``)."""
    return tomllib.loads(RESULTS.read_text()) if RESULTS.exists() else {}


def verification_case(study: dict, design: list[str], v: Variant, value: float | None = None):
    robust = [] if value is None else [f"{study['robust_key']}={value!r}"]
    d = v.apply(load_case_dict(study["case"], [*study["study_overrides"], *design, *robust]))
    sim, sm = d["simulation"], d["smoothing"]
    sim["rtol"], sim["atol"] = sim["rtol"] / 10, sim["atol"] / 10
    for k in ("gap", "sliding_speed", "angular_speed"):
        sm[k] /= 2
    sim["lateral_modes"], sim["torsional_modes"] = study["verify_modes"]
    sim["duration"], sim["window"] = study["verify_duration"], study["verify_window"]
    return build(d)


def _metrics(case, result, point: str) -> dict:
    lo, hi, _ = (float(x) for x in bit_speed_stats(case, result))
    return dict(rms=float(rms_radius(case, result, point)), amplitude=float(amplitude(case, result, point)),
                stick_slip=float(objective("stick_slip")(case, result)), bit_range=(hi - lo) / float(case.spin))


def verify(name: str, starts: int, v: Variant) -> dict:
    """Per-start metrics of every recorded design of study `name` over its first `starts`
    verification starts (for a robust study, the mean over its operating points)."""
    study = results()[name]
    seed = study["seed"] + VERIFY_SEED_OFFSET
    out = {}
    for design, overrides in study["designs"].items():
        per_start = []
        for k in range(starts):
            values = study.get("robust_values") or [None]
            rows = []
            for value in values:
                case = verification_case(study, overrides, v, value)
                y0 = start_of(case, v, k, seed)
                rows.append(_metrics(case, check(simulate(case, y0=y0)), study["point"]))
            mean = {m: float(np.mean([r[m] for r in rows])) for m in rows[0]}
            if len(rows) > 1:  # a robust study: the whirl at each operating point too
                mean |= {f"rms-{value:g}": r["rms"] for value, r in zip(values, rows, strict=True)}
            per_start.append(mean)
        out[design] = {m: [r[m] for r in per_start] for m in per_start[0]}
    return out


UNITS = {"rms": ("mm", 1e3), "amplitude": ("mm", 1e3), "stick_slip": ("1", 1.0), "bit_range": ("1", 1.0)}


def _mean(measurement, design, metric, scale):
    return lambda r: mean_estimate(scale * np.asarray(r[measurement][design][metric], dtype=float))


def _paired(measurement, design, other, metric, scale):
    return lambda r: mean_estimate(scale * (np.asarray(r[measurement][design][metric])
                                            - np.asarray(r[measurement][other][metric])))


def _study_items(name: str, study: dict):
    """``(measurements, claims)`` of one recorded study: its CI and full re-verifications."""
    measurements, claims = [], []
    for suffix, starts, tier in (("-ci", CI_STARTS, "ci"), ("", study["verify_starts"], "slow")):
        m = f"optimize.{name}{suffix}"
        measurements.append(Measurement(m, lambda v, name=name, starts=starts: verify(name, starts, v), "ensemble",
                                        tier, "optimize", measure_command(m),
                                        f"{name}: the recorded designs re-verified on {starts} fresh starts"))
        metrics = list(study["metrics"]) + [f"rms-{x:g}" for x in study.get("robust_values", [])]
        for design in study["designs"]:
            for metric in metrics:
                unit, scale = UNITS[metric.split("-")[0]]
                claims.append(Claim(f"opt.{name}{suffix}.{design}.{metric}", f"{name}, {starts} fresh starts: mean "
                                    f"{metric} of the {design} design", unit, (m,), _mean(m, design, metric, scale),
                                    None if suffix else f"opt.{name}-ci.{design}.{metric}"))
        for other in study["designs"]:
            if other == "best":
                continue
            for metric in study["metrics"]:
                unit, scale = UNITS[metric]
                claims.append(Claim(f"opt.{name}{suffix}.best-{other}.{metric}", f"{name}, {starts} fresh starts: "
                                    f"{metric}, best minus {other}", unit, (m,),
                                    _paired(m, "best", other, metric, scale),
                                    None if suffix else f"opt.{name}-ci.best-{other}.{metric}"))
    return measurements, claims


MEASUREMENTS, CLAIMS = [], []
for _name, _study in results().items():
    _m, _c = _study_items(_name, _study)
    MEASUREMENTS += _m
    CLAIMS += _c
