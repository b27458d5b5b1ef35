"""Torque-on-bit laws (Eq. 22, Fig. 4) and the torsional-damper coupling (Eqs 23–24)."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import drilljax as dj
from drilljax.errors import CaseError
from drilljax.physics.bit import BIT_MODELS, bit_torque, coulomb_torque, damper_coupling_torque, stribeck_torque

T_STT, RATIO, LAM = 2000.0, 0.8, 0.5  # N m, -, s/rad
W, DECAY = 1e-3, 0.05  # rad/s


def coulomb(omega, w=W, decay=DECAY):
    return coulomb_torque(omega, T_STT, RATIO, speed_width=w, decay_speed=decay)


def stribeck(omega, w=W):
    return stribeck_torque(omega, T_STT, LAM, speed_width=w)


def damper(rel, w=W):
    return damper_coupling_torque(rel, 30.0, 150.0, speed_width=w)


LAWS = [coulomb, stribeck, damper]


def test_limits_far_from_zero_speed():
    omega = np.array([1.0, 3.0, 10.0, 50.0])  # >= 20 decay speeds, >= 1000 widths
    np.testing.assert_allclose(coulomb(omega), -RATIO * T_STT, rtol=1e-8)
    np.testing.assert_allclose(coulomb(-omega), RATIO * T_STT, rtol=1e-8)
    np.testing.assert_allclose(stribeck(omega), -T_STT / (1 + LAM * omega), rtol=LAM * W)  # smooth_abs ~ |omega| - W
    np.testing.assert_allclose(damper(omega), 30.0 * omega + 150.0, rtol=1e-14)
    assert coulomb(0.0) == 0.0 and stribeck(0.0) == 0.0 and damper(0.0) == 0.0


@pytest.mark.parametrize("law", LAWS)
def test_odd_symmetry(law):
    omega = np.linspace(-2.0, 2.0, 401)
    np.testing.assert_array_equal(law(-omega), -law(omega))


def test_resisting_and_dissipative():
    omega = np.linspace(-5, 5, 1001)
    for law in (coulomb, stribeck):
        assert np.all(law(omega) * omega <= 0)  # the bit torque only takes power out
    # Damper pair: torque tau on the collar, -tau on the damper; power tau*w_B - tau*w_A = -tau*rel <= 0.
    assert np.all(damper(omega) * omega >= 0)


def test_coulomb_peak_approaches_static_torque():
    deficits = []
    for r in [1e-1, 1e-2, 1e-3, 1e-4]:  # speed_width / decay_speed
        omega = np.linspace(0.0, 20 * r * DECAY, 200_001)
        peak = -np.min(coulomb(omega, w=r * DECAY))
        deficits.append(1 - peak / T_STT)
        assert 0 < deficits[-1] < r * np.log(1 / r)  # the docstring's O(r ln(1/r))
    assert np.all(np.diff(deficits) < 0)
    # Away from zero speed the excess decays to T_sld on the scale decay_speed.
    expected = T_STT * (RATIO + (1 - RATIO) * np.exp(-3))
    assert -float(coulomb(3 * DECAY, w=1e-4 * DECAY)) == pytest.approx(expected, rel=1e-3)


def test_convergence_to_nonsmooth_laws():
    omega = np.array([-1.0, -0.2, -0.05, 0.02, 0.1, 0.7, 2.0])
    exact_c = -np.sign(omega) * RATIO * T_STT
    exact_s = -np.sign(omega) * T_STT / (1 + LAM * np.abs(omega))
    err_c, err_s = [], []
    for scale in [1e-1, 1e-2, 1e-3, 1e-4]:  # shrink both widths together
        err_c.append(np.max(np.abs(coulomb(omega, w=scale * 1e-2, decay=scale * 1e-1) - exact_c)))
        err_s.append(np.max(np.abs(stribeck(omega, w=scale * 1e-2) - exact_s)))
    # Coulomb: exponentially fast (exp(-|omega|/decay)); Stribeck: linearly, error ~ T_S0 lam speed_width.
    assert np.all(np.diff(err_c) <= 0) and err_c[1] < 1e-3 * err_c[0] and err_c[-1] < 1e-9 * T_STT
    np.testing.assert_allclose(np.array(err_s[:-1]) / err_s[1:], 10.0, rtol=0.05)
    assert err_s[-1] < 1e-5 * T_STT


def test_gradients_finite_at_zero_speed():
    for law in LAWS:
        g = jax.grad(law)(0.0)
        assert np.isfinite(g) and (g > 0 if law is damper else g < 0)
    g0 = jax.grad(coulomb)(0.0)
    assert float(g0) == pytest.approx(-T_STT / W, rel=1e-12)  # the tanh slope: stiff, but finite
    # Gradients with respect to the parameters, everywhere including omega = 0.
    g_c = jax.grad(lambda p, w: coulomb_torque(w, p[0], p[1], speed_width=p[2], decay_speed=p[3]))
    g_s = jax.grad(lambda p, w: stribeck_torque(w, p[0], p[1], speed_width=p[2]))
    for omega in [0.0, 1e-4, 0.3]:
        assert np.all(np.isfinite(g_c(jnp.array([T_STT, RATIO, W, DECAY]), omega)))
        assert np.all(np.isfinite(g_s(jnp.array([T_STT, LAM, W]), omega)))
    # Against central differences away from the kink.
    for law in LAWS:
        for omega in [2e-3, 0.04, 1.3]:
            h = 1e-7
            fd = (law(omega + h) - law(omega - h)) / (2 * h)
            assert float(jax.grad(law)(omega)) == pytest.approx(float(fd), rel=1e-6, abs=1e-5)  # FD round-off ~2e-6


def test_bit_torque_dispatch_jit_vmap():
    """The law is data: one compiled program serves every law (also batched over laws), each
    exactly its own, with its own gradient."""
    omega = jnp.linspace(-1.0, 1.0, 11)
    kw = dict(speed_width=W, decay_speed=DECAY)
    f = jax.jit(lambda law, w, t: bit_torque(law, w, t, RATIO, LAM, **kw))
    refs = {"coulomb": coulomb(omega), "stribeck": stribeck(omega), "none": 0 * omega}
    for model, ref in refs.items():
        law = jnp.asarray(BIT_MODELS.index(model))
        tol = dict(rtol=1e-14, atol=1e-9)  # round-off of a ~2 kN m torque where it crosses 0
        np.testing.assert_allclose(f(law, omega, T_STT), ref, **tol)
        np.testing.assert_allclose(jax.vmap(f, in_axes=(None, 0, None))(law, omega, T_STT), ref, **tol)
        # A batch of designs: vmap over the static torque.
        batch = jax.vmap(f, in_axes=(None, None, 0))(law, omega, jnp.array([T_STT, 2 * T_STT]))
        np.testing.assert_allclose(batch, jnp.stack([ref, 2 * ref]), **tol)
        g = jax.grad(lambda w, law=law: f(law, w, T_STT))(0.3)
        g_ref = {"coulomb": jax.grad(coulomb)(0.3), "stribeck": jax.grad(stribeck)(0.3), "none": 0.0}[model]
        assert float(g) == pytest.approx(float(g_ref), rel=1e-14, abs=0.0)
    assert f._cache_size() == 1  # one program for the three laws
    by_law = jax.vmap(f, in_axes=(0, None, None))(jnp.arange(3), omega, T_STT)
    np.testing.assert_allclose(by_law, jnp.stack([refs[m] for m in BIT_MODELS]), **tol)
    np.testing.assert_allclose(jax.jit(jax.vmap(damper))(omega), damper(omega), rtol=1e-14)
    with pytest.raises(CaseError, match="bit.model"):
        dj.load_case("da", ["bit.model='viscous'"])
