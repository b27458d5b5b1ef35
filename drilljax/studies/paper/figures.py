"""The paper's figures from `drilljax reproduce`'s runs (`runs.FIGURES`): time series at the
paper's points, side by side with shared axes, and the impactor's orbit and collision state.

Each ``*_figure`` function builds a figure and returns it; `figures` writes them all.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import drilljax as dj  # noqa: E402
from drilljax.studies.paper.runs import FIGURES, FigureGroup  # noqa: E402

RPM_PER_RAD_S = 60.0 / (2.0 * np.pi)


def figures(results: dict, out: Path, duration: float | None = None) -> tuple[list[Path], list[FigureGroup]]:
    """Write the figures of `FIGURES` whose runs are in `results` (``{key: (case, result)}``) to
    `out`; with the runs' `duration` (s), skip those that need longer runs (`FigureGroup.settles`).
    Returns ``(paths written, figures skipped for their duration)``."""
    paths, skipped = [], []
    for group in FIGURES:
        members = [(*results[k], label) for k, label in group.members if k in results]
        if not members:
            continue
        if duration is not None and duration < group.settles:
            skipped.append(group)
            continue
        build = impactor_figure if group.impactor else time_series_figure
        path = out / f"{group.stem}.png"
        dj.save_figure(build(group, members), path)
        paths.append(path)
    return paths, skipped


def time_series_figure(group: FigureGroup, members: list[tuple]):
    """One column per run ``(case, result, label)``: the bit speed with the top drive's (if
    `group.bit_speed`), and the y displacement and velocity at `group.point`; every row shares
    its y axis, so that the columns compare at a glance."""
    n = 3 if group.bit_speed else 2
    fig, ax = plt.subplots(n, len(members), figsize=(4 * len(members), 2.5 * n + 0.6), sharex=True, sharey="row",
                           squeeze=False, constrained_layout=True)
    p = group.point
    for j, (case, res, label) in enumerate(members):
        t = np.asarray(res.ts)
        row = dj.point_rows(case, res, (p,))[p]
        i = 0
        if group.bit_speed:
            ax[0, j].plot(t, np.asarray(res.outputs["bit_speed"]) * RPM_PER_RAD_S, lw=0.6, label="bit")
            ax[0, j].axhline(float(case.operation.rpm), color="k", ls="--", lw=0.6, label="top drive")
            i = 1
        ax[i, j].plot(t, np.asarray(res.outputs["lateral"])[:, row, 0] * 1e3, lw=0.6)
        ax[i + 1, j].plot(t, np.asarray(res.outputs["lateral_velocity"])[:, row, 0] * 1e3, lw=0.6)
        ax[-1, j].set_xlabel("time (s)")
        ax[0, j].set_title(label, fontsize=9)
    if group.bit_speed:
        ax[0, 0].set_ylabel("speed (rpm)")
        ax[0, 0].legend(fontsize=7, loc="upper right")
    ax[n - 2, 0].set_ylabel(f"y at {p} (mm)")
    ax[n - 1, 0].set_ylabel(f"velocity at {p} (mm/s)")
    for a in ax.flat:
        a.grid(alpha=0.3)
    fig.suptitle(group.title)
    return fig


def impactor_figure(group: FigureGroup, members: list[tuple]):
    """Per run ``(case, result, label)``: the orbit of the impactor at `group.point` relative to
    its housing, with the clearance circle, its collision state and its y velocity relative to the
    collar over the final window, like the paper's Figs 12-13."""
    p = group.point
    fig, ax = plt.subplots(3, len(members), figsize=(4 * len(members), 9.0), squeeze=False, constrained_layout=True)
    for j, (case, res, label) in enumerate(members):
        stations = dj.impactor_stations(case, (p,))
        if p not in stations:
            raise ValueError(f"no impactor at point {p} (node {case.node(p)})")
        i = stations[p]
        t = np.asarray(res.ts)
        w = np.asarray(dj.window_mask(case, res))
        rel = np.asarray(res.outputs["impactor_rel"])[w, i] * 1e3
        c = 1e3 * float(case.impactors.clearance[i])
        th = np.linspace(0.0, 2 * np.pi, 200)
        ax[0, j].plot(c * np.cos(th), c * np.sin(th), "k--", lw=0.6, label="clearance")
        ax[0, j].plot(rel[:, 0], rel[:, 1], lw=0.4, label="impactor centre")
        ax[0, j].set_aspect("equal")
        ax[0, j].set_xlabel(f"y relative to the collar at {p} (mm)")
        ax[0, j].set_ylabel("z (mm)")
        ax[0, j].set_title(label, fontsize=9)
        ax[1, j].step(t[w], np.asarray(res.outputs["contact"])[w, i], where="post", lw=0.5)
        ax[1, j].set_ylim(-0.15, 1.15)
        ax[1, j].set_yticks([0, 1], ["free", "in contact"])
        ax[1, j].set_ylabel("collision state (1)")
        ax[1, j].set_xlabel("time (s)")
        ax[2, j].plot(t[w], np.asarray(res.outputs["impactor_rel_velocity"])[w, i, 0] * 1e3, lw=0.4)
        ax[2, j].set_xlabel("time (s)")
        ax[2, j].set_ylabel("relative y velocity (mm/s)")
        for a in ax[:, j]:
            a.grid(alpha=0.3)
    ax[0, 0].legend(fontsize=7, loc="upper right")
    fig.suptitle(group.title)
    return fig
