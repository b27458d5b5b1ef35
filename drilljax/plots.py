"""Figures (matplotlib, Agg backend). Each ``*_figure`` function builds a figure and returns it;
the function of the same name without the suffix builds it and writes it to a file atomically."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def save(fig, path: str | Path) -> None:
    """Save a figure via a temporary file in the same folder, so no half-written file remains."""
    from drilljax.io.files import write_atomic

    try:
        kind = Path(path).suffix[1:] or "png"
        write_atomic(path, lambda tmp: fig.savefig(tmp, dpi=120, bbox_inches="tight", format=kind))
    finally:
        plt.close(fig)


def mode_shapes(entries: list[dict], points: dict[str, float], title: str, path) -> None:
    """`mode_shapes_figure`, written to `path`."""
    save(mode_shapes_figure(entries, points, title), path)


def mode_shapes_figure(entries: list[dict], points: dict[str, float], title: str):
    """Lateral (and torsional) deflection against depth, like the paper's Figs 6 and 14.

    `entries` are critical-speed or mode dicts carrying a ``shape``; `points` maps
    named points to their depth (m).
    """
    fig, axes = plt.subplots(1, 2, figsize=(9, 6), sharey=True, constrained_layout=True)
    for e in entries:
        label = f"{e.get('rpm', e.get('frequency_hz', 0) * 60):.1f} rpm {e['kind']}"
        if e.get("whirl"):
            label += f" ({e['whirl']})"
        s = e["shape"]
        axes[0].plot(s["lateral"], s["depth_m"], marker=".", label=label)
        axes[1].plot(s["torsional"], s["depth_m"], marker=".", label=label)
    for ax, xl in zip(axes, ("lateral deflection (1, normalised)", "torsion (1, normalised)"), strict=True):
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
    return fig


def campbell(rpms, freqs_hz, whirl, kinds, critical, path, title="Campbell diagram") -> None:
    """`campbell_figure`, written to `path`."""
    save(campbell_figure(rpms, freqs_hz, whirl, kinds, critical, title), path)


def campbell_figure(rpms, freqs_hz, whirl, kinds, critical, title="Campbell diagram"):
    """Damped natural frequencies against spin speed, the synchronous line and critical speeds.

    `freqs_hz`, `whirl` and `kinds` are ``(n_speeds, n_modes)``; whirl: +1 forward,
    -1 backward, 0 not lateral. Only the kinds of mode that appear in the speed and frequency
    range shown are drawn, so that the legend lists what the diagram holds.
    """
    rpms = np.asarray(rpms)
    freqs = np.asarray(freqs_hz)
    fig, ax = plt.subplots(figsize=(8, 6), constrained_layout=True)
    fmax = max(rpms.max() / 60.0 * 1.5, 1e-3)
    styles = {1: ("tab:red", "forward whirl"), -1: ("tab:blue", "backward whirl"), 0: ("tab:green", "torsional/axial")}
    for code, (color, label) in styles.items():
        mask = (np.asarray(whirl) == code) & np.isfinite(freqs) & (freqs <= fmax)
        if mask.any():
            r = np.broadcast_to(rpms[:, None], mask.shape)
            ax.scatter(r[mask], freqs[mask], s=4, color=color, label=label)
    ax.plot(rpms, rpms / 60.0, "k--", lw=1, label="synchronous (1X)")
    crit = np.array([c["rpm"] for c in critical], dtype=float)
    if crit.size:
        ax.plot(crit, crit / 60.0, "ko", mfc="none", ls="none", label="critical speeds")
    ax.set_ylim(0, fmax)
    ax.set_xlim(rpms.min(), rpms.max())
    ax.set_xlabel("top-drive speed (rpm)")
    ax.set_ylabel("damped natural frequency (Hz)")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, markerscale=3)
    return fig


CONTACT_BIN = 0.05  # s: the span over which `simulation_overview_figure` averages the contact state


def simulation_overview(case, result, path) -> None:
    """`simulation_overview_figure`, written to `path`."""
    save(simulation_overview_figure(case, result), path)


def simulation_overview_figure(case, result):
    """Bit speed, lateral displacement and velocity at B, C, D, and the share of impactors in
    contact (averaged over `CONTACT_BIN`: the state itself switches at every impact): one page."""
    from drilljax.simulation.metrics import point_rows

    t = np.asarray(result.ts)
    out = {k: np.asarray(v) for k, v in result.outputs.items()}
    rows = point_rows(case, result)
    n = 4 if out["contact"].shape[1] else 3
    fig, ax = plt.subplots(n, 1, figsize=(10, 2.4 * n + 0.6), sharex=True, constrained_layout=True)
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
    if n == 4:
        share = out["contact"].mean(1)
        per_bin = max(1, int(round(CONTACT_BIN / max(float(t[1] - t[0]), 1e-12)))) if t.size > 1 else 1
        k = share.size // per_bin
        centres = t[: k * per_bin].reshape(k, per_bin).mean(1)
        ax[3].step(centres, share[: k * per_bin].reshape(k, per_bin).mean(1), where="mid", lw=0.8)
        ax[3].set_ylim(-0.02, 1.02)
        ax[3].set_ylabel(f"in contact (1, {1e3 * CONTACT_BIN:g} ms mean)")
    ax[-1].set_xlabel("time (s)")
    for a in ax:
        a.grid(alpha=0.3)
        if a.get_legend_handles_labels()[0]:
            a.legend(fontsize=7, loc="upper right")
    fig.suptitle(f"{case.name}: {float(case.operation.rpm):g} rpm")
    return fig
