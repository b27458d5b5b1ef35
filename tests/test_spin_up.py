"""The top drive's spin-up (`operation.spin_up`): its profile, the string's inertial wind-up, and
the cases it is refused for."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import drilljax
from drilljax.errors import CaseError
from drilljax.simulation.dynamics import build_vector_field, spun_up
from drilljax.simulation.metrics import RPM
from drilljax.simulation.simulate import check, simulate
from drilljax.simulation.starts import initial_state

QUIET = ["impactors.enabled=false", "torsional_damper.enabled=false", "bit.model='none'",
         "unbalance.eccentricity=0.0", "simulation.lateral_modes=4"]


def test_top_drive_profile():
    """Speed from 0 to the spin over the spin-up with zero acceleration at both ends; the angle is
    the speed's integral and the acceleration its derivative; without a spin-up, spin x t."""
    vf = build_vector_field(drilljax.load_case("da", ["operation.spin_up=4.0"]))
    spin = float(vf.spin)
    ts = np.linspace(0.0, 6.0, 6001)
    angle, speed, accel = (np.asarray(a) for a in jax.vmap(vf.top_drive)(jnp.asarray(ts)))
    assert speed[0] == 0.0 and accel[0] == 0.0 and angle[0] == 0.0
    assert speed[ts >= 4.0] == pytest.approx(spin, rel=1e-12) and np.all(accel[ts >= 4.0] == 0.0)
    assert speed[2000] == pytest.approx(0.5 * spin) and accel[2000] == pytest.approx(1.5 * spin / 4.0)
    integral = np.concatenate([[0.0], np.cumsum(0.5 * (speed[1:] + speed[:-1]) * np.diff(ts))])
    np.testing.assert_allclose(angle, integral, atol=1e-6)
    np.testing.assert_allclose(jax.vmap(jax.grad(lambda t: vf.top_drive(t)[1]))(jnp.asarray(ts[1:-1:7])),
                               accel[1:-1:7], atol=1e-9)
    assert angle[-1] == pytest.approx(spin * (6.0 - 2.0))  # it lost half the spin-up against spin x t
    steady = spun_up(vf)
    for t in (0.0, 1.3, 5.0):
        a, w, acc = steady.top_drive(t)
        assert (float(a), float(w), float(acc)) == (spin * t, spin, 0.0)


def test_rest_start_under_a_spin_up_is_at_rest():
    """With a spin-up the top drive starts at rest too: no twist rate anywhere."""
    vf = build_vector_field(drilljax.load_case("da", ["operation.spin_up=2.0"]))
    y = initial_state(vf, "rest")
    assert float(jnp.max(jnp.abs(y.qd))) == 0.0 and float(y.damper_speed) == 0.0
    assert float(vf.forces(0.0, y).bit_speed) == 0.0


def _windup_per_acceleration(case) -> float:
    """Quasi-static twist of the bit against the top per unit angular acceleration of the top
    drive (rad per rad/s^2, negative: the bit lags): the torque at depth x is the polar inertia below
    it times the acceleration, ``a int_x^L rho J ds``, and the twist ``-int_0^L T / (G J) dx``."""
    out, below = 0.0, 0.0  # from the bit up: `below` is the polar inertia under the current section
    for s in reversed(case.sections):
        J = np.pi / 32.0 * (float(s.outer_diameter) ** 4 - float(s.inner_diameter) ** 4)
        G = float(s.youngs_modulus) / (2.0 * (1.0 + float(s.poisson_ratio)))
        m, ell = float(s.density) * J, float(s.length)
        out -= (below * ell + 0.5 * m * ell**2) / (G * J)
        below += m * ell
    return out


def test_slow_spin_up_winds_the_string_by_its_own_inertia():
    """Spun up over 20 s (about 100 of `da`'s first torsional periods), the string lags the top drive by
    its own inertia: halfway, where the acceleration is 1.5 spin / T, the bit's twist is the
    quasi-static closed form (measured: -0.000822 against -0.000824 rad, 0.3 % apart; the free swing the ramp starts is
    4 / (T omega_1) = 0.65 % of it, and nothing damps the torsion in `da`). The bit then turns with the
    top drive."""
    T = 20.0
    case = drilljax.load_case("da", QUIET + [f"operation.spin_up={T}", "simulation.duration=10.0",
                                             "simulation.window=1.0", "simulation.save_rate=100.0"])
    vf = build_vector_field(case)
    res = check(simulate(case))
    twist = float(vf.points.row("bit_twist") @ res.final.q)
    expected = _windup_per_acceleration(case) * 1.5 * float(case.spin) / T
    assert expected < 0
    assert twist == pytest.approx(expected, rel=0.01)
    w = np.asarray(res.outputs["bit_speed"])
    assert w[-1] == pytest.approx(0.5 * float(case.spin), rel=0.01)  # the top drive's speed halfway


def test_long_string_spin_up_swing_grows_with_wob():
    """The 1.2 km string on a Coulomb bit spun up over 10 s from rest: the bit sticks until the
    string is wound to the static torque, later the larger the WOB, and then swings about the
    top-drive speed by more the larger the static torque it broke free from (the paper's "the speed
    oscillation will increase as WOB increases"). Measured over 18-20 s, without dampers: 32.8-35.2 rpm
    at 1 kN, 11.5-56.0 rpm at 30 kN."""
    swing, free = {}, {}
    for wob in (1000.0, 30000.0):
        case = drilljax.load_case("da-long", QUIET[:2] + ["simulation.lateral_modes=4", "operation.spin_up=10.0",
                                                          f"operation.wob={wob}", "simulation.duration=20.0",
                                                          "simulation.save_rate=100.0"])
        res = check(simulate(case))
        ts, w = np.asarray(res.ts), np.asarray(res.outputs["bit_speed"]) / RPM
        assert (w > 1.0).any()
        free[wob] = ts[np.argmax(w > 1.0)]
        late = w[ts >= 18.0]
        swing[wob] = late.max() - late.min()
    assert free[1000.0] < free[30000.0]  # measured 1.55 against 4.14 s
    assert swing[30000.0] > 5.0 * swing[1000.0]  # measured 2.5 and 44.4 rpm


@pytest.mark.parametrize("start", ["rotating", "straight", "riding"])
def test_spin_up_needs_the_rest_start(start):
    with pytest.raises(CaseError, match=r"operation\.spin_up: .*simulation\.start"):
        drilljax.load_case("da", ["operation.spin_up=2.0", f"simulation.start='{start}'"])


def test_negative_spin_up_is_refused():
    with pytest.raises(CaseError, match=r"operation\.spin_up"):
        drilljax.load_case("da", ["operation.spin_up=-1.0"])


def test_fixed_point_ignores_the_spin_up():
    """Steady states are of rotation at full speed: the spin-up does not change them."""
    from drilljax.analysis.steady import steady_metrics

    sets = ["simulation.lateral_modes=8", "impactors.clearance=0.003"]
    a = jax.jit(steady_metrics)(drilljax.load_case("da", sets))
    b = jax.jit(steady_metrics)(drilljax.load_case("da", sets + ["operation.spin_up=3.0"]))
    assert bool(a["ok"]) and float(b["amplitude_D"]) == pytest.approx(float(a["amplitude_D"]), rel=1e-10)


def test_spin_up_is_fixed_when_the_case_is_built():
    """Like `operation.condition` it shapes the program (a run without one compiles to the code it
    had before the spin-up existed), so `replace` refuses it with a message that says where to set it."""
    case = drilljax.load_case("da", ["operation.spin_up=2.0"])
    with pytest.raises(ValueError, match=r"operation\.spin_up: fixed when the case is built"):
        drilljax.replace(case, "operation.spin_up", 1.0)


def test_gradient_through_the_spin_up():
    """The bit speed during a spin-up is differentiable in the case's float leaves, here the
    top-drive speed the ramp leads to: jax.grad matches central differences."""
    case = drilljax.load_case("da", QUIET + ["operation.spin_up=1.0", "simulation.duration=0.5",
                                             "simulation.window=0.1", "simulation.save_rate=200.0"])

    def bit_speed_at_end(rpm):
        return simulate(drilljax.replace(case, "operation.rpm", rpm), window_only=True).outputs["bit_speed"][-1]

    f = jax.jit(bit_speed_at_end)
    batch = jax.jit(jax.vmap(bit_speed_at_end))(jnp.array([91.0, 60.0]))
    np.testing.assert_allclose(batch, [f(91.0), f(60.0)], rtol=1e-9)
    g = float(jax.jit(jax.grad(bit_speed_at_end))(91.0))
    h = 1e-3
    fd = (float(f(91.0 + h)) - float(f(91.0 - h))) / (2 * h)
    # measured 0.05165 rad/s per rpm, 3.4e-7 (relative) from the difference (2.1e-7 and 6.0e-7 at h = 2e-3
    # and 5e-4: the adaptive steps' noise in the quotient); the top drive, halfway: 0.5 x 2 pi / 60 = 0.0524
    assert g > 0 and g == pytest.approx(fd, rel=1e-6)


def test_a_run_continued_at_its_end_time_does_not_replay_the_spin_up():
    """``simulate(case, y0=result.final, t0=result.ts[-1])`` carries the clock on: halfway through a
    spin-up, two halves end where one whole run does. Restarted at t = 0 the top drive would
    drop back to rest under a turning string."""
    case = drilljax.load_case("da", QUIET + ["operation.spin_up=1.0", "simulation.duration=0.6",
                                             "simulation.window=0.1", "simulation.save_rate=100.0"])
    whole = check(simulate(case))
    first = check(simulate(case, 0.3))
    second = check(simulate(case, 0.3, y0=first.final, t0=float(first.ts[-1])))
    assert float(second.ts[0]) == pytest.approx(0.3) and float(second.ts[-1]) == pytest.approx(0.6)
    w_whole, w_second = float(whole.outputs["bit_speed"][-1]), float(second.outputs["bit_speed"][-1])
    assert w_second == pytest.approx(w_whole, rel=2e-10)  # measured 6.4e-11 apart
    replayed = check(simulate(case, 0.3, y0=first.final))
    assert abs(float(replayed.outputs["bit_speed"][-1]) - w_whole) > 0.1 * abs(w_whole)
