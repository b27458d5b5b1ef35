"""Print how the summary metrics of a case settle under refinement.

    python benchmarks/convergence.py rob --set simulation.duration=6.0
"""

import argparse

import drilljax  # noqa: F401
from drilljax.analysis.convergence import format_rows, study


def main():
    p = argparse.ArgumentParser()
    p.add_argument("case")
    p.add_argument("--set", dest="overrides", action="append", default=[])
    a = p.parse_args()
    rows = study(a.case, a.overrides)
    print(format_rows(rows))
    worst = max(rows[1:], key=lambda r: r["max_rel_change"])
    print(f"largest change: {100 * worst['max_rel_change']:.3f} % ({worst['worst']}, {worst['refinement']})")


if __name__ == "__main__":
    main()
