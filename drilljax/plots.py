"""Figures (matplotlib, Agg backend). Every function writes one file atomically."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def save(fig, path: str | Path) -> None:
    """Save a figure via a temporary file in the same folder, so no half-written file remains."""
    from .results import write_atomic

    try:
        kind = Path(path).suffix[1:] or "png"
        write_atomic(path, lambda tmp: fig.savefig(tmp, dpi=120, bbox_inches="tight", format=kind))
    finally:
        plt.close(fig)


def mode_shapes(entries: list[dict], points: dict[str, float], title: str, path) -> None:
    """Lateral (and torsional) deflection against depth, like the paper's Figs 6 and 14.

    `entries` are critical-speed or mode dicts carrying a ``shape``; `points` maps
    named points to their depth (m).
    """
    fig, axes = plt.subplots(1, 2, figsize=(9, 6), sharey=True)
    for e in entries:
        label = f"{e.get('rpm', e.get('frequency_hz', 0) * 60):.1f} rpm {e['kind']}"
        if e.get("whirl"):
            label += f" ({e['whirl']})"
        s = e["shape"]
        axes[0].plot(s["lateral"], s["depth_m"], marker=".", label=label)
        axes[1].plot(s["torsional"], s["depth_m"], marker=".", label=label)
    for ax, xl in zip(axes, ("lateral deflection (normalised)", "torsion (normalised)"), strict=True):
        ax.set_xlabel(xl)
        ax.axvline(0, color="0.6", lw=0.5)
        for depth in points.values():
            ax.axhline(depth, color="0.8", lw=0.5, ls="--")
        ax.grid(alpha=0.3)
    for name, depth in points.items():
        axes[0].annotate(name, (axes[0].get_xlim()[0], depth), fontsize=8, va="bottom")
    axes[0].set_ylabel("depth below top drive (m)")
    axes[0].invert_yaxis()
    axes[0].legend(fontsize=8, loc="lower left")
    fig.suptitle(title)
    save(fig, path)


def campbell(rpms, freqs_hz, whirl, kinds, critical, path, title="Campbell diagram") -> None:
    """Damped natural frequencies against spin speed, the synchronous line and critical speeds.

    `freqs_hz`, `whirl` and `kinds` are ``(n_speeds, n_modes)``; whirl: +1 forward,
    -1 backward, 0 not lateral.
    """
    rpms = np.asarray(rpms)
    fig, ax = plt.subplots(figsize=(8, 6))
    styles = {1: ("tab:red", "forward whirl"), -1: ("tab:blue", "backward whirl"), 0: ("tab:green", "torsional/axial")}
    for code, (color, label) in styles.items():
        mask = np.asarray(whirl) == code
        r = np.broadcast_to(rpms[:, None], mask.shape)
        ax.scatter(r[mask], np.asarray(freqs_hz)[mask], s=4, color=color, label=label)
    fmax = max(rpms.max() / 60.0 * 1.5, 1e-3)
    ax.plot(rpms, rpms / 60.0, "k--", lw=1, label="synchronous (1X)")
    for c in critical:
        ax.plot(c["rpm"], c["rpm"] / 60.0, "ko", mfc="none")
    ax.set_ylim(0, fmax)
    ax.set_xlim(rpms.min(), rpms.max())
    ax.set_xlabel("top-drive speed (rpm)")
    ax.set_ylabel("damped natural frequency (Hz)")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, markerscale=3)
    save(fig, path)


def simulation_overview(case, result, path) -> None:
    """Bit speed, lateral displacement and velocity at B, C, D, contact state: one page."""
    from .metrics import point_rows

    t = np.asarray(result.ts)
    out = {k: np.asarray(v) for k, v in result.outputs.items()}
    rows = point_rows(case, result)
    fig, ax = plt.subplots(4, 1, figsize=(10, 10), sharex=True)
    ax[0].plot(t, out["bit_speed"] * 30 / np.pi, lw=0.7, label="bit")
    if case.torsional_damper.enabled:
        ax[0].plot(t, out["damper_speed"] * 30 / np.pi, lw=0.7, label="torsional damper")
    ax[0].axhline(float(case.operation.rpm), color="k", ls="--", lw=0.7, label="top drive")
    ax[0].set_ylabel("speed (rpm)")
    for p, i in rows.items():
        ax[1].plot(t, out["lateral"][:, i, 0] * 1e3, lw=0.7, label=f"{p} (y)")
        ax[2].plot(t, out["lateral_velocity"][:, i, 0] * 1e3, lw=0.7, label=f"{p} (y)")
    ax[1].set_ylabel("displacement (mm)")
    ax[2].set_ylabel("velocity (mm/s)")
    if out["contact"].shape[1]:
        ax[3].plot(t, out["contact"].sum(1), lw=0.7)
    ax[3].set_ylabel("impactors in contact")
    ax[3].set_xlabel("time (s)")
    for a in ax:
        a.grid(alpha=0.3)
        if a.get_legend_handles_labels()[0]:
            a.legend(fontsize=7, loc="upper right")
    fig.suptitle(f"{case.name}: {float(case.operation.rpm):g} rpm")
    save(fig, path)


def impactor_orbits(runs: list[tuple], point: str, title: str, path) -> None:
    """Per run ``(case, result, label)``: the orbit of the impactor at a named collar point
    relative to its housing, with the clearance circle, its collision state (1 in contact,
    0 not) and its y velocity relative to the collar over the final window, like the paper's
    Figs 12-13."""
    from .metrics import impactor_stations, window_mask

    fig, ax = plt.subplots(3, len(runs), figsize=(4 * len(runs), 9.5), squeeze=False)
    for j, (case, res, label) in enumerate(runs):
        stations = impactor_stations(case, (point,))
        if point not in stations:
            raise ValueError(f"no impactor at point {point} (node {case.node(point)})")
        i = stations[point]
        t = np.asarray(res.ts)
        w = np.asarray(window_mask(case, res))
        rel = np.asarray(res.outputs["impactor_rel"])[w, i] * 1e3
        c = 1e3 * float(case.impactors.clearance)
        th = np.linspace(0.0, 2 * np.pi, 200)
        ax[0, j].plot(c * np.cos(th), c * np.sin(th), "k--", lw=0.6)
        ax[0, j].plot(rel[:, 0], rel[:, 1], lw=0.4)
        ax[0, j].set_aspect("equal")
        ax[0, j].set_xlabel(f"y of impactor - collar at {point} (mm)")
        ax[0, j].set_ylabel("z (mm)")
        ax[0, j].set_title(label, fontsize=9)
        ax[1, j].step(t[w], np.asarray(res.outputs["contact"])[w, i], where="post", lw=0.5)
        ax[1, j].set_ylim(-0.1, 1.1)
        ax[1, j].set_ylabel("collision state")
        ax[2, j].plot(t[w], np.asarray(res.outputs["impactor_rel_velocity"])[w, i, 0], lw=0.4)
        ax[2, j].set_xlabel("time (s)")
        ax[2, j].set_ylabel("relative y velocity (m/s)")
        for a in ax[:, j]:
            a.grid(alpha=0.3)
    fig.suptitle(title)
    save(fig, path)
