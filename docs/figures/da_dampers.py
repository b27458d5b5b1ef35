"""The README's figure: the paper's DA string at 91 rpm without and with the dampers.

python docs/figures/da_dampers.py   # writes docs/figures/da-dampers.png (about 10 s of simulation)
"""

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import drilljax  # noqa: E402
from drilljax.simulation.metrics import RPM, point_rows, radius  # noqa: E402

OUT = Path(__file__).with_name("da-dampers.png")
RUNS = (("no dampers", ["impactors.enabled=false", "torsional_damper.enabled=false"]),
        ("impactors and torsional damper", []))


def main():
    fig, ax = plt.subplots(2, 1, figsize=(7.0, 3.6), sharex=True)
    for label, overrides in RUNS:
        case = drilljax.load_case("da", overrides)
        res = drilljax.check(drilljax.simulate(case))
        t = np.asarray(res.ts)
        ax[0].plot(t, np.asarray(res.outputs["bit_speed"]) / RPM, lw=0.7, label=label)
        ax[1].plot(t, 1e3 * np.asarray(radius(res, point_rows(case, res, ("D",))["D"])), lw=0.7, label=label)
    ax[0].axhline(91.0, color="k", ls="--", lw=0.6, label="top drive")
    ax[0].set_ylabel("bit speed (rpm)")
    ax[1].set_ylabel("whirl at D (mm)")
    ax[1].set_xlabel("time (s)")
    fig.legend(*ax[0].get_legend_handles_labels(), fontsize=7, ncol=3, loc="upper center", frameon=False)
    for a in ax:
        a.grid(alpha=0.3)
    fig.tight_layout(rect=(0, 0, 1, 0.93))
    fig.savefig(OUT, dpi=90)
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
