"""The NumPy port of the vector field (benchmarks/numpy_model.py) equals the JAX one."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import jax
import numpy as np
import pytest
from jax.flatten_util import ravel_pytree

import drilljax
from drilljax.simulation.dynamics import build_vector_field
from drilljax.simulation.simulate import flat_term
from drilljax.simulation.starts import initial_state

_PATH = Path(__file__).resolve().parents[1] / "benchmarks" / "numpy_model.py"
_spec = importlib.util.spec_from_file_location("numpy_model", _PATH)
numpy_model = sys.modules.setdefault("numpy_model", importlib.util.module_from_spec(_spec))
_spec.loader.exec_module(numpy_model)

# Impactor penetration beyond the clearance: far out, in the smoothing zone, just in, deep in.
PENETRATIONS = (-2e-3, -5e-7, 0.0, 1e-6, 2e-5, 1e-4)


def random_state(vf, rng, *, bit_speed=None, penetrations=PENETRATIONS):
    """A flat state with the string deflected, impactors at given penetrations from their stations
    (random directions), random relative velocities and spins, and (optionally) a set bit speed."""
    y0, unravel = ravel_pytree(initial_state(vf, "rest"))
    nl, nt, ni = vf.n_lat, vf.n_tor, vf.n_imp
    m = vf.model
    T = np.asarray(m.tor_rows)
    q = np.concatenate([0.05 * rng.standard_normal(2 * nl), 0.5 * rng.standard_normal(nt)])
    qd = np.concatenate([0.5 * rng.standard_normal(2 * nl), 2.0 * rng.standard_normal(nt)])
    if bit_speed is not None:  # shift the torsional rates so that spin + T[bit] @ qd_t = bit_speed
        tb = T[vf.bit_row]
        qd[2 * nl:] += (bit_speed - float(vf.spin) - tb @ qd[2 * nl:]) * tb / (tb @ tb)
    S = np.asarray(m.station_lat)[:ni]
    st_pos = np.stack([S @ q[:nl], S @ q[nl:2 * nl]], -1)
    st_vel = np.stack([S @ qd[:nl], S @ qd[nl:2 * nl]], -1)
    ang = rng.uniform(0, 2 * np.pi, ni)
    radius = np.asarray(vf.clearance) + np.resize(np.asarray(penetrations), ni)
    imp_pos = st_pos + radius[:, None] * np.stack([np.cos(ang), np.sin(ang)], -1)
    imp_vel = st_vel + 0.3 * rng.standard_normal((ni, 2))
    imp_spin = float(vf.spin) * (1.0 + 0.5 * rng.standard_normal(ni))
    rest = np.array([float(vf.spin) * rng.uniform(-0.5, 1.5), 123.0])
    y = np.concatenate([q, qd, imp_pos.ravel(), imp_vel.ravel(), imp_spin, rest])
    assert y.shape == y0.shape
    return y, unravel


# spin-up: the random times (0-10 s) fall in the ramp (to 5 s) and after it
@pytest.fixture(scope="module", params=[(), ("bit.model='stribeck'",), ("torsional_damper.enabled=false",),
                                        ("impactors.damping_along='normal'",), ("operation.spin_up=5.0",)],
                ids=["coulomb", "stribeck", "no-damper", "normal-damping", "spin-up"])
def fields(request):
    vf = build_vector_field(drilljax.load_case("da", list(request.param)))
    term, _, _ = flat_term(vf, initial_state(vf, "rest"))  # the right-hand side `simulate` integrates
    jax_rhs = jax.jit(lambda t, y: term.vector_field(t, y, None))
    return vf, jax_rhs, numpy_model.NumpyVectorField.from_vector_field(vf)


def _blocks(vf):
    n, ni = 2 * vf.n_lat + vf.n_tor, vf.n_imp
    edges = np.cumsum([0, n, vf.n_lat, vf.n_lat, vf.n_tor, 2 * ni, 2 * ni, ni, 1, 1])
    names = ["dq", "acc_v", "acc_w", "acc_t", "imp_vel", "imp_acc", "imp_spin_acc", "damper_acc", "dissipation"]
    return dict(zip(names, zip(edges[:-1], edges[1:], strict=True), strict=True))


@pytest.mark.parametrize("seed, bit_speed", list(enumerate([None, 0.0, 3e-3, -2e-2, 0.4])))
def test_numpy_rhs_matches_jax(fields, seed, bit_speed):
    """Random states, the bit free (None) or held at a speed near or at zero (stick) or sliding."""
    vf, jax_rhs, np_rhs = fields
    rng = np.random.default_rng(seed)
    for trial in range(3):
        y, _ = random_state(vf, rng, bit_speed=bit_speed)
        t = float(rng.uniform(0.0, 10.0))
        want = np.asarray(jax_rhs(t, y))
        got = np_rhs(t, y)
        assert got.shape == want.shape
        for name, (a, b) in _blocks(vf).items():
            w, g = want[a:b], got[a:b]
            scale = np.max(np.abs(w)) if b > a else 0.0
            err = np.max(np.abs(g - w)) if b > a else 0.0
            assert err <= 1e-10 * scale + 1e-300, f"{name} (trial {trial}): max err {err:.3e}, scale {scale:.3e}"


def test_contact_states_are_exercised(fields):
    """The random states really put some impactors in contact and leave others free."""
    vf, _, np_rhs = fields
    y, _ = random_state(vf, np.random.default_rng(0))
    acc = np_rhs(0.0, y)[_blocks(vf)["imp_acc"][0]:_blocks(vf)["imp_acc"][1]].reshape(-1, 2)
    force = np.linalg.norm(acc, axis=-1) * np.asarray(vf.imp_mass)
    assert np.sum(force > 1e3) >= 2 and np.sum(force > 10.0) >= 4 and np.sum(force < 1e-6) >= 1


def test_initial_state_layout(fields):
    """At the initial state (t = 0, from rest) both sides agree too, and the layout sizes match."""
    vf, jax_rhs, np_rhs = fields
    y0, _ = ravel_pytree(initial_state(vf, "rest"))
    assert np_rhs.size == y0.shape[0]
    want = np.asarray(jax_rhs(0.0, np.asarray(y0)))
    np.testing.assert_allclose(np_rhs(0.0, np.asarray(y0)), want, rtol=1e-12, atol=1e-12 * np.max(np.abs(want)))
