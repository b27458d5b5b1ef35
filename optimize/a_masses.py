"""(a) Impactor mass distribution at a fixed total for ``da`` at 91 rpm, clearance 10 mm.

Starts from the even distribution (9 x 31.8 kg = 286.2 kg) and minimises the whirl at D
(``whirl_rms`` by default; ``--objective whirl_peak`` for the amplitude) over the final window,
moving the masses in the softmax space of `drilljax.design.space.DesignSpace` (total fixed, a floor
of 1 kg per impactor) with ``optax.adam``. At 10 mm the synchronous wall-riding fixed point is
unstable (the impactors chatter), so the gradient is the spsa estimate of the transient
objective; ``--method auto`` would try the steady state first and fall back to spsa.
The paper's mode-oriented distribution is the reference to beat. The learning rate is
constant: the optimum is far from the even start, and a cosine decay over 20 steps stopped
short of it (RMS at D 4.17 mm against 3.33 mm with a constant rate, both verified at 32/8 modes).

    python optimize/a_masses.py [--case da] [--steps 30] [--pairs 8] [--out DIR] [--seed 0]
"""

import sys

from common import main
from study import Settings, Study

EVEN = "impactors.masses=[31.8, 31.8, 31.8, 31.8, 31.8, 31.8, 31.8, 31.8, 31.8]"
MODE = "impactors.masses=[15.9, 15.9, 31.8, 47.7, 63.6, 47.7, 31.8, 15.9, 15.9]"

STUDY = Study(
    name="a_masses",
    title="(a) impactor masses (fixed total) for da at 91 rpm, clearance 10 mm",
    overrides=(EVEN, "impactors.clearance=0.01", "operation.rpm=91.0"),
    free=("masses",),
    objective="whirl_rms",
    objectives=("whirl_rms", "whirl_peak", "contact_force_peak"),
    settings=Settings(steps=30, pairs=8, sigma=0.3, lr=0.1, duration=4.0, window=1.5),
    references=(("paper_mode", (MODE,)),),
    methods=("spsa", "auto", "steady"),
    must_beat=(("paper_mode", "objective"), ("paper_mode", "amplitude")),
    requirement="starting from the even distribution, a lower whirl at D than the paper's mode-oriented "
                "distribution, confirmed by the independent re-simulation (paired 95 % CI below zero)",
)

if __name__ == "__main__":
    sys.exit(main(STUDY))
