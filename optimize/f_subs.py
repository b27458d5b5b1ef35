"""(f) How few impactor subs? N slugs (``--subs``, 2, 3 or 5) of the same total mass as
``da-buildable``'s nine (286.2 kg), masses and depths optimised as in (e).

Each of the N stations starts with an equal share of the total, spread evenly down the top 12.5 m
of the collar (above the torsional damper). The pitch is set so that each cup can hold 1.5 times
its equal share, ``pitch = 1.5 M / (N m') + 0.1 m`` with ``m' = 7850 pi 0.0525^2`` = 68 kg per
metre of slug at 10 mm (the 0.1 m: collar between cups); the depths range over the top 12.5 m
with every such cup inside it. Compare the verified whirl at D of each N with (e)'s nine
stations: how few subs achieve most of the suppression.

    python optimize/f_subs.py --subs 3 [--steps 20] [--pairs 8] [--out DIR] [--seed 0]
"""

import math
import sys

from common import main, pop_option
from study import Settings, Study

TOTAL = 286.2  # kg, da-buildable's nine slugs
PER_METRE = 7850.0 * math.pi * 0.0525**2  # kg per metre of slug at 10 mm in the 150 mm collar
TOP = 12.5  # m: the damper stands on the collar base from 12.5 m
CHOICES = (2, 3, 5)


def study(n: int) -> Study:
    pitch = 1.5 * TOTAL / (n * PER_METRE) + 0.1
    half = 0.5 * (pitch - 0.1)
    lo, hi = half, TOP - half
    offsets = [lo + (hi - lo) * (i + 0.5) / n for i in range(n)]
    return Study(
        name=f"f_subs_{n}",
        title=f"(f) {n} slug subs of {TOTAL:g} kg in all: masses and depths for da-buildable at 91 rpm",
        overrides=("impactors.offsets=[" + ", ".join(f"{x:.6f}" for x in offsets) + "]",
                   "impactors.masses=[" + ", ".join(f"{TOTAL / n:.6f}" for _ in range(n)) + "]",
                   "operation.rpm=91.0"),
        free=("masses", "positions"),
        objective="whirl_rms",
        objectives=("whirl_rms", "whirl_peak", "contact_force_peak"),
        settings=Settings(steps=20, pairs=8, sigma=0.3, lr=0.1, duration=4.0, window=1.5),
        requirement=f"{n} subs of the same total mass: a lower whirl at D than the even start, confirmed by the "
                    "independent re-simulation",
        pitch=pitch,
        span=(lo, hi),
        script=f"f_subs.py --subs {n}",
    )


if __name__ == "__main__":
    value, rest = pop_option(sys.argv[1:], "--subs")
    try:
        n = int(value)
    except (TypeError, ValueError):
        n = None
    if n not in CHOICES:
        print(f"optimize/f_subs.py: error: --subs: give one of {', '.join(map(str, CHOICES))}", file=sys.stderr)
        sys.exit(2)
    sys.exit(main(study(n), rest, default_case="da-buildable"))
