"""(c) Impactor clearance (bounded, 2-30 mm by default) for ``da`` at 91 rpm, even masses.

Same baseline as (a) (even 9 x 31.8 kg at 10 mm). The clearance is moved in the logit space of
its bounds with ``optax.adam``. ``--method auto`` (default) takes the implicit gradient of the
synchronous wall-riding fixed point (`drilljax.analysis.steady`) wherever that fixed point is converged
and stable (small clearances: it is stable at 3 mm), and the spsa estimate of the transient
objective wherever it is not (at 10 mm it is unstable and the impactors chatter); ``--method
spsa`` uses spsa throughout, ``--method steady`` skips the steps where the fixed point is not
stable. The paper's 20 mm clearance is the reference. The learning rate decays (cosine, to a
tenth): the optimum lies inside the range, and at a constant rate adam overshot it.

    python optimize/c_clearance.py [--steps 15] [--method auto|spsa|steady] [--out DIR] [--seed 0]
"""

import sys

from common import main
from study import Settings, Study

EVEN = "impactors.masses=[31.8, 31.8, 31.8, 31.8, 31.8, 31.8, 31.8, 31.8, 31.8]"

STUDY = Study(
    name="c_clearance",
    title="(c) impactor clearance for da at 91 rpm, even masses",
    overrides=(EVEN, "impactors.clearance=0.01", "operation.rpm=91.0"),
    free=("clearance",),
    objective="whirl_rms",
    objectives=("whirl_rms", "whirl_peak", "contact_force_peak"),
    settings=Settings(steps=15, pairs=8, sigma=0.3, lr=0.2, duration=4.0, window=1.5, schedule="cosine"),
    references=(("paper_20mm", ("impactors.clearance=0.02",)),),
    methods=("auto", "spsa", "steady"),
    requirement="a clearance with a lower whirl at D than the 10 mm start, confirmed by the independent "
                "re-simulation",
)

if __name__ == "__main__":
    sys.exit(main(STUDY))
