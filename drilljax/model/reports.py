"""Host-side reports of modal results: JSON-ready dicts of modes and critical speeds."""

from __future__ import annotations

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from drilljax._config import ONE_SHOT
from drilljax.model.assembly import NODE_DOFS, PHI, V, W, assemble, node_depths
from drilljax.model.case import Case
from drilljax.model.modal import (
    KINDS,
    ROUND_OFF,
    RPM,
    Modes,
    blocks,
    complex_modes,
    critical_speeds_and_shapes,
    oscillatory,
    real_part_is_round_off,
)


def _normalise(a: np.ndarray) -> list[float]:
    m = np.max(np.abs(a)) if a.size else 0.0
    return (a / m if m > 0 else a).tolist()


def _real_shape(z: np.ndarray) -> np.ndarray:
    """Rotate a complex shape so its largest entry is real and take the real part."""
    k = np.argmax(np.abs(z))
    return np.real(z * np.exp(-1j * np.angle(z[k]))) if np.abs(z[k]) > 0 else np.zeros(len(z))


def mode_shape(case: Case, x: np.ndarray, forward: bool = True) -> dict:
    """Lateral deflection and torsion along the string of one complex mode shape.

    The lateral shape is the dominant whirl component (``(v + i w) / 2`` forward,
    ``(v - i w) / 2`` backward) rotated to be real; each part is scaled to a
    maximum magnitude of 1.
    """
    x = np.asarray(x)
    v, w, phi = x[V::NODE_DOFS], x[W::NODE_DOFS], x[PHI::NODE_DOFS]
    lat = 0.5 * (v + 1j * w) if forward else 0.5 * (v - 1j * w)
    return dict(
        depth_m=np.asarray(node_depths(case)).tolist(),
        lateral=_normalise(_real_shape(lat)),
        torsional=_normalise(_real_shape(phi)),
    )


def is_unstable(lam: complex) -> bool:
    """True for a root in the right half-plane by more than round-off (`modal.ROUND_OFF`)."""
    return bool(lam.real > ROUND_OFF * abs(lam))


def least_stable_report(modes: Modes) -> dict:
    """The root of largest real part of all (`Modes.least_stable`), whether it oscillates
    (a real root is a divergence, e.g. buckling), whether it is undamped (its real part
    round-off, `modal.real_part_is_round_off`: a mode no damping reaches) and whether
    the system is stable; ``mode`` is its index in the `modes_report` list (the oscillating
    modes by frequency) and ``kind`` that mode's kind, both None for a root that list does not hold
    (a real one)."""
    lam = complex(np.asarray(modes.least_stable))
    all_lam = np.asarray(modes.eigenvalues)
    valid = oscillatory(all_lam)
    listed, kinds = all_lam[valid], np.argmax(np.asarray(modes.fractions), axis=-1)[valid]
    match = np.nonzero(np.abs(listed - lam) <= 1e-9 * max(abs(lam), 1.0))[0]
    return dict(eigenvalue=[lam.real, lam.imag], oscillatory=bool(oscillatory(np.asarray(lam))),
                undamped=bool(real_part_is_round_off(lam)), stable=not is_unstable(lam),
                mode=int(match[0]) if len(match) else None,
                kind=KINDS[int(kinds[match[0]])] if len(match) else None)


def slowest_overdamped_report(modes: Modes) -> dict | None:
    """The overdamped root that decays slowest (`Modes.slowest_overdamped`): its real part
    (1/s) and the time constant ``-1 / re`` (s) of a transient in it; None if no root is
    overdamped."""
    re = float(np.asarray(modes.slowest_overdamped))
    if not np.isfinite(re):
        return None
    return dict(real_part=re, time_constant_s=-1.0 / re)


def modes_report(case: Case, modes: Modes, count: int, shapes: bool = False) -> list[dict]:
    lam = np.asarray(modes.eigenvalues)
    valid = oscillatory(lam)
    kinds = np.argmax(np.asarray(modes.fractions), axis=-1)
    fwd = np.asarray(modes.forward)
    out = []
    for i in np.nonzero(valid)[0][:count]:
        kind = KINDS[kinds[i]]
        whirl = ("forward" if fwd[i] >= 0.5 else "backward") if kind == "lateral" else None
        entry = dict(
            frequency_hz=float(lam[i].imag / (2 * np.pi)),
            eigenvalue=[float(lam[i].real), float(lam[i].imag)],
            damping_ratio=float(-lam[i].real / abs(lam[i])),
            unstable=is_unstable(complex(lam[i])),
            kind=kind,
            whirl=whirl,
        )
        if shapes:
            entry["shape"] = mode_shape(case, np.asarray(modes.shapes[i]), whirl != "backward")
        out.append(entry)
    return out


def critical_speeds_report(case: Case, lo: float, hi: float, shapes: bool = False, critical=None) -> list[dict]:
    """Critical speeds (rpm) in ``[lo, hi]``, ascending, with their undamped shapes.

    `critical` is the result of `modal.critical_speeds_and_shapes` when already computed.
    """
    speeds, vectors = critical_speeds_and_shapes(case) if critical is None else critical
    cs = {k: np.asarray(v) / RPM for k, v in speeds.items()}
    b = blocks(case)
    out = []
    for key, kind, whirl in (("forward", "lateral", "forward"), ("backward", "lateral", "backward"),
                             ("torsional", "torsional", None), ("axial", "axial", None)):
        sel = np.nonzero((cs[key] >= lo) & (cs[key] <= hi))[0]
        if not len(sel):
            continue
        X = None
        if shapes and kind == "lateral":
            X = np.asarray(vectors[whirl])
        for i in sel:
            entry = dict(rpm=float(cs[key][i]), kind=kind, whirl=whirl)
            if X is not None:
                full = np.zeros(NODE_DOFS * case.n_nodes, dtype=complex)
                full[b.v] = X[:, i]
                full[b.w] = -1j * X[:, i] if whirl == "forward" else 1j * X[:, i]
                entry["shape"] = mode_shape(case, full, whirl == "forward")
            out.append(entry)
    return sorted(out, key=lambda e: e["rpm"])


def modal_analysis(case: Case, rpm=None, count: int = 20, shapes: bool = False,
                   rpm_range=(0.0, 300.0), method: str = "reduced") -> dict:
    """The `drilljax modes` result: modes at `rpm` and critical speeds in `rpm_range`."""
    rpm = float(case.operation.rpm if rpm is None else rpm)
    modes, critical = _analysis(case, jnp.asarray(rpm), method)
    return dict(
        case=case.name,
        rpm=rpm,
        modes=modes_report(case, modes, count, shapes),
        least_stable=least_stable_report(modes),
        slowest_overdamped=slowest_overdamped_report(modes),
        critical_speeds=critical_speeds_report(case, *rpm_range, shapes=shapes, critical=critical),
    )


@eqx.filter_jit(compiler_options=ONE_SHOT)
def _analysis(case, rpm, method):
    """Complex modes and critical speeds in one compiled call (one trace of the assembly)."""
    mats = assemble(case)
    return complex_modes(case, rpm, method=method, mats=mats), critical_speeds_and_shapes(case, mats)
