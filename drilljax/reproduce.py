"""`drilljax reproduce`: the paper's simulations, its figures and a paper-versus-drilljax table.

Runs are simulated one after the other through one compiled function, which
XLA compiles once per case structure (static switches and counts) and reuses.
They are not `vmap`ped: adaptive steps differ widely between runs (a stuck bit,
a locked damper), and a batch advances at the pace of its slowest member.
"""

from __future__ import annotations

import json
from pathlib import Path

import jax
import numpy as np
from tqdm import tqdm

from .casefile import build, load_case_dict
from .metrics import point_rows, summary
from .paper import CLAIMS, FIGURES, RUNS, Run
from .results import write_atomic
from .simulate import check, simulate

QUICK_DURATION = 3.0


def _case(run: Run, quick: bool):
    d = load_case_dict(run.case, run.overrides)
    d["simulation"]["duration"] = QUICK_DURATION if quick else run.duration
    d["simulation"]["window"] = min(d["simulation"]["window"], 0.4 * d["simulation"]["duration"])
    return build(d)


def run_all(runs=RUNS, quick: bool = False, progress: bool = True) -> dict:
    """Simulate every run; returns ``{key: (case, result)}``."""
    run = jax.jit(simulate)
    out = {}
    bar = tqdm(runs, desc="reproduce", unit="run", disable=not progress)
    for r in bar:
        bar.set_postfix_str(r.key)
        case = _case(r, quick)
        out[r.key] = (case, check(run(case)))
    return out


def compare(summaries: dict) -> list[dict]:
    rows = []
    for c in CLAIMS:
        try:
            value = c.measure(summaries)
        except KeyError:
            continue
        if c.kind == "trend":
            rows.append(dict(claim=c.text, paper=c.paper, drilljax="yes" if value else "no",
                             agrees=bool(value)))
        else:
            rel = float(value) / float(c.paper) - 1.0
            rows.append(dict(claim=c.text, paper=c.paper, drilljax=round(float(value), 3), unit=c.unit,
                             deviation=round(rel, 3), within_25_percent=bool(abs(rel) <= 0.25)))
    return rows


def markdown_table(rows: list[dict]) -> str:
    lines = ["| claim | paper | drilljax | agreement |", "|---|---|---|---|"]
    for r in rows:
        if "agrees" in r:
            agree = "trend holds" if r["agrees"] else "trend FAILS"
            lines.append(f"| {r['claim']} | {r['paper']} | {r['drilljax']} | {agree} |")
        else:
            dev = f"{100 * r['deviation']:+.0f} %" + ("" if r["within_25_percent"] else " (outside 25 %)")
            lines.append(f"| {r['claim']} | {r['paper']} {r['unit']} | {r['drilljax']:.3g} {r['unit']} | {dev} |")
    return "\n".join(lines) + "\n"


def figures(results: dict, out: Path) -> list[Path]:
    import matplotlib.pyplot as plt

    from .plots import save

    paths = []
    for stem, title, members, point, bit in FIGURES:
        members = [(k, lab) for k, lab in members if k in results]
        if not members:
            continue
        n = 3 if bit else 2
        fig, ax = plt.subplots(n, len(members), figsize=(4 * len(members), 2.6 * n), sharex=True, squeeze=False)
        for j, (k, lab) in enumerate(members):
            case, res = results[k]
            t = np.asarray(res.ts)
            row = point_rows(case, res, (point,))[point]
            lat = np.asarray(res.outputs["lateral"])[:, row, 0] * 1e3
            vel = np.asarray(res.outputs["lateral_velocity"])[:, row, 0] * 1e3
            i = 0
            if bit:
                ax[0, j].plot(t, np.asarray(res.outputs["bit_speed"]) * 30 / np.pi, lw=0.6)
                ax[0, j].axhline(float(case.operation.rpm), color="k", ls="--", lw=0.6)
                ax[0, j].set_ylabel("bit speed (rpm)")
                i = 1
            ax[i, j].plot(t, lat, lw=0.6)
            ax[i, j].set_ylabel(f"y at {point} (mm)")
            ax[i + 1, j].plot(t, vel, lw=0.6)
            ax[i + 1, j].set_ylabel(f"velocity at {point} (mm/s)")
            ax[-1, j].set_xlabel("time (s)")
            ax[0, j].set_title(lab, fontsize=9)
        for a in ax.flat:
            a.grid(alpha=0.3)
        fig.subplots_adjust(wspace=0.35)
        fig.suptitle(title)
        path = out / f"{stem}.png"
        save(fig, path)
        paths.append(path)
    return paths


def reproduce(out: str | Path, quick: bool = False, progress: bool = True, runs=RUNS) -> list[dict]:
    """Run the paper's cases, write figures, ``comparison.md`` and ``comparison.json`` to `out`."""
    out = Path(out)
    results = run_all(runs, quick, progress)
    summaries = {k: summary(c, r) for k, (c, r) in results.items()}
    rows = compare(summaries)
    figures(results, out)
    write_atomic(out / "summaries.json", lambda p: Path(p).write_text(json.dumps(summaries, indent=2)))
    write_atomic(out / "comparison.json", lambda p: Path(p).write_text(json.dumps(rows, indent=2)))
    write_atomic(out / "comparison.md", lambda p: Path(p).write_text(markdown_table(rows)))
    if progress:
        print(markdown_table(rows))
        print(f"figures and tables in {out}/")
    return rows
