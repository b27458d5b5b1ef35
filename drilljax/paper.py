"""The paper's simulations (Hu, Palazzolo & Karkoub 2016, Figs 7-23) and the numbers it states.

Each `Run` is a built-in case plus overrides; each `Ensemble` is a case run at
every value of one design axis from the same set of random impactor starts
(`drilljax.ensemble`); each `Claim` is a number or a trend the paper states, with
a function that measures the same quantity from drilljax's results (`summaries`:
run key -> `metrics.summary` dict; ensemble key -> `ensemble_summary` dict; steady run
key -> `steady_summary` dict; modal run key -> `modal_summary` dict). A `SteadyRun` is a
wall-riding fixed point (`drilljax.steady`), a `ModalRun` the linear model of a case (`drilljax modes`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

EVEN = "impactors.masses=[31.8, 31.8, 31.8, 31.8, 31.8, 31.8, 31.8, 31.8, 31.8]"
HALF = "impactors.masses=[15.9, 15.9, 15.9, 15.9, 15.9, 15.9, 15.9, 15.9, 15.9]"
MODE = "impactors.masses=[15.9, 15.9, 31.8, 47.7, 63.6, 47.7, 31.8, 15.9, 15.9]"
OFF = ("impactors.enabled=false", "torsional_damper.enabled=false")
SPIN_UP = "operation.spin_up=10.0"  # s: the top drive accelerated from rest (docs/assumptions.md, "1.2 km string")
STRIBECK = ("bit.model='stribeck'", "bit.static_torque=200.0")
ST_D20 = (MODE, *STRIBECK, "impactors.clearance=0.02")  # the Stribeck runs with dampers (Figs 17, 19)
ST_MU035 = (*ST_D20, "torsional_damper.friction=0.35")
KXY = ("cross_coupling.kxy=7000.0", "operation.rpm=93.0")  # Figs 22-23
KXY_D20 = (MODE, "impactors.clearance=0.02", *KXY)  # with dampers: mode-oriented, d = 20 mm


@dataclass(frozen=True)
class Run:
    key: str
    case: str
    overrides: tuple[str, ...]
    label: str
    duration: float = 10.0
    # Key of an `Ensemble`: start from a random start drawn with that ensemble's first PRNG key
    # for this run's own case. Where the run's case has the ensemble's clearance, spin and
    # impactor count, that is the ensemble's first start (tests/test_reproduce.py).
    ensemble: str | None = None


@dataclass(frozen=True)
class Ensemble:
    """`case` with `overrides` at each of `values` of the case key `axis`, every value run
    from the same `members` random impactor starts (``quick_members`` with ``--quick``)."""

    key: str
    case: str
    overrides: tuple[str, ...]
    axis: str
    values: tuple[float, ...]
    label: str
    members: int = 12
    quick_members: int = 4
    duration: float = 10.0

    def __post_init__(self):
        if min(self.members, self.quick_members) < 2:
            raise ValueError(f"ensemble {self.key!r}: members and quick_members must be at least 2 "
                             f"(a standard error needs two starts), got {self.members}, {self.quick_members}")


ENSEMBLE_SEED = 0


@dataclass(frozen=True)
class SteadyRun:
    """A synchronous-whirl fixed point with every impactor riding its wall (`drilljax.steady`):
    no duration and no start. Its summary carries whether drilljax finds it stable."""

    key: str
    case: str
    overrides: tuple[str, ...]
    label: str


# The paper's ROB amplitudes with impactors are those of the wall-riding whirl, where drilljax's
# ROB transients (RUNS) settle after some 100 s (docs/assumptions.md, "ROB with impactors"). The riding
# impactors roll without slip, so the whirl's stability hangs on the friction law's slope at zero
# slip, which the sliding smoothing width sets, against the paper's damping of the turning line
# of centres: at the default 10 mm/s it is unstable (+0.034 and +0.107 /s; the 143 kg transient
# chatters about it), from 1 mm/s on stable and settled (-0.063 and -0.060 /s at 1 and 0.2 mm/s
# alike; with `impactors.damping_along = 'normal'` stable at every width). Its amplitudes do not
# depend on the width.
RIDING_SMOOTHING = "smoothing.sliding_speed=0.001"
STEADY_RUNS = [
    SteadyRun("rob-286-riding", "rob", (EVEN, RIDING_SMOOTHING),
              "ROB 119 rpm, 286 kg, d = 10 mm, impactors riding their walls"),
    SteadyRun("rob-143-riding", "rob", (HALF, "operation.rpm=117.0", RIDING_SMOOTHING),
              "ROB 117 rpm, 143 kg, d = 10 mm, impactors riding their walls"),
]


@dataclass(frozen=True)
class ModalRun:
    """The linear model of a case (`drilljax.modal_analysis`, what `drilljax modes` prints): its
    critical speeds in 0-300 rpm, with the lateral shapes, and its least stable mode at `rpm`
    (default: the case's). In the linear model the impactors act through their weight only."""

    key: str
    case: str
    overrides: tuple[str, ...]
    label: str
    rpm: float | None = None


MODAL_RUNS = [
    ModalRun("rob-modes", "rob", (EVEN,), "ROB, 286 kg of impactors"),
    ModalRun("rob-143-modes", "rob", (HALF,), "ROB, 143 kg of impactors"),
    ModalRun("da-modes", "da", (), "DA"),
    ModalRun("da-long-modes", "da-long", (), "1.2 km string"),
    ModalRun("kxy-modes", "da", (KXY[0],), "DA, Kxy 7 kN/m, at 93 rpm", rpm=93.0),
]


RUNS = [
    Run("rob-none", "rob", ("impactors.enabled=false",), "ROB 119 rpm, no impactors"),
    # With impactors the ROB whirl settles slowly, at the hanging string's overdamped pendulum
    # root (-0.063 /s, a 15.8 s time constant; `drilljax modes rob` prints it): the first impacts
    # push the orbit's centre off the axis and it drifts back at that rate. After 10 s B is still
    # 23 % above its settled value, after 100 s within 0.1 %, on the wall-riding whirl
    # (docs/assumptions.md, "ROB with impactors").
    Run("rob-286", "rob", (EVEN,), "ROB 119 rpm, 286 kg, d = 10 mm", 100.0),
    Run("rob-143", "rob", (HALF, "operation.rpm=117.0"), "ROB 117 rpm, 143 kg, d = 10 mm", 100.0),
    # The clearance comparison's first start, as long as its ensemble (ENSEMBLES).
    Run("rob-d10r", "rob", (EVEN,), "ROB 119 rpm, 286 kg, d = 10 mm, random start", 60.0, ensemble="rob-clearance"),
    Run("rob-d20r", "rob", (EVEN, "impactors.clearance=0.02"), "ROB 119 rpm, 286 kg, d = 20 mm, random start",
        60.0, ensemble="rob-clearance"),
    Run("rob-d30r", "rob", (EVEN, "impactors.clearance=0.03"), "ROB 119 rpm, 286 kg, d = 30 mm, random start",
        60.0, ensemble="rob-clearance"),
    Run("da-none", "da", OFF, "DA 91 rpm Coulomb, no dampers"),
    Run("da-even", "da", (EVEN,), "DA 91 rpm Coulomb, even masses, mu_A = 0.002, random start",
        ensemble="da-even-random"),
    Run("da-mode", "da", (MODE,), "DA 91 rpm Coulomb, mode-oriented masses, random start", ensemble="da-mode-random"),
    Run("da-mu035", "da", (EVEN, "torsional_damper.friction=0.35"), "DA 91 rpm Coulomb, even, mu_A = 0.35, random start",
        ensemble="da-even-random"),
    Run("st-none", "da", OFF + STRIBECK, "DA 91 rpm Stribeck, no dampers"),
    Run("st-mode", "da", ST_D20,
        "DA Stribeck, mode-oriented, d = 20 mm, random start", ensemble="st-mu035-random"),
    Run("st-mu035", "da", ST_MU035, "DA Stribeck, d = 20 mm, mu_A = 0.35, random start", ensemble="st-mu035-random"),
    # The 1.2 km string has no torsional mud damping: started from rest, its bit swings at the
    # first torsional mode (3.6 rad/s) for as long as nothing damps it. Without the damper the
    # swing does not decay; with it, it decays slowly (after 20 s both swing alike, 12.8-54.2
    # against 11.8-56.4 rpm; after 100 s its half-range is 62 % of its start's). These runs were
    # 20 s long and are 100 s since that time course was measured (docs/assumptions.md, "1.2 km string").
    Run("long-c-none", "da-long", OFF + ("operation.wob=30000.0",), "1.2 km Coulomb 30 kN, no dampers", 100.0),
    Run("long-c", "da-long", ("operation.wob=30000.0",), "1.2 km Coulomb 30 kN, dampers", 100.0),
    Run("long-s-none", "da-long", OFF + (STRIBECK[0], "operation.wob=3000.0"), "1.2 km Stribeck 3 kN, no dampers",
        100.0),
    Run("long-s", "da-long", (STRIBECK[0], "operation.wob=3000.0"), "1.2 km Stribeck 3 kN, dampers", 100.0),
    Run("kxy-none", "da", OFF + KXY, "Kxy 7 kN/m 93 rpm, no dampers"),
    Run("kxy", "da", KXY_D20, "Kxy 7 kN/m 93 rpm, dampers, mode-oriented, d = 20 mm, random start",
        ensemble="st-mu035-random"),
    Run("kxy-st-none", "da", OFF + STRIBECK + KXY, "Kxy 7 kN/m 93 rpm Stribeck, no dampers"),
    Run("kxy-st", "da", (*KXY_D20, *STRIBECK),
        "Kxy 7 kN/m 93 rpm Stribeck, dampers, mode-oriented, d = 20 mm, random start", ensemble="st-mu035-random"),
]


# Runs whose collar orbit the paper shows inside the clearance at every impactor station need
# impactors that are already moving: an impactor at rest in the middle of its cup is never
# reached by such an orbit, yet the paper's impactors suppress it. So the clearance comparison
# (Figs 11-13, orbits below 20 mm), the DA runs with impactors (Figs 15-19: 7 and 4 mm at
# d = 10 mm) and the Kxy runs with dampers (Fig. 22: 12 mm at d = 20 mm; Fig. 23) start from
# random impactor states; the ensembles below measure how much the result depends on which.
# The Kxy runs (93 rpm) borrow a key only: their spin scales their impactors' start speeds, and
# no ensemble runs their cases.
ENSEMBLES = [
    # 60 s runs: the ROB whirl settles at the overdamped pendulum root (15.8 s, see RUNS), so
    # after 10 s every clearance is still far from settled (C at 10 mm: 10.30 mm after 10 s,
    # 7.75 mm after 60 s; B's spread over the starts falls from 0.52 to 0.02 mm). 12 starts:
    # settled, each trend but C at 20 against 30 mm resolves with them; that one is small if
    # it is there at all (-0.03 to +0.34 mm of about 7 in two evaluations of the same starts,
    # whose settled motion at 20 and 30 mm is chaotic down to rounding; +0.04 +- 0.06 mm from
    # 36 starts, about 2.4 CPU hours; docs/assumptions.md, "Clearance comparison").
    Ensemble("rob-clearance", "rob", (EVEN,), "impactors.clearance", (0.01, 0.02, 0.03),
             "ROB 119 rpm, 286 kg, d = 10 / 20 / 30 mm, random impactor starts", members=12, duration=60.0),
    Ensemble("da-even-random", "da", (EVEN,), "impactors.clearance", (0.01,),
             "DA 91 rpm Coulomb, even masses, d = 10 mm, random impactor starts", members=6, quick_members=2),
    Ensemble("da-mode-random", "da", (MODE,), "impactors.clearance", (0.01,),
             "DA 91 rpm Coulomb, mode-oriented masses, d = 10 mm, random impactor starts", members=6, quick_members=2),
    # "suppressed up to 30 kN" (Fig. 20): the Coulomb string with the dampers over a range of WOB,
    # 100 s like the 1.2 km runs
    Ensemble("long-c-wob", "da-long", (), "operation.wob", (1000.0, 2000.0, 5000.0, 10000.0, 15000.0, 20000.0, 30000.0),
             "1.2 km Coulomb with dampers, WOB 1-30 kN, random impactor starts", members=2, quick_members=2,
             duration=100.0),
    # The same with the top drive spun up over 10 s instead of turning at 34 rpm from t = 0: the
    # paper's "the speed oscillation will increase as WOB increases" holds after a spin-up and not
    # after the sudden start (docs/assumptions.md, "1.2 km string")
    Ensemble("long-c-up-wob", "da-long", (SPIN_UP,), "operation.wob", (1000.0, 10000.0, 30000.0),
             "1.2 km Coulomb with dampers, top drive spun up over 10 s, WOB 1 / 10 / 30 kN, random impactor starts",
             members=2, quick_members=2, duration=100.0),
    Ensemble("st-mu035-random", "da", ST_MU035, "impactors.clearance", (0.02,),
             "DA 91 rpm Stribeck, mode-oriented, d = 20 mm, mu_A = 0.35, random impactor starts",
             members=6, quick_members=2),
]


@dataclass(frozen=True)
class Claim:
    text: str
    paper: float | str
    measure: object = field(repr=False)  # summaries -> float | bool
    unit: str = ""
    kind: str = "value"  # "value": within 25 %; "mean": the same for an ensemble mean, measured
    # as (mean, standard error, starts); "trend": a boolean the paper asserts;
    # "paired": a trend over an ensemble, measured as (mean, standard error, starts) of the
    # per-start difference that the paper says is positive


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


# A Kxy run is "unstable" if its whirl at D still grows from the window before the final one to
# the final one (`metrics.whirl_growth_rate`) faster than a tenth of the paper's 0.46 /s, and
# "stable" if it does not: a large but steady forced whirl is not an instability (without
# dampers the linearly stable 4 kN/m string whirls at 53 mm).
KXY_GROWTH_PER_S = 0.046


def _growing(key):
    return lambda s: s[key]["whirl_growth_per_s"]["D"] > KXY_GROWTH_PER_S


def _swing_grows(key):
    """Whether the bit speed's swing over the final window (max - min, mean over the starts) is
    larger at the last value of ensemble `key` than at its first (the WOB trend of the 1.2 km runs)."""
    def measure(s):
        hi, lo = (np.asarray(s[key]["mean"][f"bit_rpm_{m}"], dtype=float) for m in ("max", "min"))
        return bool(hi[-1] - lo[-1] > hi[0] - lo[0])
    return measure


def _no_stick_slip_at_every_value(key):
    """Every member of ensemble `key` at every value free of stick-slip by the stick-slip flag that
    `drilljax simulate` prints (`drilljax.metrics.stick_slip_flag`; a failed member counts as stick-slip)."""
    return lambda s: not np.any(s[key]["members"]["stick_slip"])


CLAIMS = [
    Claim("ROB forward critical speed, 286 kg of impactors (Fig. 6)", 119.0, _critical("rob-modes", "forward", 119.0),
          "rpm"),
    Claim("ROB whirl mode at 119 rpm: its peak inside the collar (point C) lies 4.5 m below A (nodes 1.5 m apart)",
          4.5, _collar_peak("rob-modes", 119.0), "m"),
    Claim("ROB forward critical speed, 143 kg of impactors (Fig. 9)", 117.0,
          _critical("rob-143-modes", "forward", 117.0), "rpm"),
    Claim("DA forward critical speed (Fig. 14)", 91.0, _critical("da-modes", "forward", 91.0), "rpm"),
    Claim("1.2 km string: first torsional critical speed (Figs 20-21)", 34.0,
          _first("da-long-modes", "torsional"), "rpm"),
    Claim("DA, Kxy = 7 kN/m at 93 rpm: growth rate of the least stable mode (real part of 0.46 + 9.78j)", 0.46,
          lambda s: s["kxy-modes"]["least_stable"][0], "1/s"),
    Claim("DA, Kxy = 7 kN/m at 93 rpm: frequency of the least stable mode (imaginary part)", 9.78,
          lambda s: s["kxy-modes"]["least_stable"][1], "rad/s"),
    Claim("DA, Kxy = 7 kN/m at 93 rpm: damping ratio of the least stable mode", -0.05,
          lambda s: -s["kxy-modes"]["least_stable"][0] / np.hypot(*s["kxy-modes"]["least_stable"]), ""),
    Claim("ROB amplitude at B, no impactors", 22.0, _amp("rob-none", "B"), "mm"),
    Claim("ROB amplitude at C, no impactors", 12.0, _amp("rob-none", "C"), "mm"),
    Claim("ROB amplitude at B, 286 kg, d = 10 mm", 14.0, _amp("rob-286", "B"), "mm"),
    Claim("ROB amplitude at C, 286 kg, d = 10 mm", 8.0, _amp("rob-286", "C"), "mm"),
    Claim("ROB amplitude at B, 143 kg, d = 10 mm", 16.0, _amp("rob-143", "B"), "mm"),
    Claim("ROB amplitude at C, 143 kg, d = 10 mm", 9.0, _amp("rob-143", "C"), "mm"),
    Claim("ROB amplitude at B, 286 kg, d = 10 mm, wall-riding whirl (fixed point)", 14.0,
          _amp("rob-286-riding", "B"), "mm"),
    Claim("ROB amplitude at C, 286 kg, d = 10 mm, wall-riding whirl (fixed point)", 8.0,
          _amp("rob-286-riding", "C"), "mm"),
    Claim("ROB amplitude at B, 143 kg, d = 10 mm, wall-riding whirl (fixed point)", 16.0,
          _amp("rob-143-riding", "B"), "mm"),
    Claim("ROB amplitude at C, 143 kg, d = 10 mm, wall-riding whirl (fixed point)", 9.0,
          _amp("rob-143-riding", "C"), "mm"),
    Claim("ROB, 286 kg, d = 10 mm: the wall-riding whirl is stable (friction smoothing 1 mm/s)", "yes",
          lambda s: s["rob-286-riding"]["stable"], kind="trend"),
    Claim("ROB, 143 kg, d = 10 mm: the wall-riding whirl is stable (friction smoothing 1 mm/s)", "yes",
          lambda s: s["rob-143-riding"]["stable"], kind="trend"),
    Claim("ROB: impactors reduce whirl at B and C", "yes",
          lambda s: all(s["rob-286"]["amplitude_mm"][p] < s["rob-none"]["amplitude_mm"][p] for p in "BC"), kind="trend"),
    Claim("ROB: 286 kg suppresses more than 143 kg (B and C)", "yes",
          lambda s: all(s["rob-286"]["amplitude_mm"][p] < s["rob-143"]["amplitude_mm"][p] for p in "BC"), kind="trend"),
    # "the lateral velocities of points B and C in impacting decrease from 200 mm/s and 115 mm/s
    # to 180 mm/s and 105 mm/s" as the impactor mass rises from 143 to 286 kg (Figs 8-10)
    Claim("ROB peak lateral velocity at B, 143 kg, d = 10 mm", 200.0, _speed("rob-143", "B"), "mm/s"),
    Claim("ROB peak lateral velocity at C, 143 kg, d = 10 mm", 115.0, _speed("rob-143", "C"), "mm/s"),
    Claim("ROB peak lateral velocity at B, 286 kg, d = 10 mm", 180.0, _speed("rob-286", "B"), "mm/s"),
    Claim("ROB peak lateral velocity at C, 286 kg, d = 10 mm", 105.0, _speed("rob-286", "C"), "mm/s"),
    Claim("ROB: lateral velocities at B and C lower with 286 kg than with 143 kg", "yes",
          lambda s: all(s["rob-286"]["whirl_speed_mm_s"][p] < s["rob-143"]["whirl_speed_mm_s"][p] for p in "BC"),
          kind="trend"),
    # Fig. 10 and its discussion: the heavier impactors follow the collar less closely, so they
    # move a little faster relative to it, and by Eq. (3) dissipate more per impact.
    Claim("ROB: the impactor at C moves faster relative to the collar with 286 kg than with 143 kg (peak speed)",
          "yes", lambda s: s["rob-286"]["impactor_speed_mm_s"]["C"] > s["rob-143"]["impactor_speed_mm_s"]["C"],
          kind="trend"),
    Claim("ROB, random starts: d = 20 mm suppresses more than d = 30 mm at B (amplitude d30 - d20)", "yes",
          _paired("rob-clearance", "amplitude_B", 0.03, 0.02), "mm", kind="paired"),
    Claim("ROB, random starts: d = 20 mm suppresses more than d = 30 mm at C (amplitude d30 - d20)", "yes",
          _paired("rob-clearance", "amplitude_C", 0.03, 0.02), "mm", kind="paired"),
    Claim("ROB, random starts: d = 10 mm leaves more whirl at C than d = 20 mm (amplitude d10 - d20)", "yes",
          _paired("rob-clearance", "amplitude_C", 0.01, 0.02), "mm", kind="paired"),
    Claim("ROB, random starts: impacts more frequent at d = 20 mm than at 30 mm (impact rate d20 - d30)",
          "yes", _paired("rob-clearance", "impact_rate", 0.02, 0.03), "1/s", kind="paired"),
    Claim("ROB, random starts: impacts more frequent at d = 10 mm than at 20 mm (impact rate d10 - d20)",
          "yes", _paired("rob-clearance", "impact_rate", 0.01, 0.02), "1/s", kind="paired"),
    # The paper's evidence for "collides more frequently" is a collision-state plot (1 in contact,
    # 0 not; Figs 12-13), which shows how much of the time an impactor touches as well as how
    # often it starts to: riding its wall, it touches nearly all the time and starts few contacts.
    Claim("ROB, random starts: in contact more of the time at d = 20 mm than at 30 mm (contact fraction d20 - d30)",
          "yes", _paired("rob-clearance", "contact_fraction", 0.02, 0.03), "", kind="paired"),
    Claim("ROB, random starts: in contact more of the time at d = 10 mm than at 20 mm (contact fraction d10 - d20)",
          "yes", _paired("rob-clearance", "contact_fraction", 0.01, 0.02), "", kind="paired"),
    # Why a smaller clearance can suppress less (the paper's discussion of Figs 12-13): the impactor
    # follows the collar more closely, so it strikes its wall more slowly, and by Eq. (3) a slower
    # impact keeps more of its energy. The impact speed is the approach speed before each onset.
    Claim("ROB, random starts: impactors strike their walls more slowly at d = 10 mm than at 20 mm "
          "(impact speed d20 - d10)", "yes", _paired("rob-clearance", "impact_speed", 0.02, 0.01), "m/s",
          kind="paired"),
    Claim("ROB, random starts: impactors strike their walls more slowly at d = 20 mm than at 30 mm "
          "(impact speed d30 - d20)", "yes", _paired("rob-clearance", "impact_speed", 0.03, 0.02), "m/s",
          kind="paired"),
    Claim("DA amplitude at D, no dampers", 14.0, _amp("da-none", "D"), "mm"),
    Claim("DA amplitude at D, even masses (mean of random impactor starts)", 7.0,
          _mean("da-even-random", "amplitude_D"), "mm", kind="mean"),
    Claim("DA amplitude at D, mode-oriented masses (mean of random impactor starts)", 4.0,
          _mean("da-mode-random", "amplitude_D"), "mm", kind="mean"),
    Claim("DA, random starts: mode-oriented masses suppress more than even (amplitude at D, even - mode)", "yes",
          _paired_between("da-even-random", "da-mode-random", "amplitude_D"), "mm", kind="paired"),
    Claim("DA Coulomb, no dampers: peak bit speed / top-drive speed", 2.0,
          lambda s: s["da-none"]["bit_rpm"]["max"] / 91.0, ""),
    Claim("DA Coulomb, no dampers: stick-slip", "yes", lambda s: s["da-none"]["stick_slip"], kind="trend"),
    Claim("DA Coulomb with torsional damper (mu_A = 0.002): no stick-slip", "yes",
          lambda s: not s["da-even"]["stick_slip"], kind="trend"),
    Claim("DA Stribeck, mu_A = 0.35, lambda = 0.02: limit-cycle minimum (mean of random impactor starts)", 77.0,
          _mean("st-mu035-random", "bit_rpm_min"), "rpm", kind="mean"),
    Claim("DA Stribeck, mu_A = 0.35, lambda = 0.02: limit-cycle maximum (mean of random impactor starts)", 105.0,
          _mean("st-mu035-random", "bit_rpm_max"), "rpm", kind="mean"),
    Claim("DA Stribeck with damper (mu_A = 0.002): no stick-slip", "yes",
          lambda s: not s["st-mode"]["stick_slip"], kind="trend"),
    Claim("1.2 km, Coulomb 30 kN: stick-slip without dampers", "yes", lambda s: s["long-c-none"]["stick_slip"], kind="trend"),
    Claim("1.2 km, Coulomb 30 kN: suppressed with dampers", "yes", lambda s: not s["long-c"]["stick_slip"], kind="trend"),
    Claim("1.2 km, Coulomb: suppressed with dampers at every WOB from 1 to 30 kN (2 random impactor starts each)",
          "yes", _no_stick_slip_at_every_value("long-c-wob"), kind="trend"),
    # "The speed oscillation will increase as WOB increases so the parametric study starts at zero WOB"
    Claim("1.2 km, Coulomb with dampers: the bit's speed oscillation is wider at 30 kN than at 1 kN "
          "(top drive at 34 rpm from t = 0)", "yes", _swing_grows("long-c-wob"), kind="trend"),
    Claim("1.2 km, Coulomb with dampers, top drive spun up over 10 s: the speed oscillation is wider at 30 kN "
          "than at 1 kN", "yes", _swing_grows("long-c-up-wob"), kind="trend"),
    Claim("1.2 km, Coulomb, top drive spun up over 10 s: suppressed with dampers at 1, 10 and 30 kN "
          "(2 random impactor starts each)", "yes", _no_stick_slip_at_every_value("long-c-up-wob"), kind="trend"),
    Claim("1.2 km, Stribeck 3 kN: suppressed with dampers", "yes", lambda s: not s["long-s"]["stick_slip"], kind="trend"),
    Claim("Kxy = 7 kN/m, no dampers: amplitude at D after 10 s", 400.0, _amp("kxy-none", "D"), "mm"),
    Claim("Kxy = 7 kN/m with dampers: amplitude at D", 12.0, _amp("kxy", "D"), "mm"),
    Claim("Kxy = 7 kN/m Coulomb, no dampers: unstable (the whirl at D grows over 6-10 s)", "yes",
          _growing("kxy-none"), kind="trend"),
    Claim("Kxy = 7 kN/m Coulomb with dampers: stable (the whirl at D does not grow over 6-10 s)", "yes",
          lambda s: not _growing("kxy")(s), kind="trend"),
    Claim("Kxy = 7 kN/m Coulomb, no dampers: stick-slip (Fig. 22, 8-10 s)", "yes",
          lambda s: s["kxy-none"]["stick_slip"], kind="trend"),
    Claim("Kxy = 7 kN/m Coulomb with dampers: stick-slip completely suppressed", "yes",
          lambda s: not s["kxy"]["stick_slip"], kind="trend"),
    Claim("Kxy = 7 kN/m Stribeck, no dampers: unstable (the whirl at D grows over 6-10 s; Fig. 23)", "yes",
          _growing("kxy-st-none"), kind="trend"),
    Claim("Kxy = 7 kN/m Stribeck with dampers: stable (the whirl at D does not grow over 6-10 s)", "yes",
          lambda s: not _growing("kxy-st")(s), kind="trend"),
]

# Impactor figures: (file stem, title, [(run key, legend)], point); `drilljax.plots.impactor_orbits`
IMPACTOR_FIGURES = [
    ("fig12-13_rob_impactor", "ROB: impactor at C relative to the collar, one random start",
     [("rob-d10r", "d = 10 mm"), ("rob-d20r", "d = 20 mm"), ("rob-d30r", "d = 30 mm")], "C"),
]

# Figure groups: (file stem, title, [(run key, legend)], point, show bit speed)
FIGURES = [
    ("fig07-09_rob_B", "ROB: displacement and velocity at B", [("rob-none", "no impactors"), ("rob-286", "286 kg"),
                                                                ("rob-143", "143 kg, 117 rpm")], "B", False),
    ("fig08-09_rob_C", "ROB: displacement and velocity at C", [("rob-none", "no impactors"), ("rob-286", "286 kg"),
                                                                ("rob-143", "143 kg, 117 rpm")], "C", False),
    ("fig11-13_rob_clearance", "ROB: clearance 10 / 20 / 30 mm at C, one random impactor start",
     [("rob-d10r", "d = 10 mm"), ("rob-d20r", "d = 20 mm"), ("rob-d30r", "d = 30 mm")], "C", False),
    ("fig15-16_da_coulomb", "DA Coulomb at 91 rpm, point D", [("da-none", "no dampers"), ("da-even", "even"),
                                                              ("da-mode", "mode-oriented")], "D", True),
    ("fig17-19_da_stribeck", "DA Stribeck at 91 rpm, point D", [("st-none", "no dampers"), ("st-mode", "mu_A = 0.002"),
                                                                ("st-mu035", "mu_A = 0.35")], "D", True),
    ("fig18_da_mu035", "DA Coulomb, mu_A = 0.35, point D", [("da-even", "mu_A = 0.002"), ("da-mu035", "mu_A = 0.35")], "D", True),
    ("fig20-21_da_long", "1.2 km string at 34 rpm", [("long-c-none", "Coulomb 30 kN, none"), ("long-c", "Coulomb 30 kN, dampers"),
                                                     ("long-s-none", "Stribeck 3 kN, none"), ("long-s", "Stribeck 3 kN, dampers")],
     "D", True),
    ("fig22_kxy", "Cross-coupled stiffness 7 kN/m at 93 rpm, Coulomb, point D",
     [("kxy-none", "no dampers"), ("kxy", "dampers")], "D", True),
    ("fig23_kxy_stribeck", "Cross-coupled stiffness 7 kN/m at 93 rpm, Stribeck, point D",
     [("kxy-st-none", "no dampers"), ("kxy-st", "dampers")], "D", True),
]
