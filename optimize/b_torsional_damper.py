"""(b) Torsional-damper inertia J_A, support friction mu_A and mud damping c_M for the Stribeck case.

The baseline is the paper's run with a Stribeck bit (lambda = 0.02 s/rad), the mode-oriented
masses at 20 mm clearance and mu_A = 0.35 (`drilljax.studies.paper.runs` run ``st-mu035``; the paper reports a
limit cycle between 77 and 105 rpm), with ``bit.static_torque = 200 N m``. The three damper
values are moved in the logit space of their bounds (J_A within 0.05-1.2 kg m^2: about the
most a 226 kg ring inside the 0.15 m collar can have; mu_A and c_M as `drilljax.design.space`;
``--bounds`` to change them) with
``optax.adam`` on spsa estimates of the stick-slip severity (``stick_slip``, the RMS relative
deviation of the bit speed from the top-drive speed over the final window; or
``bit_speed_range``). The paper's low-friction damper (mu_A = 0.002, run ``st-mode``) is a
second reference. The Stribeck limit cycle is periodic, not a fixed point, so the steady-state
method does not apply here.

    python optimize/b_torsional_damper.py [--steps 20] [--pairs 8] [--out DIR] [--seed 0]
"""

import sys

from common import main
from study import Settings, Study

MODE = "impactors.masses=[15.9, 15.9, 31.8, 47.7, 63.6, 47.7, 31.8, 15.9, 15.9]"

STUDY = Study(
    name="b_torsional_damper",
    title="(b) torsional damper J_A, mu_A, c_M for da with a Stribeck bit (st-mu035)",
    overrides=(MODE, "bit.model='stribeck'", "bit.static_torque=200.0", "impactors.clearance=0.02",
               "torsional_damper.friction=0.35"),
    free=("damper_inertia", "damper_friction", "damper_damping"),
    free_choices=("damper_inertia", "damper_friction", "damper_damping"),
    bounds=(("damper_inertia", 0.05, 1.2),),
    objective="stick_slip",
    objectives=("stick_slip", "bit_speed_range"),
    settings=Settings(steps=20, pairs=8, sigma=0.4, lr=0.2, duration=6.0, window=2.0, verify_starts=12,
                      verify_duration=10.0, verify_window=2.0),
    references=(("paper_mu0.002", ("torsional_damper.friction=0.002",)),),
    show=("objective", "bit_speed_range", "bit_rpm_min", "bit_rpm_max"),
    must_beat=(("start", "objective"), ("start", "bit_speed_range")),
    requirement="removes the Stribeck limit cycle or shrinks its amplitude (bit speed range), confirmed by "
                "the independent re-simulation (paired 95 % CI below zero)",
    notes="J_A is bounded to 0.05-1.2 kg m^2 (drilljax.design.space.DesignSpace allows up to 4): a 226 kg ring inside "
          "the 0.15 m collar has at most ~1.3 kg m^2 (226 kg at r = 0.075 m); --bounds damper_inertia=LO:HI "
          "changes it.",
)

if __name__ == "__main__":
    sys.exit(main(STUDY))
