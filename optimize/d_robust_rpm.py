"""(d) A design that is robust over 80-100 rpm: impactor masses and clearance for ``da``.

The objective is `drilljax.design.objectives.robust` of the whirl at D over the top-drive speeds
``--values`` (default 80, 85, 90, 95, 100 rpm), their mean (``--reduce mean``, default) or worst
case (``--reduce max``). Each spsa run simulates every speed (vmapped), so a step costs
``2 x pairs x speeds`` runs. ``--free`` picks the fields (``masses``, ``clearance`` or both). The
start is (a)'s (even masses, 10 mm); the paper's mode-oriented distribution (tuned at 91 rpm) is
the reference.

    python optimize/d_robust_rpm.py [--free masses,clearance] [--reduce mean|max] [--steps 10] [--out DIR]
"""

import sys

from common import main
from study import Settings, Study

EVEN = "impactors.masses=[31.8, 31.8, 31.8, 31.8, 31.8, 31.8, 31.8, 31.8, 31.8]"
MODE = "impactors.masses=[15.9, 15.9, 31.8, 47.7, 63.6, 47.7, 31.8, 15.9, 15.9]"

STUDY = Study(
    name="d_robust_rpm",
    title="(d) masses and clearance for da, robust over 80-100 rpm",
    overrides=(EVEN, "impactors.clearance=0.01", "operation.rpm=91.0"),
    free=("masses", "clearance"),
    free_choices=("masses", "clearance"),
    objective="whirl_rms",
    objectives=("whirl_rms", "whirl_peak", "contact_force_peak"),
    settings=Settings(steps=10, pairs=6, sigma=0.3, lr=0.15, duration=4.0, window=1.5, verify_starts=8),
    references=(("paper_mode", (MODE,)),),
    robust=("operation.rpm", (80.0, 85.0, 90.0, 95.0, 100.0)),
    requirement="a lower mean (or worst-case) whirl at D over 80-100 rpm than the start, confirmed by the "
                "independent re-simulation",
)

if __name__ == "__main__":
    sys.exit(main(STUDY))
