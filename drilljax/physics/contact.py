r"""Impactor–collar contact: Hertz stiffness (Eqs 2, A1–A5), Hunt–Crossley damping
(Eqs 3–4) and sliding friction (Eqs 5–18).

The Hertz constant $q_k$ of Goldsmith (the paper's ref. [14]) is computed from
complete elliptic integrals instead of read off a table. With the contact ellipse
of semi-axes $a \ge b$, eccentricity $e = \sqrt{1 - b^2/a^2}$, $m = e^2$, Johnson
(*Contact Mechanics*, ch. 3, Eqs 3.40ff) gives, for the gap $Ax^2 + By^2$ ($A \le B$)
and $1/E^* = \pi(\delta_1 + \delta_2)$,

$$F = \tfrac23 \pi a b p_0,\quad \delta = \frac{p_0 b K}{E^*},\quad
A = \frac{p_0 b (K - E)}{E^* e^2 a^2},\quad B = \frac{p_0 b\,[E/(1-e^2) - K]}{E^* e^2 a^2}.$$

Eliminating $p_0$ and $a$: $F = \frac{2\pi}{3} E^* \sqrt{(K-E)/A}\,\delta^{3/2} / (e K^{3/2})$,
and matching the paper's $k = \frac43 q_k / ((\delta_1+\delta_2)\sqrt{A+B})$ gives

$$\frac BA = \frac{E/(1-m) - K}{K - E},\qquad
q_k = \frac{\sqrt{(1 + B/A)(K - E)/m}}{2 K^{3/2}} \;\to\; \frac1\pi \text{ as } B/A \to 1.$$

Both are evaluated through $D = (K - E)/m$, which the AGM yields without the
$0/0$ at $m = 0$.
"""

import equinox as eqx
import jax
import jax.numpy as jnp
from jaxtyping import Array, ArrayLike, Float

from drilljax.io.schema import DAMPING_LAWS
from drilljax.physics.smoothing import smooth_ramp, smooth_sign

Planar = Float[ArrayLike, "*batch 2"]  # (y, z) components; aliases keep ruff from parsing the shape string

_AGM_STEPS = 12  # the AGM error squares each step: 12 converge to rounding for 1 - m down to ~1e-30
_NEWTON_STEPS = 5  # from the (B/A)^(2/pi) guess 3 reach round-off in ln(B/A) over B/A in [1, 1e4]; 2 spare


def _agm(kp, m):
    """``(K, E, D = (K - E)/m)`` from the complementary modulus ``kp = sqrt(1 - m)``.

    Uses ``E = K (1 - sum_n 2^(n-1) c_n^2)`` with ``c_0^2 = m`` and
    ``c_{n+1} = c_n^2 / (4 a_{n+1})``; carrying ``q_n = c_n^2 / m`` rather than
    ``c_n = (a_n - b_n)/2`` avoids cancellation and the 0/0 at ``m = 0`` (and stays
    analytic for ``m < 0``, which the root finder may visit).
    """

    def step(_, carry):
        a, b, q, s, weight = carry  # weight = 2^(n-1)
        a, b = 0.5 * (a + b), jnp.sqrt(a * b)
        q = m * q * q / (16.0 * a * a)
        return a, b, q, s + weight * q, 2.0 * weight

    one = jnp.ones_like(kp)
    a, _, _, s, _ = jax.lax.fori_loop(0, _AGM_STEPS, step, (one, kp, one, 0.5 * one, one))  # a loop compiles faster
    K = jnp.pi / (2.0 * a)
    D = K * s
    return K, K - m * D, D


def elliptic_ke(m: Float[ArrayLike, "..."]) -> tuple[Float[Array, "..."], Float[Array, "..."]]:
    """Complete elliptic integrals ``(K(m), E(m))`` of parameter ``m = e^2`` in ``[0, 1)``.

    Arithmetic–geometric mean with a fixed number of steps: double precision,
    differentiable (``grad`` finite on ``[0, 1)``), ``jit``/``vmap`` friendly.
    Same convention as ``scipy.special.ellipk`` / ``ellipe``. Near ``m = 1`` the rounding of
    ``m`` itself limits ``K`` (relative error ~ eps / (1 - m)); `hertz_qk` avoids this by
    working with ``sqrt(1 - m) = b/a`` directly.
    """
    m = jnp.asarray(m, dtype=float)
    K, E, _ = _agm(jnp.sqrt(1.0 - m), m)
    return K, E


def _log_ratio(x):
    """``ln(B/A)`` of the contact ellipse with axis ratio ``a/b = exp(x)``."""
    kp = jnp.exp(-x)  # b/a
    K, _, D = _agm(kp, -jnp.expm1(-2.0 * x))
    return jnp.log((K - D) / (kp * kp * D))


@jax.custom_jvp
def _log_axis_ratio(log_r):
    """``x = ln(a/b)`` solving ``_log_ratio(x) = log_r`` by Newton's method.

    ``ln(B/A)`` is nearly linear in ``ln(a/b)`` (Hamrock–Brewe ``a/b ~ (B/A)^(2/pi)``),
    so a fixed number of Newton steps from that guess converges; the derivative
    comes from the implicit-function theorem (the JVP rule), not from the loop.
    """

    def newton(_, x):
        f, df = jax.jvp(_log_ratio, (x,), (jnp.ones_like(x),))
        return x - (f - log_r) / df

    return jax.lax.fori_loop(0, _NEWTON_STEPS, newton, (2.0 / jnp.pi) * log_r)


@_log_axis_ratio.defjvp
def _log_axis_ratio_jvp(primals, tangents):
    (log_r,), (dlog_r,) = primals, tangents
    x = _log_axis_ratio(log_r)
    _, df = jax.jvp(_log_ratio, (x,), (jnp.ones_like(x),))
    return x, dlog_r / df


@jax.jit
def hertz_qk(b_over_a: Float[ArrayLike, "..."]) -> Float[Array, "..."]:
    """Goldsmith's Hertz constant ``q_k`` (dimensionless) for the curvature ratio ``B/A``.

    Defined by ``k = (4/3) q_k / ((delta_1 + delta_2) sqrt(A + B))`` (Eq. A1); see the
    module docstring for the derivation. ``q_k(1) = 1/pi`` (sphere on flat: 0.3183,
    Goldsmith's table 0.3180). Since swapping A and B only rotates the ellipse,
    ``q_k(r) = q_k(1/r)``, and ``B/A < 1`` is accepted on that basis; ``q_k`` is even in
    ``ln(B/A)``, so its derivative is 0 at ``B/A = 1``. Differentiable (implicit
    function theorem through the eccentricity solve); accurate for ``B/A`` up to 1e4.
    """
    log_r = jnp.abs(jnp.log(jnp.asarray(b_over_a, dtype=float)))
    x = _log_axis_ratio(log_r)
    K, _, D = _agm(jnp.exp(-x), -jnp.expm1(-2.0 * x))
    return 0.5 * jnp.sqrt((1.0 + jnp.exp(log_r)) * D) / K**1.5


def contact_stiffness(r_impactor, r_housing, e1, nu1, e2, nu2, r_axial=None) -> Float[Array, "..."]:
    """Hertz stiffness ``k`` (N/m^1.5, ``F = k delta^1.5``) of an impactor in a cylindrical cup (Eq. A1).

    **Arguments:**

    - `r_impactor`: the impactor's radius ``R1`` in the plane of the whirl, m.
    - `r_housing`: cup (housing bore) radius ``R2 > R1``, m; ``inf`` gives a flat wall.
    - `e1`, `nu1`: Young's modulus (Pa) and Poisson's ratio of the impactor.
    - `e2`, `nu2`: the same for the collar.
    - `r_axial`: radius of the impactor's face in the axial plane (the cup is straight along the
      axis), m: the crown of a slug's contact band; default `r_impactor` (a sphere, the paper's).

    Curvatures (Eqs A4–A5, the cup concave): ``A = (1/R1 - 1/R2)/2`` in the plane of the whirl,
    ``B = 1/(2 r_axial)`` along the axis, so for a sphere ``B/A = R2 / (R2 - R1)``; for
    ``R2 -> inf`` a sphere's is ``(4/3) E* sqrt(R1)``.
    """
    inv_r1, inv_r2 = 1.0 / jnp.asarray(r_impactor, float), 1.0 / jnp.asarray(r_housing, float)
    inv_ra = inv_r1 if r_axial is None else 1.0 / jnp.asarray(r_axial, float)
    A, B = 0.5 * (inv_r1 - inv_r2), 0.5 * inv_ra
    compliance = (1.0 - nu1**2) / (jnp.pi * e1) + (1.0 - nu2**2) / (jnp.pi * e2)  # delta_1 + delta_2, 1/Pa
    return (4.0 / 3.0) * hertz_qk(B / A) / (compliance * jnp.sqrt(A + B))


class ContactForces(eqx.Module):
    """What one contact (an impactor and its collar station, or a batch of them along the leading
    axes) exerts and dissipates: `impact_forces`. Forces are ``(..., 2)`` (y, z) in N, torques
    ``(...)`` in N m about each body's own centre."""

    force_on_collar: Float[Array, "*batch 2"]  # N (Eqs 13-14)
    torque_on_collar: Float[Array, "*batch"]  # N m (Eq. 15)
    force_on_impactor: Float[Array, "*batch 2"]  # N, the reaction (Eqs 16-17)
    torque_on_impactor: Float[Array, "*batch"]  # N m (Eq. 18); T_D / R2 = -T_I / R1
    normal_force: Float[Array, "*batch"]  # N >= 0: Hertz plus normal damping, the friction's normal load
    penetration: Float[Array, "*batch"]  # m, the smoothed penetration delta_s
    in_contact: Float[Array, "*batch"]  # 0..1, sigmoid(delta / gap_width)
    slip_speed: Float[Array, "*batch"]  # m/s, v_tQ - v_tP
    dissipated_power: Float[Array, "*batch"]  # W >= 0, what the contact takes out of the pair


def impact_forces(
    rel_pos: Planar,
    rel_vel: Planar,
    collar_speed: Float[ArrayLike, "..."],
    impactor_speed: Float[ArrayLike, "..."],
    clearance,
    k,
    alpha,
    friction,
    r_impactor,
    r_housing,
    *,
    gap_width,
    speed_width,
    normal_width=1e-2,
    damping_along: str = "relative_velocity",
) -> ContactForces:
    r"""Contact forces and torques between an impactor and its collar station (Eqs 9–18).

    Elastic Hertz force $k\delta^{3/2}$ along $\mathbf n$ (unit vector from collar
    centre D to impactor centre I), Hunt–Crossley damping with $c = \tfrac32 \alpha k \delta^{3/2}$,
    and sliding friction
    $\mu N$ along $\mathbf t = (-\sin\beta, \cos\beta)$ against the slip
    $v_{t,Q} - v_{t,P} = -\dot{\boldsymbol\delta}\cdot\mathbf t + \omega_D R_2 - \omega_I R_1$
    of the wall point Q relative to the impactor point P. The eccentric unbalance
    of Eqs 11–12 is not included.

    The damping force acts along one of two directions (`damping_along`):

    - ``"relative_velocity"`` (the paper's law): $c\,\dot{\boldsymbol\delta}$, along the
      whole relative velocity of the centres (Eq. 10: the paper's $c\dot\delta$ at angle
      $\beta_c$, Eqs 13–14). Its sideways part also damps a line of centres that turns while
      the penetration stays put: an impactor carried round its wall at the whirl speed
      $\omega$ dissipates $c(\omega C_0)^2$ without slipping. It acts at the centres, a
      distance $d$ apart, with no couple, so it does not conserve the pair's angular
      momentum (it adds $-d\,c\,\dot{\boldsymbol\delta}\cdot\mathbf t$).
    - ``"normal"``: $c\,\dot\delta_n \mathbf n$, the Hunt–Crossley law on the rate of
      penetration only. A rolling impactor then dissipates nothing, and the pair's angular
      momentum is conserved up to the $O(\delta)$ offset of the contact point.

    Both give the same head-on impacts, and the friction's normal load is the same
    ``elastic + c (rel_vel . n)`` (the paper's $k\delta^{3/2} + c\dot\delta\cos(\beta - \beta_c)$).

    **Arguments:** (all broadcast against each other; ``...`` is e.g. the impactor axis)

    - `rel_pos`: ``(y_I - y_D, z_I - z_D)``, m.
    - `rel_vel`: its time derivative, m/s.
    - `collar_speed`, `impactor_speed`: absolute rotation speeds ``omega_D``, ``omega_I``, rad/s.
    - `clearance`: radial clearance ``C_0``, m.
    - `k`: Hertz stiffness, N/m^1.5 (`contact_stiffness`).
    - `alpha`: Hunt–Crossley coefficient, s/m (COR ~ 1 - alpha v).
    - `friction`: sliding friction coefficient ``mu``.
    - `r_impactor`, `r_housing`: lever arms ``R1`` (P about I) and ``R2`` (Q about D), m.
    - `gap_width`: m, width of the smooth ramp ``delta_s = smooth_ramp(delta, gap_width)``;
      contact starts ~``gap_width`` early and the force is ~``k (gap_width e^(delta/gap_width))^1.5``
      out of contact.
    - `speed_width`: m/s, width of the ``tanh`` replacing ``sign`` of the slip speed.
    - `normal_width`: dimensionless width of the smooth clip of the friction normal force
      ``N = k delta_s^1.5 * ramp(1 + 1.5 alpha (rel_vel . n))`` at zero; the clip only acts when the
      Hunt–Crossley force turns adhesive (separation faster than ``1/(1.5 alpha)``).
    - `damping_along`: ``"relative_velocity"`` (default, the paper's) or ``"normal"`` (see above);
      a static Python string.

    **Returns:** a `ContactForces`: the forces and torques on collar (Eqs 13–15) and
    impactor (Eqs 16–18), equal and opposite forces, torques ``T_D / R2 = -T_I / R1``; the
    normal load ``N >= 0``; the penetration; the contact state; the slip speed; and the
    dissipated power ``c |rel_vel|^2`` (``c (rel_vel . n)^2`` along ``"normal"``)
    ``+ mu N sign_s(slip) slip >= 0``, W, the power the contact takes out of the pair (the work
    of its forces and torques on both bodies, elastic part excluded, with the sign reversed).

    At ``rel_pos = 0`` the direction ``n`` is undefined and set to 0 (double ``where``:
    finite gradients); the forces there vanish anyway as long as ``clearance >> gap_width``.
    """
    if damping_along not in DAMPING_LAWS:
        raise ValueError(f"damping_along: must be one of {', '.join(map(repr, DAMPING_LAWS))}, got {damping_along!r}")
    rel_pos, rel_vel = jnp.asarray(rel_pos, float), jnp.asarray(rel_vel, float)
    # Component by component (y, z) rather than on (..., 2) arrays: the same arithmetic with no
    # reductions over the last axis, so XLA fuses the whole law into a few kernels.
    ry, rz, vy, vz = rel_pos[..., 0], rel_pos[..., 1], rel_vel[..., 0], rel_vel[..., 1]
    d2 = ry * ry + rz * rz
    centred = d2 == 0.0
    d_safe = jnp.sqrt(jnp.where(centred, 1.0, d2))
    dist = jnp.where(centred, 0.0, d_safe)
    ny, nz = jnp.where(centred, 0.0, ry / d_safe), jnp.where(centred, 0.0, rz / d_safe)  # n; t = (-nz, ny)

    delta = dist - clearance
    delta_s = smooth_ramp(delta, gap_width)
    elastic = k * delta_s**1.5  # pow (not x*sqrt(x)) keeps the gradient 0, not NaN, if delta_s underflows
    damping = 1.5 * alpha * elastic  # c, N s/m
    v_n = vy * ny + vz * nz
    normal = elastic * smooth_ramp(1.0 + 1.5 * alpha * v_n, normal_width)

    slip = collar_speed * r_housing - impactor_speed * r_impactor - (vz * ny - vy * nz)
    tangential = friction * normal * smooth_sign(slip, speed_width)  # signed, along t on the impactor

    if damping_along == "normal":
        dy, dz, damped_sq = damping * v_n * ny, damping * v_n * nz, v_n * v_n
    else:
        dy, dz, damped_sq = damping * vy, damping * vz, vy * vy + vz * vz
    force_on_collar = jnp.stack([elastic * ny + dy + tangential * nz,
                                 elastic * nz + dz - tangential * ny], axis=-1)
    return ContactForces(
        force_on_collar=force_on_collar,
        torque_on_collar=-r_housing * tangential,
        force_on_impactor=-force_on_collar,
        torque_on_impactor=r_impactor * tangential,
        normal_force=normal,
        penetration=delta_s,
        in_contact=jax.nn.sigmoid(delta / gap_width),
        slip_speed=slip,
        dissipated_power=damping * damped_sq + tangential * slip,
    )
