"""Findings of the 1.2 km string (topic "long"): the swing after 100 s at every WOB without the
dampers and with the impactors at rest, the sudden start against a spin-up of the top drive, the
linearised stability of steady rotation with and without the damper, and a larger damper."""

from __future__ import annotations

import jax
from scipy.optimize import brentq

from drilljax.analysis.steady import steady_metrics
from drilljax.model.case import replace
from drilljax.studies.tier.findings.common import claims, measure_command
from drilljax.studies.tier.record import Measurement, Variant
from drilljax.studies.tier.runner import case_of, run_summary, start_of

WOBS = (1000.0, 2000.0, 5000.0, 10000.0, 15000.0, 20000.0, 30000.0)
LONG = ("simulation.duration=100.0",)  # the paper's 1.2 km runs, as `drilljax.studies.paper.runs`'s
OFF = ("impactors.enabled=false", "torsional_damper.enabled=false")
LATERAL_OFF = ("impactors.enabled=false", "simulation.lateral_modes=4")  # the lateral motion plays no part
STRIBECK_3KN = ("bit.model='stribeck'", "operation.wob=3000.0")
BIG = ("torsional_damper.mass=542.0", "torsional_damper.inertia=0.8")


def _bit(case, v):
    return run_summary(case, start_of(case, v))["bit_rpm"]


def _wob(v: Variant) -> dict:
    out = {}
    for name, extra in (("none", OFF), ("at-rest", ())):
        out[name] = {f"{w / 1e3:g}": {k: b[k] for k in ("min", "max")}
                     for w in WOBS for b in [_bit(case_of("da-long", [*extra, *LONG, f"operation.wob={w}"], v), v)]}
    return out


def _top_drive(v: Variant) -> dict:
    out = {}
    for name, extra in (("sudden", ()), ("spun-up", ("operation.spin_up=10.0",))):
        for w in (1000.0, 10000.0, 30000.0):
            case = case_of("da-long", [*LATERAL_OFF, *extra, *LONG, f"operation.wob={w}"], v)
            s = run_summary(case, start_of(case, v))
            out[f"{name}-{w / 1e3:g}"] = {t: s["windows"][t]["bit_rpm"] for t in ("2", "6", "100")}
    return out


def _big_damper(v: Variant) -> dict:
    out = {}
    for c_m in (2.84, 8.0):
        case = case_of("da-long", [*LATERAL_OFF, *STRIBECK_3KN, *BIG, *LONG, f"torsional_damper.damping={c_m}"], v)
        out[f"{c_m:g}"] = {k: _bit(case, v)[k] for k in ("min", "max")}
    return out


def _linear(v: Variant) -> dict:
    f = jax.jit(lambda c: steady_metrics(c)["max_real_eig"])
    rate = lambda *o: float(f(case_of("da-long", [*LATERAL_OFF, *o], v)))  # noqa: E731
    out = dict(coulomb={f"{w / 1e3:g}": rate(f"operation.wob={w}") for w in (1000.0, 10000.0, 30000.0)},
               coulomb_no_damper=rate("operation.wob=30000.0", "torsional_damper.enabled=false"),
               stribeck=rate(*STRIBECK_3KN), stribeck_no_damper=rate(*STRIBECK_3KN, "torsional_damper.enabled=false"))

    def wob_threshold(*o, lo=1.0, hi=3000.0):
        case = case_of("da-long", [*LATERAL_OFF, "bit.model='stribeck'", *o], v)
        g = jax.jit(lambda w: steady_metrics(replace(case, "operation.wob", w))["max_real_eig"])
        return brentq(lambda w: float(g(w)), lo, hi, xtol=1.0) / 1e3

    out["threshold"] = wob_threshold()
    out["threshold_frictionless"] = wob_threshold("torsional_damper.friction=0.0")
    out["threshold_big"] = wob_threshold(*BIG, "torsional_damper.friction=0.0", "torsional_damper.damping=2.84",
                                         hi=6000.0)
    out["big_1kN"] = {f"{c:g}": rate("bit.model='stribeck'", "operation.wob=1000.0", *BIG,
                                     f"torsional_damper.damping={c}") for c in (0.25, 8.0)}
    return out


def _m(name, fn, doc, kind="transient"):
    return Measurement(name, fn, kind, "ci", "long", measure_command(name), doc)


MEASUREMENTS = [
    _m("long.wob", _wob, "1.2 km Coulomb, 100 s at 1-30 kN: no dampers, and dampers with the impactors at rest"),
    _m("long.top-drive", _top_drive, "1.2 km Coulomb with the damper, impactors off: sudden start and 10 s spin-up"),
    _m("long.big-damper", _big_damper, "1.2 km Stribeck 3 kN, a 542 kg, 0.8 kg m^2 damper at c_M 2.84 and 8, 100 s"),
    _m("long.linear", _linear, "1.2 km: steady rotation linearised, Coulomb and Stribeck, with and without the damper",
       "linear"),
]

CLAIMS = claims("long.wob", "long.wob", {
    f"{n}-{w}-{e}": (f"{n}.{w}.{e}", "rpm", f"1.2 km Coulomb, {w} kN, {what}: bit speed {e} over 98-100 s")
    for n, what in (("none", "no dampers"), ("at-rest", "dampers, impactors at rest"))
    for w in ("1", "2", "5", "10", "15", "20", "30") for e in ("min", "max")
}) + claims("long.top-drive", "long.start", {
    f"{n}-{w}-{t}-{e}": (f"{n}-{w}.{t}.{e}", "rpm",
                         f"1.2 km Coulomb {w} kN, damper, {n} top drive: bit speed {e} over {int(t) - 2}-{t} s")
    for n in ("sudden", "spun-up") for w in ("1", "10", "30") for t in ("2", "6", "100") for e in ("min", "max")
}) + claims("long.big-damper", "long.big", {
    f"{c}-{e}": (f"{c}.{e}", "rpm", f"1.2 km Stribeck 3 kN, 0.8 kg m^2 damper at c_M = {c}: bit speed {e}, 98-100 s")
    for c in ("2.84", "8") for e in ("min", "max")
}) + claims("long.linear", "long.linear", {
    **{f"coulomb-{w}": (f"coulomb.{w}", "1/s", f"1.2 km Coulomb {w} kN with the damper: steady rotation's largest real part")
       for w in ("1", "10", "30")},
    "coulomb-none": ("coulomb_no_damper", "1/s", "1.2 km Coulomb 30 kN without the damper: the same"),
    "stribeck": ("stribeck", "1/s", "1.2 km Stribeck 3 kN with the damper: steady rotation's growth rate"),
    "stribeck-none": ("stribeck_no_damper", "1/s", "the same without the damper"),
    "threshold": ("threshold", "kN", "1.2 km Stribeck: WOB below which the damper holds steady rotation"),
    "threshold-frictionless": ("threshold_frictionless", "kN", "the same with the damper's support friction off"),
    "threshold-big": ("threshold_big", "kN", "the same for a friction-free 0.8 kg m^2 damper at c_M = 2.84"),
    "big-1kN-0.25": ("big_1kN.0.25", "1/s", "1.2 km Stribeck 1 kN, 0.8 kg m^2 damper, mu_A 0.002, c_M 0.25: growth"),
    "big-1kN-8": ("big_1kN.8", "1/s", "the same at c_M = 8"),
})
