"""Findings of the DA runs (topic "da"): the concentric start, the unstated contact damping (its
direction and `alpha`), and the Stribeck limit cycle from the concentric start and other `T_S0`."""

from __future__ import annotations

from drilljax.studies.paper.runs import ST_MU035
from drilljax.studies.tier.findings.common import EVEN, MODE, claims, measure_command
from drilljax.studies.tier.record import Measurement, Variant
from drilljax.studies.tier.runner import case_of, run_summary, start_of

DESIGNS = (("even", EVEN), ("mode", MODE))


def _amp_D(case, v, random_start=None):
    return run_summary(case, start_of(case, v, random_start))["amplitude_mm"]["D"]


def _concentric(v: Variant) -> dict:
    return {name: _amp_D(case_of("da", [masses], v), v) for name, masses in DESIGNS}


def _damping_law(v: Variant) -> dict:
    return {name: {str(k): _amp_D(case_of("da", [masses, "impactors.damping_along='normal'"], v), v, k)
                   for k in (0, 1)} for name, masses in DESIGNS}


def _alpha(v: Variant) -> dict:
    return {f"{a:g}": {name: {str(k): _amp_D(case_of("da", [masses, f"impactors.alpha={a}"], v), v, k)
                              for k in (0, 1)} for name, masses in DESIGNS} for a in (0.1, 0.6)}


def _stribeck(v: Variant) -> dict:
    out = {}
    for t in (300.0, 200.0, 100.0, 50.0):
        case = case_of("da", [*ST_MU035, f"bit.static_torque={t}"], v)
        bit = run_summary(case, start_of(case, v))["bit_rpm"]
        out[f"{t:g}"] = dict(min=bit["min"], max=bit["max"])
    return out


def _mud(v: Variant) -> dict:
    """da without dampers under the top of Table 1's torsional mud damping (2 / 6 N m s/rad/m)."""
    out = {}
    for t in (1000.0, 3000.0):
        case = case_of("da", ["impactors.enabled=false", "torsional_damper.enabled=false",
                              "sections.drill_pipe.torsional_damping=2.0", "sections.drill_collar.torsional_damping=6.0",
                              f"bit.static_torque={t}"], v)
        s = run_summary(case, start_of(case, v))
        out[f"{t:g}"] = dict(min=s["bit_rpm"]["min"], max=s["bit_rpm"]["max"], stick_slip=s["stick_slip"])
    return out


def _m(name, fn, doc):
    return Measurement(name, fn, "transient", "ci", "da", measure_command(name), doc)


MEASUREMENTS = [
    _m("da.concentric", _concentric, "da, even and mode-oriented masses at 10 mm, from the case's concentric start"),
    _m("da.damping-law", _damping_law, "da with the contact damping on the rate of penetration only, random starts 0-1"),
    _m("da.alpha", _alpha, "da at alpha = 0.1 and 0.6 s/m, random starts 0-1"),
    _m("da.mud", _mud, "da without dampers, the top of Table 1's torsional mud damping, T_stt = 1 and 3 kN m"),
    _m("da.stribeck", _stribeck, "da Stribeck, mu_A = 0.35, d = 20 mm, from the concentric start at T_S0 = 50-300 N m"),
]

CLAIMS = claims("da.concentric", "da.concentric", {
    n: (n, "mm", f"da, {n} masses, from the concentric start: amplitude at D after 10 s") for n, _ in DESIGNS
}) + claims("da.damping-law", "da.normal", {
    f"{n}-{k}": (f"{n}.{k}", "mm", f"da, {n} masses, damping on the rate of penetration, start {k}: amplitude at D")
    for n, _ in DESIGNS for k in (0, 1)
}) + claims("da.alpha", "da.alpha", {
    f"{a}-{n}-{k}": (f"{a}.{n}.{k}", "mm", f"da, alpha = {a} s/m, {n} masses, start {k}: amplitude at D")
    for a in ("0.1", "0.6") for n, _ in DESIGNS for k in (0, 1)
}) + claims("da.mud", "da.mud", {
    **{f"{t}-{e}": (f"{t}.{e}", "rpm", f"da, torsional mud damping 2 / 6 N m s/rad/m, T_stt = {t} N m: bit speed {e}")
       for t in ("1000", "3000") for e in ("min", "max")},
    **{f"{t}-stick-slip": (f"{t}.stick_slip", "", f"the same, T_stt = {t} N m: stick-slip") for t in ("1000", "3000")},
}) + claims("da.stribeck", "da.stribeck", {
    f"{t}-{e}": (f"{t}.{e}", "rpm", f"da Stribeck, T_S0 = {t} N m, concentric start: bit speed {e} over 8-10 s")
    for t in ("300", "200", "100", "50") for e in ("min", "max")
})
