"""Findings of the cross-coupled runs (topic "kxy"): the whirl with and without the dampers from
4 to 7 kN/m, just above the threshold, from other starts, at the corner of the paper's ranges
(30 mm, alpha 0.6 s/m), and the energy the contacts dissipate while bouncing and while riding."""

from __future__ import annotations

from drilljax.studies.tier.findings.common import MODE, claims, measure_command
from drilljax.studies.tier.record import Measurement, Variant
from drilljax.studies.tier.runner import audit, case_of, run_summary, start_of

OFF = ("impactors.enabled=false", "torsional_damper.enabled=false")
DAMPERS = (MODE, "impactors.clearance=0.02")
RPM = ("operation.rpm=93.0",)


def _kxy(k):
    return f"cross_coupling.kxy={k}"


def _sweep(v: Variant) -> dict:
    out = {}
    for k in (4000.0, 5000.0, 6000.0, 7000.0):
        none = case_of("da", [*OFF, *RPM, _kxy(k)], v)
        row = dict(none=run_summary(none, start_of(none, v))["amplitude_mm"]["D"])
        case = case_of("da", [*DAMPERS, *RPM, _kxy(k)], v)
        for s in (0, 1):
            r = run_summary(case, start_of(case, v, s))
            row[f"start{s}"] = dict(D=r["amplitude_mm"]["D"], impact_rate=r["impact_rate"],
                                    bit=dict(min=r["bit_rpm"]["min"], max=r["bit_rpm"]["max"]))
        out[f"{k / 1e3:g}"] = row
    return out


def _near(v: Variant) -> dict:
    """Just above 5 kN/m, 20 s from starts 0 and 1; at 5.25 kN/m from start 0 also the energy the
    contacts dissipate over 2 s more on the orbit they hold (`_power`)."""
    out = {}
    for k in (5250.0, 5500.0, 5750.0):
        case = case_of("da", [*DAMPERS, *RPM, _kxy(k), "simulation.duration=20.0"], v)
        for s in (0, 1):
            r, result = run_summary(case, start_of(case, v, s), with_result=True)
            out[f"{k / 1e3:g}-{s}"] = dict(at10=r["windows"]["10"]["amplitude_mm"]["D"], at20=r["amplitude_mm"]["D"],
                                           contact_fraction=r["contact_fraction"])
            if (k, s) == (5250.0, 0):
                out["held"] = _power(case, result, 2.0)
    return out


def _power(case, result, span: float) -> dict:
    """What the contacts and the mud dissipate (W) over `span` s more after `result`, the orbit over
    that span, and the excess power (W) that the impactor-free string's unstable mode draws from
    the cross-coupling over what its mud damping takes out, on a whirl of that size at D
    (`drilljax.studies.tier.findings.linear.whirl_energy_balance`; negative below the threshold)."""
    from drilljax.studies.tier.findings.linear import whirl_energy_balance

    a = audit(case, span, result)
    after = run_summary(case, result.final, span, t0=result.ts[-1])
    d = after["amplitude_mm"]["D"]
    free = case_of("da", [*OFF, *RPM, _kxy(float(case.cross_coupling.kxy))])
    return dict(contact=a["contact"], mud=a["mud"], share=100 * a["contact"] / a["mud"], D=d,
                contact_fraction=after["contact_fraction"],
                excess=whirl_energy_balance(free, 93.0, "D", 1e-3 * d)["excess"])


def _starts(v: Variant) -> dict:
    out = {}
    for name, extra in (("spin-up", ("operation.spin_up=2.0",)), ("straight", ("simulation.start='straight'",)),
                        ("rotating", ("simulation.start='rotating'",))):
        case = case_of("da", [*OFF, *RPM, _kxy(7000.0), *extra], v)
        r = run_summary(case, start_of(case, v))
        out[name] = dict(D=r["amplitude_mm"]["D"], bit=dict(min=r["bit_rpm"]["min"], max=r["bit_rpm"]["max"]))
    return out


def _corner(v: Variant) -> dict:
    out = {}
    for k in (6000.0, 7000.0):
        case = case_of("da", [MODE, "impactors.clearance=0.03", "impactors.alpha=0.6", *RPM, _kxy(k),
                              "simulation.duration=20.0"], v)
        for s in (0, 1):
            r = run_summary(case, start_of(case, v, s))
            out[f"{k / 1e3:g}-{s}"] = dict(D=r["amplitude_mm"]["D"], contact_fraction=r["contact_fraction"])
    return out


def _energy(v: Variant) -> dict:
    """The contacts' dissipation at 7 kN/m (W, over the next 2 s, the clock carried on): while
    the orbit grows (2-4 s) and once they ride their walls (8-10 s); random start 0."""
    out = {}
    for name, t, span in (("growing", 2.0, 2.0), ("riding", 8.0, 2.0)):
        case = case_of("da", [*DAMPERS, *RPM, _kxy(7000.0), f"simulation.duration={t}", "simulation.window=2.0"], v)
        _, result = run_summary(case, start_of(case, v, 0), with_result=True)
        out[name] = _power(case, result, span)
    return out


def _m(name, fn, doc):
    return Measurement(name, fn, "transient", "ci", "kxy", measure_command(name), doc)


MEASUREMENTS = [
    _m("kxy.sweep", _sweep, "da at 93 rpm, Kxy 4-7 kN/m, 10 s: no dampers, and mode-oriented at 20 mm from starts 0-1"),
    _m("kxy.near", _near, "the same with dampers at 5.25-5.75 kN/m for 20 s"),
    _m("kxy.starts", _starts, "Kxy 7 kN/m, no dampers: spun up over 2 s, from a straight string, on the forced orbit"),
    _m("kxy.corner", _corner, "Kxy 6 and 7 kN/m with dampers at 30 mm and alpha 0.6 s/m, 20 s, starts 0-1"),
    _m("kxy.energy", _energy, "the contacts' dissipation while bouncing and riding, against the mud's"),
]

def _power_items(name, what):
    return {f"{name}-{f}": (f"{name}.{f}", unit, f"{what}: {text}")
            for f, unit, text in (("contact", "W", "power the contacts dissipate"), ("mud", "W", "power the mud dissipates"),
                                  ("share", "%", "the contacts' share of the mud's"), ("D", "mm", "amplitude at D"),
                                  ("contact_fraction", "1", "contact fraction"),
                                  ("excess", "W", "what the impactor-free string's unstable mode gains over its mud "
                                                  "damping on that orbit"))}


CLAIMS = claims("kxy.sweep", "kxy.sweep", {
    **{f"{k}-none": (f"{k}.none", "mm", f"da 93 rpm, Kxy {k} kN/m, no dampers: amplitude at D after 10 s")
       for k in ("4", "5", "6")},
    **{f"{k}-{s}": (f"{k}.start{s}.D", "mm", f"Kxy {k} kN/m with dampers, start {s}: amplitude at D after 10 s")
       for k in ("4", "5", "6", "7") for s in (0, 1)},
    **{f"{k}-{s}-rate": (f"{k}.start{s}.impact_rate", "1/s", "the same: contact onsets per impactor and second")
       for k in ("4", "5", "6", "7") for s in (0, 1)},
    **{f"5-{s}-bit-{e}": (f"5.start{s}.bit.{e}", "rpm", f"Kxy 5 kN/m with dampers, start {s}: bit speed {e}")
       for s in (0, 1) for e in ("min", "max")},
}) + claims("kxy.near", "kxy.near", {
    **{f"{k}-{s}-{t}": (f"{k}-{s}.at{t}", "mm", f"Kxy {k} kN/m with dampers, start {s}: amplitude at D after {t} s")
       for k in ("5.25", "5.5", "5.75") for s in (0, 1) for t in ("10", "20")},
    **{f"{k}-{s}-fraction": (f"{k}-{s}.contact_fraction", "1", "the same: contact fraction over 18-20 s")
       for k in ("5.25", "5.5", "5.75") for s in (0, 1)},
}) + claims("kxy.starts", "kxy.starts", {
    **{f"{n}": (f"{n}.D", "mm", f"Kxy 7 kN/m, no dampers, {n} start: amplitude at D after 10 s")
       for n in ("spin-up", "straight", "rotating")},
    **{f"spin-up-bit-{e}": (f"spin-up.bit.{e}", "rpm", f"the same spun up over 2 s: bit speed {e} over 8-10 s")
       for e in ("min", "max")},
}) + claims("kxy.corner", "kxy.corner", {
    f"{k}-{s}": (f"{k}-{s}.D", "mm", f"Kxy {k} kN/m, dampers at 30 mm, alpha 0.6 s/m, start {s}: amplitude at D, 20 s")
    for k in ("6", "7") for s in (0, 1)
}) + claims("kxy.near", "kxy.energy", _power_items("held", "Kxy 5.25 kN/m over 20-22 s, start 0")) \
  + claims("kxy.energy", "kxy.energy", {
      **_power_items("growing", "Kxy 7 kN/m over 2-4 s"), **_power_items("riding", "Kxy 7 kN/m over 8-10 s"),
      "riding-mud-kW": ("riding.mud", "kW", "Kxy 7 kN/m over 8-10 s: power the mud dissipates", 1e-3),
      "riding-contact-percent": ("riding.contact_fraction", "%", "Kxy 7 kN/m over 8-10 s: share in contact", 100.0)})
