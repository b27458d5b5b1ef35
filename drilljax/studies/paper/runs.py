"""The paper's simulations (Hu, Palazzolo & Karkoub 2016, Figs 7-23) and its figures.

Each `Run` is a built-in case plus overrides; each `Ensemble` is a case run at
every value of one design axis from the same set of random impactor starts
(`drilljax.simulation.starts`). A `SteadyRun` is a wall-riding fixed point (`drilljax.analysis.steady`), a
`ModalRun` the linear model of a case (`drilljax modes`). The numbers the paper states, and how
each is measured from these runs, are in `drilljax.studies.paper.claims`.
"""

from __future__ import annotations

from dataclasses import dataclass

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
    """A synchronous-whirl fixed point with every impactor riding its wall (`drilljax.analysis.steady`):
    no duration and no start. Its summary carries whether drilljax finds it stable."""

    key: str
    case: str
    overrides: tuple[str, ...]
    label: str


# The paper's ROB amplitudes with impactors are those of the wall-riding whirl, where drilljax's
# ROB transients (RUNS) settle after some 100 s (docs/paper-comparison.md, "ROB with impactors").
STEADY_RUNS = [
    SteadyRun("rob-286-riding", "rob", (EVEN,),
              "ROB 119 rpm, 286 kg, d = 10 mm, impactors riding their walls"),
    SteadyRun("rob-143-riding", "rob", (HALF, "operation.rpm=117.0"),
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
    # root (`drilljax modes rob` prints it): the first impacts push the orbit's centre off the axis
    # and it drifts back at that rate, so the runs last 100 s (docs/paper-comparison.md, "ROB: the
    # slow settling").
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
    # first torsional mode for as long as nothing damps it. Without the damper the swing does not
    # decay; with it, it decays slowly, so the runs last 100 s (docs/paper-comparison.md, "The 1.2
    # km string").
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
    # 60 s runs: the ROB whirl settles at the overdamped pendulum root (see RUNS), so after 10 s
    # every clearance is still far from settled; 12 starts resolve the trends but C at 20 against
    # 30 mm, a small effect (docs/paper-comparison.md, "ROB: the clearance comparison").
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
class FigureGroup:
    """One figure of `drilljax reproduce`: runs side by side, each a column (`members`: run key and
    legend), time series at `point` (with the bit speed if `bit_speed`; for `impactor` figures the
    orbit of the impactor at `point` and its collision state instead). `settles` (s) is how long
    its runs must be for the figure to show what the paper's does: ``--quick``'s runs are shorter,
    and it skips such figures."""

    stem: str
    title: str
    members: tuple[tuple[str, str], ...]
    point: str
    bit_speed: bool = False
    impactor: bool = False
    settles: float = 0.0


ROB = (("rob-none", "no impactors"), ("rob-286", "286 kg"), ("rob-143", "143 kg, 117 rpm"))
CLEARANCE = (("rob-d10r", "d = 10 mm"), ("rob-d20r", "d = 20 mm"), ("rob-d30r", "d = 30 mm"))
FIGURES = [
    FigureGroup("fig07-09_rob_B", "ROB: displacement and velocity at B", ROB, "B", settles=100.0),
    FigureGroup("fig08-09_rob_C", "ROB: displacement and velocity at C", ROB, "C", settles=100.0),
    FigureGroup("fig11-13_rob_clearance", "ROB: clearance 10 / 20 / 30 mm at C, one random impactor start", CLEARANCE,
                "C", settles=60.0),
    FigureGroup("fig12-13_rob_impactor", "ROB: impactor at C relative to the collar, one random start", CLEARANCE, "C",
                impactor=True, settles=60.0),
    FigureGroup("fig15-16_da_coulomb", "DA Coulomb at 91 rpm, point D",
                (("da-none", "no dampers"), ("da-even", "even"), ("da-mode", "mode-oriented")), "D", bit_speed=True),
    FigureGroup("fig17-19_da_stribeck", "DA Stribeck at 91 rpm, point D",
                (("st-none", "no dampers"), ("st-mode", "mu_A = 0.002"), ("st-mu035", "mu_A = 0.35")), "D",
                bit_speed=True),
    FigureGroup("fig18_da_mu035", "DA Coulomb, mu_A = 0.35, point D",
                (("da-even", "mu_A = 0.002"), ("da-mu035", "mu_A = 0.35")), "D", bit_speed=True),
    FigureGroup("fig20-21_da_long", "1.2 km string at 34 rpm",
                (("long-c-none", "Coulomb 30 kN, none"), ("long-c", "Coulomb 30 kN, dampers"),
                 ("long-s-none", "Stribeck 3 kN, none"), ("long-s", "Stribeck 3 kN, dampers")), "D", bit_speed=True,
                settles=100.0),
    FigureGroup("fig22_kxy", "Cross-coupled stiffness 7 kN/m at 93 rpm, Coulomb, point D",
                (("kxy-none", "no dampers"), ("kxy", "dampers")), "D", bit_speed=True),
    FigureGroup("fig23_kxy_stribeck", "Cross-coupled stiffness 7 kN/m at 93 rpm, Stribeck, point D",
                (("kxy-st-none", "no dampers"), ("kxy-st", "dampers")), "D", bit_speed=True),
]
