"""(e) A buildable impactor design: slug masses *and* depths at a fixed total for ``da-buildable``.

The baseline is the built-in ``da-buildable``: nine steel slugs of 31.8 kg (286.2 kg) in cups of
the 150 mm collar at 10 mm clearance, 1.4 m apart in the top 12.5 m, above Table 1's damper as a
steel cylinder on the collar base. The optimiser moves the masses (a fixed total, each between a
1 kg floor and the most a cup holds: a slug as long as the pitch less the 0.1 m of collar between
cups) and the stations' depths (continuous, at least the pitch apart, every cup clear of the
damper), in the space of `drilljax.design.space.DesignSpace`, which no step can leave; the whirl
at D over the final window is minimised (spsa: the impactors chatter at 10 mm). The paper's
mode-oriented masses at the baseline's depths are the reference to beat.

    python optimize/e_buildable.py [--steps 30] [--pairs 8] [--pitch 1.2] [--out DIR] [--seed 0]
"""

import sys

from common import main
from study import Settings, Study

MODE = "impactors.masses=[15.9, 15.9, 31.8, 47.7, 63.6, 47.7, 31.8, 15.9, 15.9]"
PITCH = 1.2  # m: a cup holds a slug of up to 1.1 m, 75 kg at 10 mm
# Depths of the stations' centres (m below the top of the collar): every cup of up to 1.1 m inside
# the collar and clear of the damper, which stands on the base from 12.5 m.
SPAN = (0.6, 11.8)

STUDY = Study(
    name="e_buildable",
    title="(e) slug masses and depths (fixed total) for da-buildable at 91 rpm, clearance 10 mm",
    overrides=("operation.rpm=91.0",),
    free=("masses", "positions"),
    objective="whirl_rms",
    objectives=("whirl_rms", "whirl_peak", "contact_force_peak"),
    settings=Settings(steps=30, pairs=8, sigma=0.3, lr=0.1, duration=4.0, window=1.5),
    references=(("paper_mode", (MODE,)),),
    must_beat=(("paper_mode", "objective"), ("start", "objective")),
    requirement="a design that fits the collar with a lower whirl at D than the paper's mode-oriented masses at "
                "the same depths and than the even start, confirmed by the independent re-simulation",
    pitch=PITCH,
    span=SPAN,
)

if __name__ == "__main__":
    sys.exit(main(STUDY, default_case="da-buildable"))
