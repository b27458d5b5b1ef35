r"""Modal analysis: natural frequencies, complex modes, Campbell diagram, critical speeds.

Without spin and cross-coupling the constrained string separates exactly into
four blocks: bending in the x–y plane, the identical x–z plane, torsion and axial.
The undamped problem is solved per block (symmetric, distinct eigenvalues, so
`jax.grad` of every frequency is well defined). The damped, gyroscopic,
cross-coupled problem

$$M\ddot q + (C + \Omega G)\dot q + (K + K_c) q = 0$$

is projected on a basis of the lowest undamped modes of each block and solved as
a first-order eigenproblem (`method="reduced"`, the default), or solved on all
DOFs (`method="full"`).
"""

from __future__ import annotations

from typing import NamedTuple

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Complex, Float

from drilljax.model.assembly import NODE_DOFS, PHI, PSI_V, PSI_W, U, V, W, assemble, free_dofs
from drilljax.model.case import Case

RPM = 2.0 * jnp.pi / 60.0  # rad/s per rpm
KINDS = ("lateral", "torsional", "axial")


class Blocks(NamedTuple):
    """Free-DOF index sets (NumPy, static) of the four uncoupled blocks."""

    v: np.ndarray
    w: np.ndarray
    torsion: np.ndarray
    axial: np.ndarray


def blocks(case: Case) -> Blocks:
    free = free_dofs(case)
    local = free % NODE_DOFS
    pick = lambda js: free[np.isin(local, js)]  # noqa: E731
    return Blocks(v=pick([V, PSI_V]), w=pick([W, PSI_W]), torsion=pick([PHI]), axial=pick([U]))


def sub_block(A, idx_r, idx_c=None):
    """The block of matrix `A` at rows `idx_r` and columns `idx_c` (default: the same), index
    arrays of global DOFs (NumPy, static)."""
    idx_c = idx_r if idx_c is None else idx_c
    return A[np.ix_(idx_r, idx_c)]


def cholesky(A):
    """Lower Cholesky factor of a symmetric positive-definite matrix, in plain jax.numpy.

    NaN where ``A`` is not positive definite (as LAPACK's). Written as a loop of
    vector operations rather than calling LAPACK's ``potrf`` because jaxlib 0.10's
    batched CPU Cholesky can deadlock XLA's CPU thread pool under `vmap`
    (`drilljax._config`, benchmarks/README.md); for blocks of about 100 x 100, as here,
    the loop is cheap.
    """
    n = A.shape[0]
    idx = jnp.arange(n)

    def column(j, L):
        d = jnp.sqrt(A[j, j] - L[j] @ L[j])
        col = (A[:, j] - L @ L[j]) / d
        return L.at[:, j].set(jnp.where(idx > j, col, jnp.where(idx == j, d, 0.0)))

    return jax.lax.fori_loop(0, n, column, jnp.zeros_like(A))


def lower_inverse(L):
    """Inverse of a lower-triangular matrix by forward substitution (plain jax.numpy)."""
    n = L.shape[0]
    eye = jnp.eye(n, dtype=L.dtype)

    def row(i, X):
        return X.at[i].set((eye[i] - L[i] @ X) / L[i, i])

    return jax.lax.fori_loop(0, n, row, jnp.zeros_like(L))


def generalized_eigh(K, M):
    """Eigenpairs of ``K x = w^2 M x`` (symmetric K, positive-definite M), ascending,
    eigenvectors mass-normalised (``X^T M X = I``)."""
    Linv = lower_inverse(cholesky(M))
    A = Linv @ K @ Linv.T
    lam, Y = jnp.linalg.eigh(0.5 * (A + A.T))
    return lam, Linv.T @ Y


def _omega(lam):
    """``sqrt(lam)``, and ``-sqrt(|lam|)`` for a negative (buckled) eigenvalue."""
    return jnp.sign(lam) * jnp.sqrt(jnp.abs(lam))


@eqx.filter_jit
def natural_frequencies(case: Case, mats: dict | None = None) -> dict[str, Float[Array, " n"]]:
    """Undamped natural frequencies (rad/s) of the non-rotating string, per kind.

    **Returns:** ``{"lateral": ..., "torsional": ..., "axial": ...}``, each ascending.
    Each lateral frequency is a double root (the two bending planes). A negative
    value flags an unstable (buckled) lateral mode: ``-sqrt(|w^2|)``. `mats`: the case's
    `assemble` matrices where already computed (one assembly for several analyses).
    """
    mats = assemble(case) if mats is None else mats
    b = blocks(case)
    M, K = mats["mass"], mats["stiffness"]
    out = {}
    for kind, idx in (("lateral", b.v), ("torsional", b.torsion), ("axial", b.axial)):
        lam, _ = generalized_eigh(sub_block(K, idx), sub_block(M, idx))
        out[kind] = _omega(lam)
    return out


def synchronous_modes(case: Case, whirl: str = "forward", mats: dict | None = None):
    r"""Undamped synchronous-whirl eigenpairs of one bending plane.

    For circular whirl at the spin speed $\Omega$ the gyroscopic term acts as a
    mass: forward whirl solves $K x = \Omega^2 (M - G_{vw}) x$ and backward whirl
    $K x = \Omega^2 (M + G_{vw}) x$, with $G_{vw}$ the plane-coupling block of the
    gyroscopic matrix. Their roots are exactly where the undamped Campbell
    diagram crosses the synchronous line.

    **Returns:** ``(speeds, shapes)``: critical speeds (rad/s, ascending) and
    mass-normalised shapes on the free DOFs of the x–y plane (``blocks(case).v``).
    A mode that cannot whirl synchronously (``K x = Omega^2 (M - G_vw) x`` with a negative
    ``Omega^2``, where rotary inertia dominates) gets a negative value, sorted first.
    `mats`: the case's `assemble` matrices where already computed.
    """
    mats = assemble(case) if mats is None else mats
    b = blocks(case)
    M, K, G = mats["mass"], mats["stiffness"], mats["gyroscopic"]
    sign = {"forward": -1.0, "backward": 1.0}[whirl]
    lam, X = _pencil_eigh(sub_block(K, b.v), sub_block(M, b.v) + sign * sub_block(G, b.v, b.w))
    return _omega(lam), X


def _pencil_eigh(K, B):
    """Eigenpairs of ``K x = lam B x``, ascending, ``X^T B X = I`` where ``B`` is positive definite.

    ``M - G_vw`` is indefinite when rotary inertia dominates somewhere (a disk with polar
    inertia above its diametral one, or short thick elements of a fine mesh); the pencil is
    then solved as ``B x = (1 / lam) K x`` on the (positive-definite) stiffness, and modes that
    have no synchronous forward whirl get ``lam < 0``.
    """
    def reciprocal():
        mu, Y = generalized_eigh(B, K)
        lam = 1.0 / mu
        order = jnp.argsort(lam)
        return lam[order], (Y / jnp.sqrt(jnp.abs(mu)))[:, order]

    definite = jnp.all(jnp.isfinite(cholesky(B)))
    return jax.lax.cond(definite, lambda: generalized_eigh(K, B), reciprocal)


def critical_speeds_rad(case: Case) -> dict[str, Float[Array, " n"]]:
    """Undamped critical speeds (rad/s): spin speeds equal to a natural frequency.

    **Returns:** ``{"forward": ..., "backward": ..., "torsional": ..., "axial": ...}``,
    each ascending; lateral ones from `synchronous_modes`. Torsional and axial
    natural frequencies do not depend on spin: the top-drive speed resonates with
    them when equal.
    """
    out, _ = critical_speeds_and_shapes(case)
    return out


@eqx.filter_jit
def critical_speeds_and_shapes(case: Case, mats: dict | None = None):
    """``(speeds, shapes)``: the critical speeds (rad/s) by kind (`critical_speeds_rad`'s) and the
    forward and backward synchronous whirl shapes, in one compiled call on one assembly."""
    mats = assemble(case) if mats is None else mats
    nf = natural_frequencies(case, mats)
    fw, bw = synchronous_modes(case, "forward", mats), synchronous_modes(case, "backward", mats)
    speeds = dict(forward=fw[0], backward=bw[0], torsional=nf["torsional"], axial=nf["axial"])
    return speeds, dict(forward=fw[1], backward=bw[1])


OVERDAMPED_RATIO = 0.999


def _namespace(x):
    """NumPy for host values (reports run these checks on fetched results without compiling
    anything), jax.numpy for JAX arrays and tracers."""
    return jnp if isinstance(x, jax.Array) else np


def oscillatory(lam):
    """Roots with positive frequency and damping ratio below `OVERDAMPED_RATIO`.

    Overdamped roots come in near-double real pairs (the two bending planes) that
    spin and round-off split into pairs with a tiny, meaningless imaginary part;
    this threshold drops them.
    """
    xp = _namespace(lam)
    return xp.imag(lam) > np.sqrt(1.0 - OVERDAMPED_RATIO**2) * xp.abs(lam)


ROUND_OFF = 1e-9  # a real part within this fraction of the root's modulus is round-off: zero


def real_part_is_round_off(lam):
    """Whether each root's real part is within `ROUND_OFF` of its modulus: zero but for
    round-off (an undamped root; jnp or NumPy input)."""
    xp = _namespace(lam)
    return xp.abs(xp.real(lam)) <= ROUND_OFF * xp.abs(lam)


def _least_stable(lam):
    """The root of largest real part, read so that round-off does not choose it: real parts
    within `ROUND_OFF` of zero count as zero, and of the roots tied on the largest the one of
    lowest frequency wins (its positive-frequency member). Otherwise a string with undamped
    modes (no torsional mud damping) would report one of them picked by round-off, which can
    differ from process to process."""
    re = jnp.real(lam)
    re = jnp.where(real_part_is_round_off(lam), 0.0, re)
    top = re >= jnp.max(re)
    freq = jnp.abs(jnp.imag(lam))
    lowest = top & (freq <= jnp.min(jnp.where(top, freq, jnp.inf)))
    return lam[jnp.argmax(jnp.where(lowest, jnp.imag(lam), -jnp.inf))]


def _slowest_overdamped(lam):
    """Real part (1/s) of the overdamped root (damping ratio of at least `OVERDAMPED_RATIO`,
    so negative) that decays slowest, NaN where there is none. A real positive root (a
    divergence) is not overdamped: `Modes.least_stable` reports it."""
    over = (-jnp.real(lam) >= OVERDAMPED_RATIO * jnp.abs(lam)) & (jnp.abs(lam) > 0)  # decaying, real
    return jnp.where(jnp.any(over), jnp.max(jnp.where(over, jnp.real(lam), -jnp.inf)), jnp.nan)


class Modes(eqx.Module):
    """Complex modes of the damped, rotating system, ordered by frequency.

    Of the ``2n`` roots, the ``n`` with the smallest positive imaginary part come
    first (one per oscillatory mode); where overdamped roots (damping ratio of
    at least `OVERDAMPED_RATIO`) exist the tail is padded with roots whose `valid`
    flag is false. `least_stable` is the root with the largest real part among all
    ``2n``, oscillatory or not, so that a divergence (a real positive root, e.g. a string
    buckled by its weight on bit) is not lost with the overdamped roots; real parts within
    round-off of zero count as zero, and of tied roots the lowest in frequency is taken
    (`_least_stable`), so that a string with undamped modes reports the lowest of them.
    `slowest_overdamped` is the real part of the overdamped root that decays slowest (NaN
    where none is overdamped): a transient that does not oscillate, such as the hanging
    `rob` string's orbit centre drifting back to the axis, takes ``-1 / slowest_overdamped``
    seconds per factor e to die out, which can be far longer than any mode in the list.
    """

    eigenvalues: Complex[Array, " n"]  # rad/s, lambda = sigma + i omega_d
    fractions: Float[Array, "n 3"]  # share of lateral, torsional, axial motion
    forward: Float[Array, " n"]  # share of forward-whirl motion in the lateral part
    shapes: Complex[Array, "n dof"]  # physical DOF amplitudes (all DOFs, constrained = 0)
    least_stable: Complex[Array, ""]  # rad/s, the root of largest real part (of all 2n)
    slowest_overdamped: Float[Array, ""]  # 1/s, real part of the slowest overdamped root; NaN if none

    @property
    def frequency_hz(self):
        return jnp.imag(self.eigenvalues) / (2 * jnp.pi)

    @property
    def damping_ratio(self):
        return -jnp.real(self.eigenvalues) / jnp.abs(self.eigenvalues)

    @property
    def valid(self):
        return oscillatory(self.eigenvalues)

    @property
    def kind_index(self):
        return jnp.argmax(self.fractions, axis=-1)


def _basis(case: Case, mats, n_lateral: int, n_torsional: int, n_axial: int):
    """Undamped block modes embedded in the free DOFs, and their group labels."""
    b = blocks(case)
    free = free_dofs(case)
    pos = {int(d): i for i, d in enumerate(free)}
    M, K = mats["mass"], mats["stiffness"]
    cols, groups = [], []
    for idx, n, g in ((b.v, n_lateral, 0), (b.w, n_lateral, 1), (b.torsion, n_torsional, 2), (b.axial, n_axial, 3)):
        n = min(n, len(idx))
        _, X = generalized_eigh(sub_block(K, idx), sub_block(M, idx))
        rows = np.array([pos[int(d)] for d in idx])
        cols.append(jnp.zeros((len(free), n)).at[rows].set(X[:, :n]))
        groups += [g] * n
    return jnp.concatenate(cols, axis=1), np.array(groups)


def complex_modes(
    case: Case,
    rpm=None,
    *,
    method: str = "reduced",
    n_lateral: int = 40,
    n_torsional: int = 12,
    n_axial: int = 8,
    mats: dict | None = None,
) -> Modes:
    """Complex eigenvalues and modes at spin `rpm` (default: the case's rpm).

    **Arguments:**

    - `method`: ``"reduced"`` projects on the lowest `n_lateral` bending modes per
      plane plus `n_torsional` torsional and `n_axial` axial modes of the undamped
      string; ``"full"`` solves on all free DOFs.
    - `mats`: the case's `assemble` matrices where already computed.

    Gyroscopic coupling, mud damping, springs and cross-coupled stiffness are all
    included. Works under `jit`, `vmap` and `grad` (of eigenvalues).
    """
    rpm = case.operation.rpm if rpm is None else rpm
    return _complex_modes(case, jnp.asarray(rpm, dtype=float), method, n_lateral, n_torsional, n_axial, mats)


@eqx.filter_jit
def _complex_modes(case, rpm, method, n_lateral, n_torsional, n_axial, mats=None) -> Modes:
    spin = rpm * RPM
    mats = assemble(case) if mats is None else mats
    free = free_dofs(case)
    sub = lambda A: sub_block(A, free)  # noqa: E731
    M, K, G, C, Kc = (sub(mats[k]) for k in ("mass", "stiffness", "gyroscopic", "damping", "circulatory"))
    b = blocks(case)
    pos = {int(d): i for i, d in enumerate(free)}
    grp = np.zeros(len(free), dtype=int)
    for g, idx in enumerate((b.v, b.w, b.torsion, b.axial)):
        grp[[pos[int(d)] for d in idx]] = g
    if method == "reduced":
        T, groups = _basis(case, mats, n_lateral, n_torsional, n_axial)
        Kr, Dr = T.T @ (K + Kc) @ T, T.T @ (C + spin * G) @ T
        Minv = jnp.eye(T.shape[1])  # the basis is mass-normalised block by block
    elif method == "full":
        T, groups = None, grp
        Kr, Dr = K + Kc, C + spin * G
        Minv = jnp.linalg.inv(M)
    else:
        raise ValueError(f"method: must be 'reduced' or 'full', got {method!r}")
    n = Kr.shape[0]
    A = jnp.block([[jnp.zeros((n, n)), jnp.eye(n)], [-Minv @ Kr, -Minv @ Dr]])
    # jnp.linalg.eig refuses any derivative once eigenvectors are computed; opt in so that
    # grad of the (simple) eigenvalues works, as documented above.
    lam, Z = jax.lax.linalg.eig(A, compute_left_eigenvectors=False, enable_eigvec_derivs=True)
    least_stable = _least_stable(lam)
    slowest_overdamped = _slowest_overdamped(lam)
    # Keep one of each conjugate pair, by frequency; overdamped (real) roots and
    # the conjugates sort last and are marked by a non-positive frequency.
    key = jnp.where(oscillatory(lam), jnp.imag(lam), jnp.inf)
    order = jnp.argsort(key)[:n]
    lam, Q = lam[order], Z[:n, order].T  # (n, n_coords)
    x = Q if T is None else Q @ T.T  # physical free-DOF amplitudes
    if T is None:
        e = jnp.abs(x) ** 2 * jnp.diag(M)[None, :]
    else:
        e = jnp.abs(Q) ** 2  # basis is mass-normalised per block
    share = jnp.stack([e[:, groups == g].sum(-1) for g in range(4)], axis=-1)
    frac = jnp.stack([share[:, 0] + share[:, 1], share[:, 2], share[:, 3]], axis=-1)
    frac = frac / frac.sum(-1, keepdims=True)
    xv, xw = x[:, b_pos(grp, 0)], x[:, b_pos(grp, 1)]
    mv = jnp.diag(M)[b_pos(grp, 0)]
    fwd = (jnp.abs(xv + 1j * xw) ** 2 * mv).sum(-1)
    bwd = (jnp.abs(xv - 1j * xw) ** 2 * mv).sum(-1)
    forward = fwd / jnp.maximum(fwd + bwd, 1e-300)
    n_dof = NODE_DOFS * case.n_nodes
    shapes = jnp.zeros((x.shape[0], n_dof), dtype=x.dtype).at[:, free].set(x)
    return Modes(eigenvalues=lam, fractions=frac, forward=forward, shapes=shapes, least_stable=least_stable,
                 slowest_overdamped=slowest_overdamped)


def b_pos(grp: np.ndarray, g: int) -> np.ndarray:
    return np.nonzero(grp == g)[0]


def campbell(case: Case, rpms, **kwargs) -> Modes:
    """Complex modes at each speed of `rpms` (vmapped): a batch of `Modes`."""
    return jax.vmap(lambda r: complex_modes(case, r, **kwargs))(jnp.asarray(rpms, dtype=float))

