"""The numbers and trends the paper states (Hu, Palazzolo & Karkoub 2016), each with the
function that measures the same quantity from the results of `drilljax.studies.paper.runs`'s runs.

A `Claim`'s ``measure`` takes the summaries `drilljax.studies.paper.reproduce` collects: run key ->
`metrics.summary` dict; ensemble key -> `ensemble_summary` dict; steady run key ->
`steady_summary` dict; modal run key -> `modal_summary` dict. `reproduce.compare` turns them
into the comparison table.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.stats import t as student_t


@dataclass(frozen=True)
class Claim:
    id: str  # the claim's name in the claims record (docs/claims.toml) and the comparison table
    text: str
    paper: float | str
    measure: object = field(repr=False)  # summaries -> float | bool | None | tuple (see `kind`)
    unit: str = ""
    kind: str = "value"  # "value": within 25 %; "mean": the same for an ensemble mean, measured
    # as (mean, standard error, starts); "trend": a boolean the paper asserts (None: no value);
    # "paired": a trend over an ensemble, measured as (mean, standard error, starts) of the
    # per-start difference that the paper says is positive; "exceeds": one run's metric against
    # another's, measured as (a, b), the paper saying a > b, a tie within `RESOLUTION`


# A metric of one run against the same metric of another: apart by less than this share, they are
# a tie. 1 % is the convergence criterion the metrics are held to under tolerance, mesh and
# smoothing refinement (`drilljax.analysis.convergence`); chaotic runs meet it less well, and a
# change of rounding alone moves a chattering run's peaks by about as much.
RESOLUTION = 0.01


def _difference_stats(d):
    """``(mean, standard error, starts)`` of the per-start differences `d`, failed (NaN) starts left out."""
    d = d[np.isfinite(d)]
    se = float(d.std(ddof=1) / np.sqrt(d.size)) if d.size > 1 else float("nan")
    return float(d.mean()) if d.size else float("nan"), se, int(d.size)


def _paired(key, metric, larger, smaller):
    """The per-start difference ``metric(larger) - metric(smaller)`` of ensemble `key` at two
    of its axis values, over the starts that succeeded at both: ``(mean, standard error, starts)``."""

    def measure(s):
        e = s[key]
        x = np.asarray(e["members"][metric], dtype=float)

        def at(v):
            hit = np.flatnonzero(np.isclose(e["values"], v, rtol=1e-9, atol=0.0))
            if hit.size != 1:
                raise ValueError(f"ensemble {key!r} has no {e['axis']} = {v} (values {e['values']})")
            return x[hit[0]]

        return _difference_stats(at(larger) - at(smaller))

    return measure


def _paired_between(larger, smaller, metric):
    """The per-start difference ``metric(larger) - metric(smaller)`` between two one-value
    ensembles run from the same starts: ``(mean, standard error, starts)``."""

    def measure(s):
        x = [np.asarray(s[k]["members"][metric], dtype=float) for k in (larger, smaller)]
        if any(a.shape[0] != 1 for a in x) or x[0].shape != x[1].shape:
            raise ValueError(f"{larger!r} and {smaller!r} must be one-value ensembles of the same starts")
        return _difference_stats((x[0] - x[1])[0])

    return measure


def _mean(key, metric):
    """``(mean, standard error, starts)`` of `metric` at the only value of one-value ensemble
    `key`, over the starts that succeeded."""
    return lambda s: (s[key]["mean"][metric][0], s[key]["stderr"][metric][0], int(s[key]["n_ok"][0]))


def _amp(key, p):
    return lambda s: s[key]["amplitude_mm"][p]


def _speed(key, p):
    return lambda s: s[key]["whirl_speed_mm_s"][p]


def _nearest(values, target) -> int:
    """Index of the entry of `values` nearest `target`: the paper's number names which mode it means."""
    return int(np.argmin(np.abs(np.asarray(values, dtype=float) - target)))


def _critical(key, kind, paper):
    return lambda s: float(s[key][f"{kind}_rpm"][_nearest(s[key][f"{kind}_rpm"], paper)])


def _first(key, kind):
    return lambda s: float(np.min(s[key][f"{kind}_rpm"]))


def _collar_peak(key, paper_rpm):
    """Distance (m) below the collar's top A of the largest peak of the lateral shape strictly
    inside the collar, for the forward critical speed nearest `paper_rpm`."""
    return lambda s: s[key]["forward_collar_peak_m"][_nearest(s[key]["forward_rpm"], paper_rpm)]


# The growth verdicts: a whirl is "unstable" if its growth rate, fitted over the final two windows
# (the summary's `whirl_growth_fit_per_s`, from the run's own scatter of peaks about the fitted
# line), lies above 0 by more than the one-sided 97.5 % point of Student's t with the fit's degrees
# of freedom times its standard error; "stable" if it does not. A large but steady forced whirl is
# not an instability, and a chaotic one's fluctuations are what set the error.
GROWTH_CONFIDENCE = 0.975


def _growing(key):
    """Whether the whirl at D of run `key` grows (see `GROWTH_CONFIDENCE`); None (no value)
    where the run gives no fitted rate."""
    def measure(s):
        fit = s[key]["whirl_growth_fit_per_s"].get("D")
        if fit is None:
            return None
        return bool(fit["rate"] > student_t.ppf(GROWTH_CONFIDENCE, fit["dof"]) * fit["stderr"])
    return measure


def _stable(key):
    """Not `_growing`; None where that has no value."""
    def measure(s):
        g = _growing(key)(s)
        return None if g is None else not g
    return measure


def _swing_grows(key):
    """Whether the bit speed's swing over the final window (max - min, mean over the starts) is
    larger at the last value of ensemble `key` than at its first (the WOB trend of the 1.2 km runs);
    None (no value) where either mean is not finite (every start at that value failed)."""
    def measure(s):
        hi, lo = (np.asarray(s[key]["mean"][f"bit_rpm_{m}"], dtype=float) for m in ("max", "min"))
        last, first = hi[-1] - lo[-1], hi[0] - lo[0]
        return bool(last > first) if np.isfinite(last) and np.isfinite(first) else None
    return measure


def _no_stick_slip_at_every_value(key):
    """Every member of ensemble `key` at every value free of stick-slip by the stick-slip flag that
    `drilljax simulate` prints (`drilljax.simulation.metrics.stick_slip_flag`; a failed member counts as stick-slip)."""
    return lambda s: not np.any(s[key]["members"]["stick_slip"])


CLAIMS = [
    Claim("rob.critical-speed", "ROB forward critical speed, 286 kg of impactors (Fig. 6)", 119.0, _critical("rob-modes", "forward", 119.0),
          "rpm"),
    Claim("rob.mode-peak-below-A", "ROB whirl mode at 119 rpm: its peak inside the collar (point C) lies 4.5 m below A (nodes 1.5 m apart)",
          4.5, _collar_peak("rob-modes", 119.0), "m"),
    Claim("rob-143.critical-speed", "ROB forward critical speed, 143 kg of impactors (Fig. 9)", 117.0,
          _critical("rob-143-modes", "forward", 117.0), "rpm"),
    Claim("da.critical-speed", "DA forward critical speed (Fig. 14)", 91.0, _critical("da-modes", "forward", 91.0), "rpm"),
    Claim("long.torsional-critical-speed", "1.2 km string: first torsional critical speed (Figs 20-21)", 34.0,
          _first("da-long-modes", "torsional"), "rpm"),
    Claim("kxy.growth-rate", "DA, Kxy = 7 kN/m at 93 rpm: growth rate of the least stable mode (real part of 0.46 + 9.78j)", 0.46,
          lambda s: s["kxy-modes"]["least_stable"][0], "1/s"),
    Claim("kxy.frequency", "DA, Kxy = 7 kN/m at 93 rpm: frequency of the least stable mode (imaginary part)", 9.78,
          lambda s: s["kxy-modes"]["least_stable"][1], "rad/s"),
    Claim("kxy.damping-ratio", "DA, Kxy = 7 kN/m at 93 rpm: damping ratio of the least stable mode", -0.05,
          lambda s: -s["kxy-modes"]["least_stable"][0] / np.hypot(*s["kxy-modes"]["least_stable"]), ""),
    Claim("rob-none.B", "ROB amplitude at B, no impactors", 22.0, _amp("rob-none", "B"), "mm"),
    Claim("rob-none.C", "ROB amplitude at C, no impactors", 12.0, _amp("rob-none", "C"), "mm"),
    Claim("rob-286.B", "ROB amplitude at B, 286 kg, d = 10 mm", 14.0, _amp("rob-286", "B"), "mm"),
    Claim("rob-286.C", "ROB amplitude at C, 286 kg, d = 10 mm", 8.0, _amp("rob-286", "C"), "mm"),
    Claim("rob-143.B", "ROB amplitude at B, 143 kg, d = 10 mm", 16.0, _amp("rob-143", "B"), "mm"),
    Claim("rob-143.C", "ROB amplitude at C, 143 kg, d = 10 mm", 9.0, _amp("rob-143", "C"), "mm"),
    Claim("rob-286-riding.B", "ROB amplitude at B, 286 kg, d = 10 mm, wall-riding whirl (fixed point)", 14.0,
          _amp("rob-286-riding", "B"), "mm"),
    Claim("rob-286-riding.C", "ROB amplitude at C, 286 kg, d = 10 mm, wall-riding whirl (fixed point)", 8.0,
          _amp("rob-286-riding", "C"), "mm"),
    Claim("rob-143-riding.B", "ROB amplitude at B, 143 kg, d = 10 mm, wall-riding whirl (fixed point)", 16.0,
          _amp("rob-143-riding", "B"), "mm"),
    Claim("rob-143-riding.C", "ROB amplitude at C, 143 kg, d = 10 mm, wall-riding whirl (fixed point)", 9.0,
          _amp("rob-143-riding", "C"), "mm"),
    Claim("rob-286-riding.stable", "ROB, 286 kg, d = 10 mm: the wall-riding whirl is stable", "yes",
          lambda s: s["rob-286-riding"]["stable"], kind="trend"),
    Claim("rob-143-riding.stable", "ROB, 143 kg, d = 10 mm: the wall-riding whirl is stable", "yes",
          lambda s: s["rob-143-riding"]["stable"], kind="trend"),
    Claim("rob.impactors-reduce-whirl", "ROB: impactors reduce whirl at B and C", "yes",
          lambda s: all(s["rob-286"]["amplitude_mm"][p] < s["rob-none"]["amplitude_mm"][p] for p in "BC"), kind="trend"),
    Claim("rob.heavier-suppresses-more", "ROB: 286 kg suppresses more than 143 kg (B and C)", "yes",
          lambda s: all(s["rob-286"]["amplitude_mm"][p] < s["rob-143"]["amplitude_mm"][p] for p in "BC"), kind="trend"),
    # "the lateral velocities of points B and C in impacting decrease from 200 mm/s and 115 mm/s
    # to 180 mm/s and 105 mm/s" as the impactor mass rises from 143 to 286 kg (Figs 8-10)
    Claim("rob-143.speed-B", "ROB peak lateral velocity at B, 143 kg, d = 10 mm", 200.0, _speed("rob-143", "B"), "mm/s"),
    Claim("rob-143.speed-C", "ROB peak lateral velocity at C, 143 kg, d = 10 mm", 115.0, _speed("rob-143", "C"), "mm/s"),
    Claim("rob-286.speed-B", "ROB peak lateral velocity at B, 286 kg, d = 10 mm", 180.0, _speed("rob-286", "B"), "mm/s"),
    Claim("rob-286.speed-C", "ROB peak lateral velocity at C, 286 kg, d = 10 mm", 105.0, _speed("rob-286", "C"), "mm/s"),
    Claim("rob.speeds-lower-with-286", "ROB: lateral velocities at B and C lower with 286 kg than with 143 kg", "yes",
          lambda s: all(s["rob-286"]["whirl_speed_mm_s"][p] < s["rob-143"]["whirl_speed_mm_s"][p] for p in "BC"),
          kind="trend"),
    # Fig. 10 and its discussion: the heavier impactors follow the collar less closely, so they
    # move a little faster relative to it, and by Eq. (3) dissipate more per impact.
    Claim("rob.impactor-speed-C", "ROB: the impactor at C moves faster relative to the collar with 286 kg than with 143 kg (peak speed)",
          "yes", lambda s: (s["rob-286"]["impactor_speed_mm_s"]["C"], s["rob-143"]["impactor_speed_mm_s"]["C"]),
          "mm/s", kind="exceeds"),
    Claim("clearance.B-30-20", "ROB, random starts: d = 20 mm suppresses more than d = 30 mm at B (amplitude d30 - d20)", "yes",
          _paired("rob-clearance", "amplitude_B", 0.03, 0.02), "mm", kind="paired"),
    Claim("clearance.C-30-20", "ROB, random starts: d = 20 mm suppresses more than d = 30 mm at C (amplitude d30 - d20)", "yes",
          _paired("rob-clearance", "amplitude_C", 0.03, 0.02), "mm", kind="paired"),
    Claim("clearance.C-10-20", "ROB, random starts: d = 10 mm leaves more whirl at C than d = 20 mm (amplitude d10 - d20)", "yes",
          _paired("rob-clearance", "amplitude_C", 0.01, 0.02), "mm", kind="paired"),
    Claim("clearance.rate-20-30", "ROB, random starts: impacts more frequent at d = 20 mm than at 30 mm (impact rate d20 - d30)",
          "yes", _paired("rob-clearance", "impact_rate", 0.02, 0.03), "1/s", kind="paired"),
    Claim("clearance.rate-10-20", "ROB, random starts: impacts more frequent at d = 10 mm than at 20 mm (impact rate d10 - d20)",
          "yes", _paired("rob-clearance", "impact_rate", 0.01, 0.02), "1/s", kind="paired"),
    # The paper's evidence for "collides more frequently" is a collision-state plot (1 in contact,
    # 0 not; Figs 12-13), which shows how much of the time an impactor touches as well as how
    # often it starts to: riding its wall, it touches nearly all the time and starts few contacts.
    Claim("clearance.fraction-20-30", "ROB, random starts: in contact more of the time at d = 20 mm than at 30 mm (contact fraction d20 - d30)",
          "yes", _paired("rob-clearance", "contact_fraction", 0.02, 0.03), "", kind="paired"),
    Claim("clearance.fraction-10-20", "ROB, random starts: in contact more of the time at d = 10 mm than at 20 mm (contact fraction d10 - d20)",
          "yes", _paired("rob-clearance", "contact_fraction", 0.01, 0.02), "", kind="paired"),
    # Why a smaller clearance can suppress less (the paper's discussion of Figs 12-13): the impactor
    # follows the collar more closely, so it strikes its wall more slowly, and by Eq. (3) a slower
    # impact keeps more of its energy. The impact speed is the approach speed before each onset.
    Claim("clearance.speed-20-10", "ROB, random starts: impactors strike their walls more slowly at d = 10 mm than at 20 mm "
          "(impact speed d20 - d10)", "yes", _paired("rob-clearance", "impact_speed", 0.02, 0.01), "m/s",
          kind="paired"),
    Claim("clearance.speed-30-20", "ROB, random starts: impactors strike their walls more slowly at d = 20 mm than at 30 mm "
          "(impact speed d30 - d20)", "yes", _paired("rob-clearance", "impact_speed", 0.03, 0.02), "m/s",
          kind="paired"),
    Claim("da-none.D", "DA amplitude at D, no dampers", 14.0, _amp("da-none", "D"), "mm"),
    Claim("da-even.D", "DA amplitude at D, even masses (mean of random impactor starts)", 7.0,
          _mean("da-even-random", "amplitude_D"), "mm", kind="mean"),
    Claim("da-mode.D", "DA amplitude at D, mode-oriented masses (mean of random impactor starts)", 4.0,
          _mean("da-mode-random", "amplitude_D"), "mm", kind="mean"),
    Claim("da.mode-below-even", "DA, random starts: mode-oriented masses suppress more than even (amplitude at D, even - mode)", "yes",
          _paired_between("da-even-random", "da-mode-random", "amplitude_D"), "mm", kind="paired"),
    Claim("da-none.overspeed", "DA Coulomb, no dampers: peak bit speed / top-drive speed", 2.0,
          lambda s: s["da-none"]["bit_rpm"]["max"] / s["da-none"]["top_drive_rpm"], ""),
    Claim("da-none.stick-slip", "DA Coulomb, no dampers: stick-slip", "yes", lambda s: s["da-none"]["stick_slip"], kind="trend"),
    Claim("da-even.no-stick-slip", "DA Coulomb with torsional damper (mu_A = 0.002): no stick-slip", "yes",
          lambda s: not s["da-even"]["stick_slip"], kind="trend"),
    Claim("st-mu035.min", "DA Stribeck, mu_A = 0.35, lambda = 0.02: limit-cycle minimum (mean of random impactor starts)", 77.0,
          _mean("st-mu035-random", "bit_rpm_min"), "rpm", kind="mean"),
    Claim("st-mu035.max", "DA Stribeck, mu_A = 0.35, lambda = 0.02: limit-cycle maximum (mean of random impactor starts)", 105.0,
          _mean("st-mu035-random", "bit_rpm_max"), "rpm", kind="mean"),
    Claim("st-mode.no-stick-slip", "DA Stribeck with damper (mu_A = 0.002): no stick-slip", "yes",
          lambda s: not s["st-mode"]["stick_slip"], kind="trend"),
    Claim("long-c-none.stick-slip", "1.2 km, Coulomb 30 kN: stick-slip without dampers", "yes", lambda s: s["long-c-none"]["stick_slip"], kind="trend"),
    Claim("long-c.no-stick-slip", "1.2 km, Coulomb 30 kN: suppressed with dampers", "yes", lambda s: not s["long-c"]["stick_slip"], kind="trend"),
    Claim("long-c-wob.no-stick-slip", "1.2 km, Coulomb: suppressed with dampers at every WOB from 1 to 30 kN (2 random impactor starts each)",
          "yes", _no_stick_slip_at_every_value("long-c-wob"), kind="trend"),
    # "The speed oscillation will increase as WOB increases so the parametric study starts at zero WOB"
    Claim("long-c-wob.swing-grows", "1.2 km, Coulomb with dampers: the bit's speed oscillation is wider at 30 kN than at 1 kN "
          "(top drive at 34 rpm from t = 0)", "yes", _swing_grows("long-c-wob"), kind="trend"),
    Claim("long-c-up-wob.swing-grows", "1.2 km, Coulomb with dampers, top drive spun up over 10 s: the speed oscillation is wider at 30 kN "
          "than at 1 kN", "yes", _swing_grows("long-c-up-wob"), kind="trend"),
    Claim("long-c-up-wob.no-stick-slip", "1.2 km, Coulomb, top drive spun up over 10 s: suppressed with dampers at 1, 10 and 30 kN "
          "(2 random impactor starts each)", "yes", _no_stick_slip_at_every_value("long-c-up-wob"), kind="trend"),
    Claim("long-s.no-stick-slip", "1.2 km, Stribeck 3 kN: suppressed with dampers", "yes", lambda s: not s["long-s"]["stick_slip"], kind="trend"),
    Claim("kxy-none.D", "Kxy = 7 kN/m, no dampers: amplitude at D after 10 s", 400.0, _amp("kxy-none", "D"), "mm"),
    Claim("kxy.D", "Kxy = 7 kN/m with dampers: amplitude at D", 12.0, _amp("kxy", "D"), "mm"),
    Claim("kxy-none.unstable", "Kxy = 7 kN/m Coulomb, no dampers: unstable (the whirl at D grows over 6-10 s)", "yes",
          _growing("kxy-none"), kind="trend"),
    Claim("kxy.stable", "Kxy = 7 kN/m Coulomb with dampers: stable (the whirl at D does not grow over 6-10 s)", "yes",
          _stable("kxy"), kind="trend"),
    Claim("kxy-none.stick-slip", "Kxy = 7 kN/m Coulomb, no dampers: stick-slip (Fig. 22, 8-10 s)", "yes",
          lambda s: s["kxy-none"]["stick_slip"], kind="trend"),
    Claim("kxy.no-stick-slip", "Kxy = 7 kN/m Coulomb with dampers: stick-slip completely suppressed", "yes",
          lambda s: not s["kxy"]["stick_slip"], kind="trend"),
    Claim("kxy-st-none.unstable", "Kxy = 7 kN/m Stribeck, no dampers: unstable (the whirl at D grows over 6-10 s; Fig. 23)", "yes",
          _growing("kxy-st-none"), kind="trend"),
    Claim("kxy-st.stable", "Kxy = 7 kN/m Stribeck with dampers: stable (the whirl at D does not grow over 6-10 s)", "yes",
          _stable("kxy-st"), kind="trend"),
]
