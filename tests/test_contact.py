"""Contact laws: elliptic integrals, Hertz constant and stiffness, impact forces."""

import dataclasses

import diffrax
import jax
import jax.numpy as jnp
import numpy as np
import pytest
from scipy.optimize import brentq
from scipy.special import ellipe, ellipk

from drilljax.physics.contact import (
    DAMPING_LAWS,
    _log_axis_ratio,
    _log_ratio,
    contact_stiffness,
    elliptic_ke,
    hertz_qk,
    impact_forces,
)

STEEL = (2.1e11, 0.3)
R1, R2 = 0.05, 0.06
C0 = 0.01


def _scipy_axes(b_over_a):
    """Eccentricity^2 of the Hertz contact ellipse for B/A, solved independently with SciPy."""

    def residual(log_ab):  # log(a/b) keeps 1 - m representable up to B/A ~ 1e4
        m = -np.expm1(-2 * log_ab)
        K, E = ellipk(m), ellipe(m)
        return (E / (1 - m) - K) / (K - E) - b_over_a

    return -np.expm1(-2 * brentq(residual, 1e-6, 12.0, xtol=1e-14, rtol=1e-15))


def _scipy_stiffness(r1, r2, e1, nu1, e2, nu2, delta=1e-5):
    """k = F / delta^1.5 from Johnson's elliptical Hertz solution (p0, a, b at a given delta)."""
    A, B = 0.5 * (1 / r1 - 1 / r2), 0.5 / r1
    e_star = 1 / ((1 - nu1**2) / e1 + (1 - nu2**2) / e2)
    m = _scipy_axes(B / A)
    K, E = ellipk(m), ellipe(m)
    # delta = p0 b K / E*, A = p0 b (K - E) / (E* m a^2)  =>  a, then b, p0, F.
    a = np.sqrt(delta * (K - E) / (K * m * A))
    b = a * np.sqrt(1 - m)
    p0 = delta * e_star / (b * K)
    return 2 / 3 * np.pi * a * b * p0 / delta**1.5


# ---------------------------------------------------------------- elliptic integrals, q_k, k


def test_elliptic_ke_matches_scipy():
    m = np.concatenate([np.linspace(0.0, 0.999, 301), 1 - np.logspace(-3, -12, 40)])
    K, E = jax.jit(elliptic_ke)(m)
    np.testing.assert_allclose(K, ellipk(m), rtol=1e-14)
    np.testing.assert_allclose(E, ellipe(m), rtol=1e-13)
    # dK/dm = (E - (1-m) K) / (2 m (1-m)), dE/dm = (E - K) / (2m); both pi/8 in size at m = 0.
    mm = np.array([0.0, 0.3, 0.9, 0.999])
    dK, dE = jax.vmap(jax.jacfwd(elliptic_ke))(mm)
    with np.errstate(invalid="ignore", divide="ignore"):
        ref_dK = (ellipe(mm) - (1 - mm) * ellipk(mm)) / (2 * mm * (1 - mm))
        ref_dE = (ellipe(mm) - ellipk(mm)) / (2 * mm)
    ref_dK[0], ref_dE[0] = np.pi / 8, -np.pi / 8
    np.testing.assert_allclose(dK, ref_dK, rtol=1e-11)
    np.testing.assert_allclose(dE, ref_dE, rtol=1e-11)


def test_eccentricity_newton_converges():
    log_r = np.log(np.logspace(0.0, 4.0, 4001))
    x = jax.jit(_log_axis_ratio)(log_r)
    assert np.max(np.abs(jax.vmap(_log_ratio)(x) - log_r)) < 1e-13
    for r in [1.5, 6.0, 100.0, 1000.0]:
        np.testing.assert_allclose(-np.expm1(-2 * _log_axis_ratio(np.log(r))), _scipy_axes(r), rtol=1e-12)


def test_hertz_qk_values():
    assert hertz_qk(1.0) == pytest.approx(1 / np.pi, rel=1e-15)
    assert abs(hertz_qk(1.0) - 0.3180) < 5e-4  # Goldsmith's tabulated sphere-on-flat value
    r = np.array([1.001, 1.01, 2.0, 6.0, 10.0, 100.0, 1000.0, 1e4])
    q = jax.jit(hertz_qk)(r)
    ref = []
    for ri in r:
        m = _scipy_axes(ri)
        K, E = ellipk(m), ellipe(m)
        ref.append(0.5 * np.sqrt((1 + ri) * (K - E) / m) / K**1.5)
    np.testing.assert_allclose(q, ref, rtol=1e-9)  # SciPy's K - E loses digits near m = 0
    np.testing.assert_allclose(hertz_qk(1 / r), q, rtol=1e-13)  # swapping A and B


def test_hertz_qk_gradient():
    g = jax.jit(jax.vmap(jax.grad(hertz_qk)))
    assert g(jnp.array([1.0]))[0] == pytest.approx(0.0, abs=1e-15)  # q_k is even in ln(B/A)
    r = np.array([1.001, 1.5, 6.0, 100.0, 900.0])
    h = 1e-5 * r
    fd = (hertz_qk(r + h) - hertz_qk(r - h)) / (2 * h)
    np.testing.assert_allclose(g(r), fd, rtol=1e-7, atol=1e-10)  # FD round-off ~3e-12
    # The implicit-function JVP is itself differentiable: second derivative vs FD.
    h2 = 1e-3 * r
    fd2 = (hertz_qk(r + h2) - 2 * hertz_qk(r) + hertz_qk(r - h2)) / h2**2
    np.testing.assert_allclose(jax.jit(jax.vmap(jax.grad(jax.grad(hertz_qk))))(r), fd2, rtol=1e-4)


def test_contact_stiffness():
    # Equal curvatures (flat wall): k = (4/3) E* sqrt(R1).
    e_star = STEEL[0] / (2 * (1 - STEEL[1] ** 2))
    assert contact_stiffness(R1, jnp.inf, *STEEL, *STEEL) == pytest.approx(4 / 3 * e_star * np.sqrt(R1), rel=1e-14)
    for r2 in [0.051, R2, 0.1, 1.0, 100.0]:
        assert contact_stiffness(R1, r2, *STEEL, *STEEL) == pytest.approx(_scipy_stiffness(R1, r2, *STEEL, *STEEL),
                                                                           rel=1e-9)
    # A softer impactor: only delta_1 + delta_2 enters.
    assert contact_stiffness(R1, R2, 1e11, 0.25, *STEEL) == pytest.approx(
        _scipy_stiffness(R1, R2, 1e11, 0.25, *STEEL), rel=1e-9)
    grads = jax.grad(contact_stiffness, argnums=(0, 1))(R1, R2, *STEEL, *STEEL)
    h = 1e-7
    fd1 = (contact_stiffness(R1 + h, R2, *STEEL, *STEEL) - contact_stiffness(R1 - h, R2, *STEEL, *STEEL)) / (2 * h)
    fd2 = (contact_stiffness(R1, R2 + h, *STEEL, *STEEL) - contact_stiffness(R1, R2 - h, *STEEL, *STEEL)) / (2 * h)
    np.testing.assert_allclose(grads, [fd1, fd2], rtol=1e-6)


# ---------------------------------------------------------------- impact forces

K_HZ = 5.7e10  # N/m^1.5, about the steel R1 = 50 mm, R2 = 60 mm pair
WIDTHS = dict(gap_width=1e-7, speed_width=1e-3)


def _forces(rel_pos, rel_vel, w_d, w_i, clearance=C0, alpha=0.3, mu=0.4, k=K_HZ, **widths):
    return impact_forces(rel_pos, rel_vel, w_d, w_i, clearance, k, alpha, mu, R1, R2, **(widths or WIDTHS))


def _random_contacts(n, seed=0, depth=(1e-6, 3e-5)):
    rng = np.random.default_rng(seed)
    beta = rng.uniform(-np.pi, np.pi, n)
    d = C0 + rng.uniform(*depth, n)
    rel_pos = np.stack([d * np.cos(beta), d * np.sin(beta)], -1)
    v_d, v_i = rng.normal(0, 0.3, (n, 2)), rng.normal(0, 0.3, (n, 2))
    w_d, w_i = rng.normal(0, 10, n), rng.normal(0, 10, n)
    return rel_pos, v_d, v_i, w_d, w_i


def _hunt_crossley_cor(alpha, v):
    """Exact COR of m x'' + k x^1.5 (1 + 1.5 alpha x') = 0: the energy-like integral
    u - ln(1 + u) (u = 1.5 alpha x') is the same at impact and at separation."""
    x = 1.5 * alpha * v
    y = brentq(lambda y: (x - np.log1p(x)) - (-y - np.log1p(-y)), 0.0, x, xtol=1e-16, rtol=1e-15)
    return y / x


@jax.jit
def _rebound_speed(v, alpha):
    """Impactor (20 kg) thrown at v onto a fixed collar wall; returns (final velocity, final delta)."""
    mass, gap = 20.0, 1e-10
    delta_max = (1.25 * mass * v**2 / K_HZ) ** 0.4

    def rhs(t, y, args):
        f = impact_forces(jnp.array([C0 + y[0], 0.0]), jnp.array([y[1], 0.0]), 0.0, 0.0, C0, K_HZ, alpha, 0.0,
                          R1, R2, gap_width=gap, speed_width=1e-3)
        return jnp.array([y[1], f.force_on_impactor[0] / mass])

    sol = diffrax.diffeqsolve(
        diffrax.ODETerm(rhs), diffrax.Dopri8(), 0.0, 8.0 * delta_max / v, 1e-3 * delta_max / v,
        jnp.array([-200 * gap, v]), stepsize_controller=diffrax.PIDController(rtol=1e-11, atol=1e-17),
        max_steps=100_000,
    )
    return sol.ys[-1, 1], sol.ys[-1, 0]


COR_CASES = [(v, a) for a in (0.1, 0.3, 0.6) for v in (0.05, 0.1, 0.2, 0.35, 0.5)]


@pytest.mark.parametrize("v, alpha", COR_CASES)
def test_hunt_crossley_restitution(v, alpha):
    v_out, delta_end = _rebound_speed(v, alpha)
    assert delta_end < -1e-8  # separated
    e = -float(v_out) / v
    av = alpha * v
    # The integration reproduces the exact Hunt–Crossley COR...
    assert e == pytest.approx(_hunt_crossley_cor(alpha, v), abs=3e-10)  # measured: 3.6e-12 to 1.19e-10
    # ...which is 1 - alpha v + (alpha v)^2 - ...: Eq. 3 holds to first order only.
    assert abs(e - (1 - av)) <= 1.01 * av**2
    assert abs(e - (1 - av + av**2)) <= 1.2 * av**3


def test_action_reaction_and_paper_equations():
    rel_pos, v_d, v_i, w_d, w_i = _random_contacts(64)
    rel_vel = v_i - v_d
    widths = dict(gap_width=1e-13, speed_width=1e-12)  # tight widths: compare with the non-smooth paper law
    f = _forces(rel_pos, rel_vel, w_d, w_i, **widths)
    np.testing.assert_array_equal(f.force_on_collar, -f.force_on_impactor)
    np.testing.assert_allclose(f.torque_on_collar / R2, -f.torque_on_impactor / R1, rtol=1e-14)

    # Eqs 5–18 transcribed literally, with angles.
    k, alpha, mu = K_HZ, 0.3, 0.4
    beta = np.arctan2(rel_pos[:, 1], rel_pos[:, 0])
    beta_c = np.arctan2(rel_vel[:, 1], rel_vel[:, 0])
    delta = np.hypot(rel_pos[:, 0], rel_pos[:, 1]) - C0
    el = k * delta**1.5
    c = 1.5 * alpha * el
    dd = np.hypot(rel_vel[:, 0], rel_vel[:, 1])
    t_hat = np.stack([np.cos(beta + np.pi / 2), np.sin(beta + np.pi / 2)], -1)
    v_tp = np.sum(v_i * t_hat, -1) + w_i * R1  # omega x r_{P/I}, r_{P/I} = R1 n
    v_tq = np.sum(v_d * t_hat, -1) + w_d * R2
    normal = el + c * dd * np.cos(beta - beta_c)
    s = np.sign(v_tq - v_tp)
    f_dy = el * np.cos(beta) + c * dd * np.cos(beta_c) - normal * mu * np.cos(beta + np.pi / 2) * s
    f_dz = el * np.sin(beta) + c * dd * np.sin(beta_c) - normal * mu * np.sin(beta + np.pi / 2) * s
    np.testing.assert_allclose(f.force_on_collar, np.stack([f_dy, f_dz], -1), rtol=1e-9, atol=1e-9 * el.max())
    np.testing.assert_allclose(f.torque_on_collar, -R2 * mu * normal * s, rtol=1e-9)
    np.testing.assert_allclose(f.torque_on_impactor, R1 * mu * normal * s, rtol=1e-9)
    np.testing.assert_allclose(f.normal_force, normal, rtol=1e-9)
    np.testing.assert_allclose(f.penetration, delta, rtol=1e-7)
    np.testing.assert_allclose(f.slip_speed, v_tq - v_tp, rtol=1e-12, atol=1e-15)


def test_no_force_out_of_contact():
    gap = WIDTHS["gap_width"]
    rng = np.random.default_rng(1)
    beta = rng.uniform(-np.pi, np.pi, 32)
    bound = 1e-6 * K_HZ * gap**1.5  # softplus(-10)^1.5 = 3.1e-7, times <= 2.3 for damping and friction
    for depth, tol in [(-10 * gap, bound), (-1e4 * gap, 0.0), (-C0, 0.0)]:
        d = C0 + depth
        f = _forces(np.stack([d * np.cos(beta), d * np.sin(beta)], -1), rng.normal(0, 0.5, (32, 2)),
                    rng.normal(0, 10, 32), rng.normal(0, 10, 32))
        for key in ["force_on_collar", "force_on_impactor", "torque_on_collar", "torque_on_impactor",
                    "normal_force"]:
            assert np.max(np.abs(getattr(f, key))) <= tol, (depth, key)


@pytest.mark.parametrize("along", DAMPING_LAWS)
def test_friction_and_damping_dissipate_elastic_conserves(along):
    rel_pos, v_d, v_i, w_d, w_i = _random_contacts(256, seed=2)
    rel_vel = v_i - v_d
    f = _forces(rel_pos, rel_vel, w_d, w_i, **WIDTHS, damping_along=along)
    el = _forces(rel_pos, rel_vel, w_d, w_i, alpha=0.0, mu=0.0)  # the elastic part alone
    power = (np.sum(f.force_on_collar * v_d, -1) + f.torque_on_collar * w_d
             + np.sum(f.force_on_impactor * v_i, -1) + f.torque_on_impactor * w_i)
    p_el = np.sum(el.force_on_collar * v_d, -1) + np.sum(el.force_on_impactor * v_i, -1)
    p_diss = power - p_el
    assert np.all(p_diss <= 1e-12 * np.abs(power).max())
    # ... and equals -(c |v|^2 + mu N slip sign(slip)), v the damped velocity: all of rel_vel or its normal part.
    c = 1.5 * 0.3 * K_HZ * f.penetration ** 1.5
    n = rel_pos / np.linalg.norm(rel_pos, axis=-1, keepdims=True)
    damped_sq = np.sum(rel_vel**2, -1) if along == "relative_velocity" else np.sum(rel_vel * n, -1) ** 2
    expected = -(c * damped_sq
                 + 0.4 * f.normal_force * f.slip_speed * np.tanh(f.slip_speed / WIDTHS["speed_width"]))
    np.testing.assert_allclose(p_diss, expected, rtol=1e-9, atol=1e-12 * np.abs(expected).max())
    # The law reports that power itself (the simulator integrates it as the dissipated energy).
    np.testing.assert_allclose(f.dissipated_power, -p_diss, rtol=1e-9, atol=1e-12 * np.abs(expected).max())
    assert np.all(f.dissipated_power >= 0.0)

    # Elastic force = -grad of a potential: its Jacobian is symmetric (curl-free), including near onset.
    def elastic(p):
        return _forces(p, jnp.zeros(2), 0.0, 0.0, alpha=0.0, mu=0.0).force_on_impactor

    jac = jax.jit(jax.vmap(jax.jacfwd(elastic)))
    points = np.concatenate([rel_pos[:8], [[C0, 0.0], [0.6 * (C0 - 1e-7), -0.8 * (C0 - 1e-7)]]])
    for J in jac(points):
        np.testing.assert_allclose(J, J.T, rtol=1e-10, atol=1e-10 * np.abs(J).max())


def test_damping_laws_differ_only_in_the_sideways_damping():
    """The two damping directions give the same normal load, friction and head-on impact; they
    differ by the damping of the sideways relative velocity, which the paper's law applies at
    the centres, a distance d apart, without a couple: the pair's forces and torques then have
    a net moment -d c (rel_vel . t), where the normal law leaves only delta x friction (the
    contact point's offset from the line of the centre forces)."""
    rel_pos, v_d, v_i, w_d, w_i = _random_contacts(128, seed=3)
    rel_vel = v_i - v_d
    paper = _forces(rel_pos, rel_vel, w_d, w_i, damping_along="relative_velocity", **WIDTHS)
    normal = _forces(rel_pos, rel_vel, w_d, w_i, damping_along="normal", **WIDTHS)
    for key in ("normal_force", "torque_on_collar", "torque_on_impactor", "slip_speed", "penetration"):
        np.testing.assert_array_equal(getattr(paper, key), getattr(normal, key))
    d = np.linalg.norm(rel_pos, axis=-1)
    n = rel_pos / d[:, None]
    t = np.stack([-n[:, 1], n[:, 0]], -1)
    c = 1.5 * 0.3 * K_HZ * paper.penetration ** 1.5
    v_t = np.sum(rel_vel * t, -1)
    np.testing.assert_allclose(paper.force_on_collar - normal.force_on_collar, (c * v_t)[:, None] * t,
                               rtol=1e-12, atol=1e-12 * np.abs(paper.force_on_collar).max())
    # Net moment about the origin of the forces at the centres (collar at 0, impactor at rel_pos) and the torques.
    def moment(f):
        fi = f.force_on_impactor
        return rel_pos[:, 0] * fi[:, 1] - rel_pos[:, 1] * fi[:, 0] + f.torque_on_collar + f.torque_on_impactor

    tangential = paper.torque_on_impactor / R1  # signed friction force along t on the impactor
    offset = (d - C0) * tangential
    scale = float(d.max() * np.abs(paper.force_on_collar).max())
    np.testing.assert_allclose(moment(normal), offset, rtol=1e-9, atol=1e-12 * scale)
    np.testing.assert_allclose(moment(paper), offset - d * c * v_t, rtol=1e-9, atol=1e-12 * scale)
    assert np.median(np.abs(d * c * v_t)) > 100 * np.median(np.abs(offset))  # the paper's couple is not small
    # Head on (rel_vel along n) both laws are the same law: the same impacts and restitution.
    head_on = np.sum(rel_vel * n, -1)[:, None] * n
    a = _forces(rel_pos, head_on, w_d, w_i, damping_along="relative_velocity", **WIDTHS)
    b = _forces(rel_pos, head_on, w_d, w_i, damping_along="normal", **WIDTHS)
    np.testing.assert_allclose(a.force_on_collar, b.force_on_collar, rtol=1e-12,
                               atol=1e-12 * np.abs(a.force_on_collar).max())
    with pytest.raises(ValueError, match="damping_along"):
        _forces(rel_pos, rel_vel, w_d, w_i, damping_along="tangent", **WIDTHS)


def test_rolling_impactor_dissipates_only_under_the_papers_damping():
    """An impactor pressed on its wall and carried round it at omega, rolling without slip:
    the penetration does not change, but the line of centres turns, so the relative velocity
    of the centres is omega d sideways. The paper's law dissipates c (omega d)^2; the normal
    law nothing."""
    omega, depth = 12.5, 2e-5
    beta = np.linspace(0.0, 2 * np.pi, 7)
    d = C0 + depth
    n = np.stack([np.cos(beta), np.sin(beta)], -1)
    rel_pos, rel_vel = d * n, omega * d * np.stack([-n[:, 1], n[:, 0]], -1)
    w_d = np.full(7, 10.0)
    w_i = (w_d * R2 - omega * d) / R1  # no slip: omega_D R2 - omega_I R1 - rel_vel . t = 0
    paper = _forces(rel_pos, rel_vel, w_d, w_i, damping_along="relative_velocity", **WIDTHS)
    normal = _forces(rel_pos, rel_vel, w_d, w_i, damping_along="normal", **WIDTHS)
    np.testing.assert_allclose(paper.slip_speed, 0.0, atol=1e-15)
    c = 1.5 * 0.3 * K_HZ * paper.penetration ** 1.5
    np.testing.assert_allclose(paper.dissipated_power, c * (omega * d) ** 2, rtol=1e-12)
    assert float(np.min(paper.dissipated_power)) > 0.1  # W
    np.testing.assert_allclose(normal.dissipated_power, 0.0, atol=1e-12)


def test_gradients_finite_and_match_fd():
    @jax.jit
    def f_all(rel_pos, rel_vel, w_d, w_i, clearance):
        f = impact_forces(rel_pos, rel_vel, w_d, w_i, clearance, K_HZ, 0.3, 0.4, R1, R2, gap_width=1e-6,
                          speed_width=1e-3)
        return jnp.concatenate([f.force_on_collar, f.torque_on_collar[None], f.normal_force[None]])

    jacs = {jac: jax.jit(jac(f_all, argnums=(0, 1, 2, 3, 4))) for jac in (jax.jacfwd, jax.jacrev)}

    zero, v = jnp.zeros(2), jnp.array([0.1, -0.2])
    # Centred impactor, zero gap and zero speeds: the singular points of |rel_pos| and sign.
    for args in [(zero, v, 1.0, 2.0, C0), (zero, zero, 0.0, 0.0, 0.0), (jnp.array([C0, 0.0]), zero, 0.0, 0.0, C0),
                 (jnp.array([0.0, C0]), v, 0.0, 0.0, C0)]:
        for jac in jacs.values():
            for g in jac(*args):
                assert np.all(np.isfinite(g))
    normal = jax.grad(lambda c: f_all(jnp.array([C0, 0.0]), zero, 0.0, 0.0, c)[-1])(C0)
    assert np.isfinite(normal) and normal < 0

    # Away from kinks (delta = 3 gap widths, slip = 20 speed widths), against central differences.
    beta = 0.7
    p0 = (C0 + 3e-6) * jnp.array([np.cos(beta), np.sin(beta)])
    args = [p0, v, 1.0, 1.5, C0]
    steps = [1e-10, 1e-6, 1e-6, 1e-6, 1e-10]
    for i, (J, h) in enumerate(zip(jacs[jax.jacfwd](*args), steps, strict=True)):
        x = np.asarray(args[i], float)
        cols = []
        for e in np.eye(x.size) if x.ndim else [1.0]:
            xp, xm = list(args), list(args)
            xp[i], xm[i] = x + h * e, x - h * e
            cols.append((f_all(*xp) - f_all(*xm)) / (2 * h))
        fd = np.stack(cols, -1).reshape(np.shape(J))
        np.testing.assert_allclose(J, fd, rtol=1e-5, atol=1e-6 * np.abs(fd).max())


def test_jit_vmap_batch_of_impactors():
    rel_pos, v_d, v_i, w_d, w_i = _random_contacts(6, seed=3)
    rel_vel = v_i - v_d
    k = K_HZ * np.linspace(0.5, 1.5, 6)
    alpha = np.linspace(0.1, 0.6, 6)
    r1 = np.linspace(0.04, 0.05, 6)

    def one(p, u, wd, wi, kk, a, rr):
        return impact_forces(p, u, wd, wi, C0, kk, a, 0.4, rr, R2, **WIDTHS)

    batched = jax.jit(one)(rel_pos, rel_vel, w_d, w_i, k, alpha, r1)  # broadcasting over the impactor axis
    mapped = jax.jit(jax.vmap(one))(rel_pos, rel_vel, w_d, w_i, k, alpha, r1)
    for key in (f.name for f in dataclasses.fields(batched)):
        np.testing.assert_allclose(getattr(batched, key), getattr(mapped, key), rtol=1e-14, err_msg=key)
        assert getattr(batched, key).shape == ((6, 2) if key.startswith("force") else (6,)), key
    g = jax.grad(lambda a: jnp.sum(one(rel_pos, rel_vel, w_d, w_i, k, a, r1).torque_on_collar))(alpha)
    assert g.shape == (6,) and np.all(np.isfinite(g))
