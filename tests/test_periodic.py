"""Shooting for a stick-slip limit cycle: convergence, Floquet stability, agreement with a
long transient, and implicit (forward-mode) gradients against central differences."""

import jax
import numpy as np
import pytest

import drilljax as dj
from drilljax.analysis.periodic import bit_speed_range, orbit_gradient, orbit_guess, shoot
from drilljax.simulation.dynamics import build_vector_field
from drilljax.simulation.simulate import simulate

# A Stribeck bit without dampers stick-slips; a small modal model keeps shooting cheap.
STICK_SLIP = ["impactors.enabled=false", "torsional_damper.enabled=false", "bit.model='stribeck'",
              "bit.static_torque=200.0", "simulation.lateral_modes=4", "simulation.torsional_modes=2"]


@pytest.fixture(scope="module")
def cycle():
    case = dj.load_case("da", STICK_SLIP)
    y0, T = orbit_guess(case, 6.0)
    vf = build_vector_field(case)
    orbit = shoot(vf, y0, T)
    return case, vf, orbit


def test_shooting_converges_to_a_stable_stick_slip_cycle(cycle):
    case, vf, orbit = cycle
    assert bool(orbit.converged) and bool(orbit.stable)
    assert 0.05 < float(orbit.period) < 2.0
    assert np.max(np.abs(np.asarray(orbit.multipliers))) < 1.0
    # Genuine stick-slip: the bit nearly stops and overshoots to about twice the top-drive speed.
    assert float(bit_speed_range(vf, orbit.state, orbit.period)) > 1.5


def test_long_transient_reaches_the_cycle(cycle):
    case, vf, orbit = cycle
    long = dj.load_case("da", STICK_SLIP + ["simulation.duration=20.0", "simulation.window=1.0",
                                            "simulation.save_rate=4000.0"])
    r = jax.jit(lambda c: simulate(c, window_only=True))(long)
    w = np.asarray(r.outputs["bit_speed"])
    transient = (w.max() - w.min()) / float(long.spin)
    # measured 2.0267 against the cycle's 2.0214 (+0.26 %), held with a 2x margin
    assert transient == pytest.approx(float(bit_speed_range(vf, orbit.state, orbit.period)), rel=5e-3)
    # and it turns at the cycle's period: the mean spacing of the upward crossings of its mid-range
    # speed over the last second (4 periods), measured 0.203932 against 0.203949 s (-8.2e-5)
    ts, x = np.asarray(r.ts), w - 0.5 * (w.max() + w.min())
    k = np.nonzero((x[:-1] < 0) & (x[1:] >= 0))[0]
    crossings = ts[k] - x[k] * (ts[k + 1] - ts[k]) / (x[k + 1] - x[k])
    assert len(crossings) == 5
    assert np.diff(crossings).mean() == pytest.approx(float(orbit.period), rel=2e-4)


def test_orbit_gradient_matches_central_differences(cycle):
    case, vf, orbit = cycle
    key = "bit.stribeck_lambda"
    value, g, flagged = orbit_gradient(lambda p: dj.replace(case, key, p["x"]), {"x": 0.02}, orbit)
    assert not bool(flagged)

    def at(x):
        c = dj.replace(case, key, x)
        v = build_vector_field(c)
        o = shoot(v, orbit.state, orbit.period)
        assert bool(o.converged)
        return float(bit_speed_range(v, o.state, o.period))

    h = 1e-3
    fd = (at(0.02 + h) - at(0.02 - h)) / (2 * h)
    # measured 6.4e-4 apart, 1.6e-4 at h / 2: the difference quotient's own O(h^2) error
    assert float(g["x"]) == pytest.approx(fd, rel=2e-3)
