"""Steady states: the turning-frame fixed point (synchronous whirl with impactors on the
wall) and the shooting solver for stick-slip limit cycles."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import drilljax as dj
from drilljax.analysis.steady import fixed_point, rotate, steady_metrics
from drilljax.design import objectives
from drilljax.design.space import Design, apply
from drilljax.io.schema import BIT_MODELS
from drilljax.simulation import metrics
from drilljax.simulation.dynamics import build_vector_field
from drilljax.simulation.simulate import simulate
from drilljax.simulation.starts import random_initial_state
from drilljax.studies.paper.runs import EVEN, HALF

RIDING = ["impactors.clearance=0.003"]  # da at 91 rpm: the impactors ride the wall, stably


@pytest.fixture(scope="module")
def riding():
    return dj.load_case("da", RIDING)


@pytest.fixture(scope="module")
def metrics_fn():
    return jax.jit(steady_metrics)


def test_vector_field_is_rotation_equivariant(riding):
    """The premise of the turning frame: f(a / spin, S(a) y) = S(a) f(0, y)."""
    vf = build_vector_field(riding)
    y = random_initial_state(vf, jax.random.PRNGKey(3), "rotating", spread=1.3)  # some impactors in contact
    assert float(jnp.max(vf.forces(0.0, y).contact.normal_force)) > 1.0
    a = 0.7
    lhs = vf(a / vf.spin, rotate(vf, y, a))
    rhs = rotate(vf, vf(0.0, y), a)
    for name in ("q", "qd", "imp_pos", "imp_vel", "imp_spin", "damper_speed"):
        x, z = np.asarray(getattr(lhs, name)), np.asarray(getattr(rhs, name))
        np.testing.assert_allclose(x, z, rtol=1e-10, atol=1e-10 * (1 + np.abs(z).max()))


@pytest.mark.slow  # an 8 s simulation of the full model
def test_stable_fixed_point_is_where_a_long_transient_goes(riding, metrics_fn):
    m = metrics_fn(riding)
    assert bool(m["ok"]) and bool(m["stable"])
    assert float(m["max_real_eig"]) < 0
    assert float(m["contact_force_peak"]) > 10.0  # the impactors press on the wall
    assert float(m["stick_slip_flag"]) == 0.0  # the bit turns steadily with the top drive
    case = dj.load_case("da", RIDING + ["simulation.start='rotating'", "simulation.duration=8.0",
                                        "simulation.window=1.0"])
    r = jax.jit(simulate)(case)
    assert bool(r.ok)
    # a steady sweep stores the transient's metrics (all but `buckled`, which a fixed point reports as `stable`)
    assert set(objectives.metric_arrays(case, r)) - {"buckled"} <= set(m)
    for p in ("D",):
        transient = float(metrics.amplitude(case, r, p))
        assert transient == pytest.approx(float(m[f"amplitude_{p}"]), rel=0.01)
    # At the fixed point every impactor rides its wall. The transient's impactors ride it too,
    # but with small bounces that decay only at max Re = -0.041 /s (a 25 s time constant): after
    # 8 s each is in contact 8-48 % of the final second (measured) and never more than 0.1 mm
    # from its wall (0.02-0.09 mm at most, measured).
    assert float(m["contact_fraction"]) == 1.0
    w = np.asarray(metrics.window_mask(case, r))
    lift = float(case.impactors.clearance) - np.linalg.norm(np.asarray(r.outputs["impactor_rel"])[w], axis=-1)
    assert np.all(lift.max(0) < 1e-4)
    assert np.all(np.asarray(r.outputs["contact"])[w].mean(0) > 0)


def test_unstable_and_unreached_fixed_points_are_flagged(metrics_fn):
    # At 10 mm the wall-riding whirl exists but is unstable (the transient chatters instead).
    m = metrics_fn(dj.load_case("da"))
    assert bool(m["ok"]) and not bool(m["stable"]) and float(m["max_real_eig"]) > 0
    # At 20 mm Newton finds no wall-riding whirl from its start: not converged, not stable.
    m = metrics_fn(dj.load_case("da", ["impactors.clearance=0.02"]))
    assert not bool(m["ok"]) and not bool(m["stable"])


def _central(f, x, h):
    return (float(f(x + h)) - float(f(x - h))) / (2 * h)


@pytest.mark.parametrize("key, x0, h", [("impactors.clearance", 0.003, 2e-5), ("operation.rpm", 91.0, 0.05),
                                        ("unbalance.eccentricity", 0.002, 2e-5)])
def test_implicit_gradient_matches_central_differences(riding, key, x0, h):
    f = jax.jit(lambda x: steady_metrics(dj.replace(riding, key, x))["rms_D"])
    g = float(jax.jit(jax.grad(lambda x: steady_metrics(dj.replace(riding, key, x))["rms_D"]))(x0))
    fd = _central(f, x0, h)
    assert abs(fd) > 0
    assert g == pytest.approx(fd, rel=1e-4)  # measured 5e-7 (clearance), 2e-5 (rpm), 2e-6 (eccentricity)


def test_implicit_gradient_over_impactor_masses(riding):
    base = Design.of(riding)

    def amp(masses):
        d = Design(masses, base.clearance, base.damper_inertia, base.damper_friction, base.damper_damping)
        return steady_metrics(apply(riding, d))["amplitude_D"]

    g = np.asarray(jax.jit(jax.grad(amp))(base.masses))
    f = jax.jit(amp)
    for i in (0, 4, 8):
        e = jnp.zeros(9).at[i].set(0.05)
        fd = (float(f(base.masses + e)) - float(f(base.masses - e))) / 0.1
        assert g[i] == pytest.approx(fd, rel=1e-4)  # measured 2e-8 to 4e-7


def test_steady_metrics_vmap_equals_loop(riding, metrics_fn):
    cl = jnp.array([0.003, 0.004])
    batch = jax.jit(jax.vmap(lambda c: steady_metrics(dj.replace(riding, "impactors.clearance", c))))(cl)
    for i, c in enumerate(cl):
        one = metrics_fn(dj.replace(riding, "impactors.clearance", c))
        assert float(batch["amplitude_D"][i]) == pytest.approx(float(one["amplitude_D"]), rel=1e-9)
        assert bool(batch["stable"][i]) == bool(one["stable"])
    # every impactor rides its wall for good: always in contact, no onsets
    np.testing.assert_array_equal(np.asarray(batch["contact_fraction"]), 1.0)
    np.testing.assert_array_equal(np.asarray(batch["impact_rate"]), 0.0)


def test_fixed_point_without_impactors_is_the_linear_orbit():
    """No impactors: the fixed point is the frequency-domain unbalance response."""
    case = dj.load_case("da", ["impactors.enabled=false"])
    fp = fixed_point(case)
    assert bool(fp.converged) and bool(fp.stable)
    vf = build_vector_field(case)
    from drilljax.simulation.starts import initial_state

    lin = initial_state(vf, "rotating")
    np.testing.assert_allclose(np.asarray(fp.state.q), np.asarray(lin.q), atol=1e-9)


# The paper's ROB amplitudes with impactors (286 kg at 119 rpm: 14 / 8 mm at B / C; 143 kg at
# 117 rpm: 16 / 9 mm) are those of the wall-riding synchronous whirl. Riding impactors roll
# without slip, so the whirl's stability hangs on the smoothed friction law's slope at zero slip,
# which the sliding width sets, against the paper's damping of the impactors' turning line of
# centres. Measured largest real parts (1/s) at sliding widths 10 / 5 / 2 / 1 / 0.5 / 0.2 mm/s:
# 286 kg +0.034 / -0.052 / -0.063 / -0.063 / -0.063 / -0.063, 143 kg +0.107 / +0.067 / -0.029 /
# -0.060 / -0.060 / -0.060: the default width (1 mm/s) is the coarsest at which both have
# converged (to 1e-8 /s from 1 to 0.2 mm/s); at 10 mm/s (the default until this was measured) both
# read unstable, a smoothing artefact. The amplitudes do not depend on the width.
ROB_RIDING = [([EVEN], {"B": 14.0, "C": 8.0}), ([HALF, "operation.rpm=117.0"], {"B": 16.0, "C": 9.0})]


def test_rob_riding_whirl_is_the_papers_whirl(metrics_fn):
    """Both ROB impactor runs of the paper land within 10 % of drilljax's wall-riding fixed
    point (measured +2 / -4.5 % and +1 / -9.5 %), which is stable at the default smoothing."""
    assert float(dj.load_case("rob").smoothing.sliding_speed) == 1e-3  # the default this rests on
    for overrides, paper in ROB_RIDING:
        m = metrics_fn(dj.load_case("rob", overrides))
        assert bool(m["ok"]) and bool(m["stable"]) and float(m["contact_fraction"]) == 1.0, overrides
        for p, mm in paper.items():
            assert 1e3 * float(m[f"amplitude_{p}"]) == pytest.approx(mm, rel=0.10), (overrides, p)


@pytest.mark.parametrize("case, overrides, converged", [
    ("rob", [EVEN], True), ("rob", [HALF, "operation.rpm=117.0"], True),
    ("da", ["impactors.clearance=0.003"], False), ("da", [], False)])
def test_default_sliding_width_settles_the_riding_whirls_stability(metrics_fn, case, overrides, converged):
    """The default sliding width is fine enough for the stability of the wall-riding whirl: at a
    fifth of it every verdict is the same, and the ROB whirls' growth rates agree to 1e-6 /s
    (measured 2e-9). For `da` the rate itself has not converged at 0.2 mm/s (3 mm: -0.071 / -0.084
    /s at 1 / 0.2 mm/s, stable; 10 mm: +0.044 / +0.013 /s, unstable): only its sign is settled,
    which is what a sweep's ``stable`` reports (docs/validation.md)."""
    coarse = metrics_fn(dj.load_case(case, overrides))
    fine = metrics_fn(dj.load_case(case, overrides + ["smoothing.sliding_speed=0.0002"]))
    assert bool(coarse["ok"]) and bool(fine["ok"])
    assert bool(coarse["stable"]) == bool(fine["stable"])
    for p in ("B", "C", "D"):
        if f"amplitude_{p}" in coarse:
            assert float(coarse[f"amplitude_{p}"]) == pytest.approx(float(fine[f"amplitude_{p}"]), rel=1e-9)
    gap = abs(float(coarse["max_real_eig"]) - float(fine["max_real_eig"]))
    if converged:
        assert gap < 1e-6
    else:
        assert gap > 1e-3  # the rate moves: a test that held it would lock in one width's value


def test_rob_riding_whirl_with_normal_contact_damping(metrics_fn):
    """Without the paper's sideways damping the riding whirl is stable too, within 2 % of the
    paper-law fixed point's amplitudes (measured: +1.8 / +1.0 % at B / C), and less damped (largest
    real part -0.029 /s against -0.063 /s at the default width)."""
    normal = metrics_fn(dj.load_case("rob", [EVEN, "impactors.damping_along='normal'"]))
    paper = metrics_fn(dj.load_case("rob", [EVEN]))
    assert bool(normal["ok"]) and float(normal["contact_fraction"]) == 1.0
    assert bool(normal["stable"]) and bool(paper["stable"])
    assert float(paper["max_real_eig"]) < float(normal["max_real_eig"]) < 0
    for p in "BC":
        assert float(normal[f"amplitude_{p}"]) == pytest.approx(float(paper[f"amplitude_{p}"]), rel=0.02), p
        assert float(normal[f"amplitude_{p}"]) != pytest.approx(float(paper[f"amplitude_{p}"]), rel=1e-3), p


def test_riding_start_runs_on_the_riding_whirl(metrics_fn, capsys):
    """``simulation.start = 'riding'`` starts a transient on the wall-riding whirl: from the
    command line a 3 s run of the paper's ROB 286 kg case whirls at the fixed point's amplitudes
    (within 1 %, measured 14.31 against 14.30 mm at B over 2-3 s) with every impactor on its wall."""
    import json

    from drilljax.cli.main import main

    fp = metrics_fn(dj.load_case("rob", [EVEN]))
    assert main(["simulate", "rob", "--set", EVEN, "--set", "simulation.start='riding'", "--duration", "3",
                 "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    for p in "BC":
        assert s["amplitude_mm"][p] == pytest.approx(1e3 * float(fp[f"amplitude_{p}"]), rel=0.01), p
    assert s["contact_fraction"] == 1.0 and s["impacts"] == 0


def bit_slope(vf):
    """``d(torque on bit) / d(bit speed)`` at the top-drive speed, by hand (> 0: a negative
    damping): the Stribeck law's (Eq. 22) or the smoothed Coulomb law's, whose static excess
    ``T_stt - T_sld`` decays as ``exp(-|omega| / coulomb_decay)``; the sign's ``tanh`` is flat
    there (``sech^2`` of hundreds)."""
    W, T0, L, w = (float(x) for x in (vf.spin, vf.bit_static, vf.bit_lambda, vf.angular_width))
    sa = np.sqrt(W**2 + w**2) - w  # the smoothed |omega| and its slope, as in `drilljax.physics.smoothing`
    if vf.bit_law == BIT_MODELS.index("stribeck"):
        return T0 * L * (W / (sa + w)) / (1 + L * sa) ** 2
    assert vf.bit_law == BIT_MODELS.index("coulomb")
    d = float(vf.coulomb_decay)
    return (1 - float(vf.bit_ratio)) * T0 / d * np.exp(-sa / d) * (W / (sa + w))


def torsional_growth_rate(vf):
    """Largest real part of the linearised torsion of steady rotation, built by hand: the
    reduced model's torsional modes, the bit law's slope (`bit_slope`) and the damper (Eq. 23)
    as a body of inertia ``J_A`` coupled to the bit node by ``c_M`` plus its support friction's
    slope at zero slip, ``T_A / width`` (the friction smoothed as ``tanh``)."""
    m = vf.model
    lam, phi = np.asarray(m.lam_tor), np.asarray(m.tor_rows[vf.bit_row])
    slope, w = bit_slope(vf), float(vf.angular_width)
    n = lam.size
    if vf.damper_enabled:
        c, J = float(vf.damper_damping) + float(vf.damper_friction_torque) / w, float(vf.damper_inertia)
    else:
        c, J = 0.0, 1.0
    A = np.zeros((2 * n + 1, 2 * n + 1))  # [modal twist, its rate, damper speed relative to the spin]
    A[:n, n:2 * n] = np.eye(n)
    A[n:2 * n, :n] = -np.diag(lam)
    A[n:2 * n, n:2 * n] = np.outer(phi, phi) * (slope - c)
    A[n:2 * n, -1] = phi * c
    A[-1, n:2 * n], A[-1, -1] = c * phi / J, -c / J
    return float(np.max(np.linalg.eigvals(A).real)), slope


def test_coulomb_steady_rotation_of_the_long_string_is_held_by_the_damper(metrics_fn):
    """The 1.2 km string on a Coulomb bit at 30 kN: the paper's law slides at a constant
    ``T_sld``, so steady rotation has no negative damping, and with nothing else damping the torsion
    only the damper makes it stable. At the default ``coulomb_decay`` (0.1 rad/s) the smoothed law
    is that limit at 34 rpm: with the damper steady rotation decays at -0.00097 /s (a 1000 s time
    constant), the same when the decay is halved, and it matches the torsion linearised by hand;
    without it it is neutral (|Re| ~ 1e-14). A decay of 0.5 rad/s (the default until it was found
    too wide) leaves its tail a negative damping of 0.29 N m s/rad at 34 rpm, more than the nearly
    locked damper takes off: unstable (+0.0028 /s), a smoothing artefact."""
    base = ["impactors.enabled=false", "operation.wob=30000.0", "simulation.lateral_modes=4"]
    rates = {}
    for damper in (True, False):
        for decay in (None, 0.05, 0.5):
            extra = [] if decay is None else [f"smoothing.coulomb_decay={decay}"]
            case = dj.load_case("da-long", [*base, f"torsional_damper.enabled={str(damper).lower()}", *extra])
            s = metrics_fn(case)
            rates[damper, decay] = float(s["max_real_eig"])
            assert float(s["max_real_eig"]) == pytest.approx(torsional_growth_rate(build_vector_field(case))[0],
                                                             rel=1e-6, abs=1e-12)
    assert float(dj.load_case("da-long").smoothing.coulomb_decay) == 0.1  # the default
    assert rates[True, None] < -5e-4 and rates[True, 0.05] == pytest.approx(rates[True, None], rel=1e-3)
    assert abs(rates[False, None]) < 1e-9 and abs(rates[False, 0.05]) < 1e-9
    assert rates[True, 0.5] > 1e-3 and rates[False, 0.5] > rates[True, 0.5]


@pytest.mark.parametrize("damper", [False, True])
def test_stribeck_steady_rotation_grows_at_the_torsional_closed_form(metrics_fn, damper):
    """The 1.2 km string (no torsional mud damping) on a Stribeck bit at 3 kN: steady rotation
    is unstable, and the fixed point's growth rate is that of the torsion linearised by hand,
    with the damper or without it (0.018732 and 0.019857 /s; they agree to 1e-13: without
    impactors nothing lateral acts on the torsion, since the unbalance puts no torque on it).
    Without the damper the rate is the first torsional mode's perturbation formula
    ``slope phi_B^2 / 2`` (to 1.4e-5); the damper takes off only a twentieth of it, since its
    support friction, smoothed, nearly locks it to the collar."""
    case = dj.load_case("da-long", ["bit.model='stribeck'", "impactors.enabled=false", "operation.wob=3000.0",
                                    f"torsional_damper.enabled={str(damper).lower()}",
                                    "simulation.lateral_modes=4"])  # the lateral motion plays no part
    vf = build_vector_field(case)
    s = metrics_fn(case)
    assert bool(s["ok"]) and not bool(s["stable"])
    expected, slope = torsional_growth_rate(vf)
    assert float(s["max_real_eig"]) == pytest.approx(expected, rel=1e-9)
    first_mode = slope * float(vf.model.tor_rows[vf.bit_row][0]) ** 2 / 2
    if damper:
        assert 0.9 * first_mode < expected < 0.97 * first_mode
    else:
        assert expected == pytest.approx(first_mode, rel=1e-4)
