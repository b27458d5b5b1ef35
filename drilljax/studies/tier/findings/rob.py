"""Findings of the ROB runs (topic "rob"): where the 100 s whirl settles from other starts, the
clearance comparison's first start with the energy its contacts dissipate, and a shorter, smaller
counterpart of the clearance ensemble for CI."""

from __future__ import annotations

from drilljax.studies.tier.findings.common import EVEN, claims, measure_command
from drilljax.studies.tier.record import Claim, Estimate, Measurement, Variant
from drilljax.studies.tier.runner import audit, case_of, run_summary, start_of

CLEARANCES = (0.01, 0.02, 0.03)
AUDIT = 2.0  # s


def _starts(v: Variant) -> dict:
    out = {}
    for name, start, random_start in (("straight", "straight", None), ("rest", "rest", None), ("random0", None, 0)):
        extra = [] if start is None else [f"simulation.start='{start}'"]
        case = case_of("rob", [EVEN, "simulation.duration=100.0", *extra], v)
        out[name] = run_summary(case, start_of(case, v, random_start))["amplitude_mm"]
    return out


def _clearance_start0(v: Variant, duration: float = 60.0) -> dict:
    """Random start 0 of the clearance comparison at each clearance for `duration` s, then a 2 s
    audit of the energy each mechanism dissipates, the clock carried on."""
    out = {}
    for c in CLEARANCES:
        case = case_of("rob", [EVEN, f"impactors.clearance={c}", f"simulation.duration={duration}"], v)
        s, result = run_summary(case, start_of(case, v, 0), with_result=True)
        a = audit(case, AUDIT, result)
        out[f"{1e3 * c:g}"] = dict(amplitude_mm=s["amplitude_mm"], contact_fraction=s["contact_fraction"],
                                   impact_rate=s["impact_rate"],
                                   power=dict(contact=a["contact"], mud=a["mud"], total=a["total"]),
                                   energy_change=a["energy_change"])
    return out


def _normal_law(v: Variant) -> dict:
    """Random start 0 at each clearance for 60 s with the textbook contact damping (on the rate of
    penetration only): whether the impactors keep bouncing or ride their walls."""
    out = {}
    for c in CLEARANCES:
        case = case_of("rob", [EVEN, f"impactors.clearance={c}", "impactors.damping_along='normal'",
                               "simulation.duration=60.0"], v)
        s = run_summary(case, start_of(case, v, 0))
        out[f"{1e3 * c:g}"] = dict(contact_fraction=s["contact_fraction"], impact_rate=s["impact_rate"],
                                   amplitude_mm=s["amplitude_mm"])
    return out


def _clearance_short(v: Variant) -> dict:
    """CI's counterpart of `_clearance_start0`: the same over 10 s."""
    return _clearance_start0(v, 10.0)


def _clearance_ci(v: Variant) -> dict:
    """The clearance ensemble's CI counterpart: starts 0-2 over 10 s (`drilljax.studies.paper.runs`'s
    ensemble runs starts 0-11 for 60 s)."""
    from drilljax.design.sweep import sweep
    from drilljax.studies.paper.reproduce import ensemble_summary

    case = case_of("rob", [EVEN, "simulation.duration=10.0"], v)
    ds = sweep(case, {"impactors.clearance": list(CLEARANCES)}, ensemble=3, seed=0, progress=False)
    return ensemble_summary(ds)


MEASUREMENTS = [
    Measurement("rob.starts", _starts, "transient", "ci", "rob", measure_command("rob.starts"),
                "rob 286 kg at 10 mm for 100 s from a straight string, from rest and from random start 0"),
    Measurement("rob.clearance-start0", _clearance_start0, "transient", "slow", "rob", measure_command("rob.clearance-start0"),
                "rob 286 kg, random start 0 at 10 / 20 / 30 mm for 60 s, and the energy audit of 2 s more"),
    Measurement("rob.normal-law", _normal_law, "transient", "ci", "rob", measure_command("rob.normal-law"),
                "rob 286 kg, random start 0 at 10 / 20 / 30 mm for 60 s, textbook contact damping"),
    Measurement("rob.clearance-short", _clearance_short, "transient", "ci", "rob", measure_command("rob.clearance-short"),
                "the same over 10 s"),
    Measurement("rob.clearance-ci", _clearance_ci, "ensemble", "ci", "rob", measure_command("rob.clearance-ci"),
                "rob 286 kg, random starts 0-2 at 10 / 20 / 30 mm for 10 s"),
]


def _paired(metric, larger, smaller, scale=1.0):
    """`Estimate` of the per-start difference of `metric` between two clearances of the CI ensemble."""
    import numpy as np

    def read(results):
        e = results["rob.clearance-ci"]
        x = np.asarray(e["members"][metric], dtype=float) * scale
        vals = list(np.asarray(e["values"]))
        d = x[vals.index(larger)] - x[vals.index(smaller)]
        return Estimate(float(d.mean()), float(d.std(ddof=1) / np.sqrt(d.size)))

    return read


def _mean(metric, i):
    """`Estimate` of the CI ensemble's mean of `metric` at its `i`-th clearance."""
    def read(results):
        e = results["rob.clearance-ci"]
        return Estimate(float(e["mean"][metric][i]), float(e["stderr"][metric][i]))

    return read


# The per-start differences of the clearance comparison that the paper's table judges:
# (name, metric, larger clearance, smaller clearance, unit, what).
PAIRS = (
    ("B-30-20", "amplitude_B", 0.03, 0.02, "mm", "amplitude at B, 30 mm minus 20 mm"),
    ("C-30-20", "amplitude_C", 0.03, 0.02, "mm", "amplitude at C, 30 mm minus 20 mm"),
    ("C-10-20", "amplitude_C", 0.01, 0.02, "mm", "amplitude at C, 10 mm minus 20 mm"),
    ("rate-20-30", "impact_rate", 0.02, 0.03, "1/s", "impact rate, 20 mm minus 30 mm"),
    ("rate-10-20", "impact_rate", 0.01, 0.02, "1/s", "impact rate, 10 mm minus 20 mm"),
    ("fraction-20-30", "contact_fraction", 0.02, 0.03, "1", "contact fraction, 20 mm minus 30 mm"),
    ("fraction-10-20", "contact_fraction", 0.01, 0.02, "1", "contact fraction, 10 mm minus 20 mm"),
    ("speed-20-10", "impact_speed", 0.02, 0.01, "m/s", "impact speed, 20 mm minus 10 mm"),
    ("speed-30-20", "impact_speed", 0.03, 0.02, "m/s", "impact speed, 30 mm minus 20 mm"),
)


def _start0_claims(measurement, prefix, duration, ci=None):
    items = {
        **{f"{c}mm-{p}": (f"{c}.amplitude_mm.{p}", "mm", f"rob 286 kg, random start 0, {c} mm, {duration}: amplitude at {p}")
           for c in ("10", "20", "30") for p in "BC"},
        **{f"{c}mm-contact-W": (f"{c}.power.contact", "W", f"the same, {c} mm: power the contacts dissipate over 2 s more")
           for c in ("10", "20", "30")},
        **{f"{c}mm-mud-W": (f"{c}.power.mud", "W", f"the same, {c} mm: power the mud damping dissipates")
           for c in ("10", "20", "30")},
        **{f"{c}mm-fraction": (f"{c}.contact_fraction", "1", f"the same, {c} mm: share of samples in contact")
           for c in ("10", "20", "30")},
    }
    return claims(measurement, prefix, items, None if ci is None else {k: f"{ci}.{k}" for k in items})


CLAIMS = claims("rob.starts", "rob.starts", {
    f"{s}-{p}": (f"{s}.{p}", "mm", f"rob 286 kg after 100 s from {what}: whirl amplitude at {p}")
    for s, what in (("straight", "a straight string"), ("rest", "rest"), ("random0", "random start 0"))
    for p in "BC"
}) + claims("rob.normal-law", "rob.normal", {
    **{f"{c}mm-fraction": (f"{c}.contact_fraction", "1", f"rob, textbook damping, start 0, {c} mm, 60 s: contact fraction")
       for c in ("10", "20", "30")},
    **{f"{c}mm-rate": (f"{c}.impact_rate", "1/s", f"the same, {c} mm: contact onsets per impactor and second")
       for c in ("10", "20", "30")},
}) + _start0_claims("rob.clearance-start0", "rob.start0", "60 s", ci="rob.short") \
  + _start0_claims("rob.clearance-short", "rob.short", "10 s") + [
    Claim(f"rob.clearance-ci.{name}", f"rob, starts 0-2, 10 s: {text}", unit, ("rob.clearance-ci",),
          _paired(metric, larger, smaller)) for name, metric, larger, smaller, unit, text in PAIRS
] + [Claim(f"rob.clearance-ci.{m}-{int(1e3 * c)}", f"rob, starts 0-2, 10 s: mean {m} at {1e3 * c:g} mm",
           "mm" if m.startswith("amplitude") else "1/s" if m == "impact_rate" else "1",
           ("rob.clearance-ci",), _mean(m, i))
     for m in ("amplitude_B", "amplitude_C", "impact_rate", "contact_fraction") for i, c in enumerate(CLEARANCES)]
# The paper's clearance claims (`drilljax.studies.paper.claims`, measured on the slow 12-start ensemble) and the
# claims CI measures in their place.
CI_OF_PAPER = {f"clearance.{name}": f"rob.clearance-ci.{name}" for name, *_ in PAIRS}
