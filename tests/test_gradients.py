"""Gradient estimators: SPSA with common random numbers (honest standard errors, noise
cancellation, stopping, failed runs) and plain AD with its tangent-growth guard."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import drilljax
from drilljax.design import objectives
from drilljax.design.space import Design, DesignSpace
from drilljax.design.spsa import _batch_fn, ad_gradient, central_differences, objective_fn, spsa
from drilljax.simulation.starts import ensemble_keys

# --- analytic functions ----------------------------------------------------------------------------

A = jnp.array([[2.0, 0.3, 0.0, 0.1], [0.3, 1.0, -0.2, 0.0], [0.0, -0.2, 0.5, 0.0], [0.1, 0.0, 0.0, 1.5]])
B = jnp.array([0.5, -1.0, 0.3, 0.0])
Z0 = {"z": jnp.array([0.3, -0.2, 0.1, 0.0])}
TRUE = np.asarray(A @ Z0["z"] + B)  # gradient of the mean of every function below


def quadratic(z):
    return 0.5 * z @ A @ z + B @ z


def noisy(p, k):
    """A quadratic plus noise common to both runs of a pair (3 xi) and a start-dependent slope
    (the part of the noise the pair does not cancel); the mean over starts is `quadratic`."""
    z = p["z"]
    k1, k2 = jax.random.split(k)
    return quadratic(z) + 3.0 * jax.random.normal(k1) + 0.3 * jax.random.normal(k2) * (z[0] - z[1]), True


def common_noise_only(p, k):
    return quadratic(p["z"]) + 3.0 * jax.random.normal(k), True


def f64(x):
    return np.asarray(x, dtype=float)


def test_spsa_standard_error_is_honest():
    """Over 40 seeds the true error is within 3 reported standard errors for (nearly) every
    component, and within 1 for about two thirds: the standard error is neither too small
    nor too large."""
    ratios = []
    for seed in range(40):
        e = spsa(noisy, Z0, jax.random.PRNGKey(seed), sigma=0.2, max_pairs=128)
        assert e.ok and not e.flagged and e.converged
        ratios.append(np.abs(f64(e.grad["z"]) - TRUE) / f64(e.stderr["z"]))
    r = np.concatenate(ratios)
    assert np.mean(r <= 3) >= 0.97
    assert 0.5 <= np.mean(r <= 1) <= 0.85


def test_common_random_numbers_cancel_common_noise():
    """The same start in both runs of a pair cancels the noise they share: at equal pairs the
    standard error is several times smaller than with independent starts, and the estimate is
    as accurate as the perturbation cross terms allow."""
    kw = dict(sigma=0.2, pairs=64, max_pairs=64)
    crn = spsa(common_noise_only, Z0, jax.random.PRNGKey(0), **kw)
    ind = spsa(common_noise_only, Z0, jax.random.PRNGKey(0), crn=False, **kw)
    s_crn, s_ind = f64(crn.stderr["z"]), f64(ind.stderr["z"])
    assert np.all(s_ind > 5 * s_crn)
    assert np.all(np.abs(f64(crn.grad["z"]) - TRUE) <= 3 * s_crn)
    # one parameter: the pair difference of a quadratic is exact, the noise cancels to round-off
    one = spsa(lambda p, k: (p ** 2 + 3.0 * jax.random.normal(k), True), jnp.array(0.7), jax.random.PRNGKey(1),
               sigma=0.1, pairs=8, max_pairs=8)
    assert float(one.grad) == pytest.approx(1.4, rel=1e-9)
    assert float(one.stderr) < 1e-9


def test_stopping_rule():
    key = jax.random.PRNGKey(3)
    # exact (noise-free) linear function of one parameter: the first check stops it
    lin = spsa(lambda p, k: (2.0 * p["a"] + 1.0, True), {"a": 0.0}, key, sigma=0.1)
    assert lin.converged and lin.pairs == 16 and lin.runs == 32
    assert float(lin.grad["a"]) == pytest.approx(2.0) and float(lin.stderr["a"]) < 1e-12
    # noisy: more pairs until the rule holds (here ||stderr|| <= rel_tol ||g||)
    e = spsa(noisy, Z0, key, sigma=0.2, rel_tol=0.1, max_pairs=4096, batch=64, rule="norm")
    assert e.converged and e.pairs > 16 and e.relative_stderr <= 0.1
    assert e.runs == 2 * e.pairs and e.pairs % 64 == 0
    # the default (projection) rule needs ~2 / rel_tol^2 pairs whatever the number of parameters;
    # the norm rule ~d / rel_tol^2
    w = jnp.linspace(1.0, 2.0, 16)
    lin16 = lambda p, k: (p @ w, True)  # noqa: E731
    proj = spsa(lin16, jnp.zeros(16), key, sigma=0.2)
    norm16 = spsa(lin16, jnp.zeros(16), key, sigma=0.2, rule="norm", max_pairs=1024)
    assert proj.converged and proj.pairs <= 64
    assert norm16.converged and norm16.pairs >= 192
    # a zero slope never resolves: max_pairs, not converged, but honest and not flagged; the
    # projection rule does not stop on pure noise in many parameters either
    flat = spsa(lambda p, k: (0.3 * jax.random.normal(k) * p, True), jnp.array(0.5), key, sigma=0.2, max_pairs=64)
    assert not flat.converged and not flat.flagged and flat.pairs == 64
    assert abs(float(flat.grad)) <= 3 * float(flat.stderr)
    pure = spsa(lambda p, k: (0.3 * jax.random.normal(k) * jnp.sum(p), True), jnp.zeros(16), key, sigma=0.2,
                max_pairs=128)
    assert not pure.converged and pure.pairs == 128

    # one ~zero component: the vector rules stop, the component rule runs to max_pairs
    def half(p, k):
        return 3.0 * p[0] + 0.3 * jax.random.normal(k) * p[1], True

    for rule in ("projection", "norm"):
        e = spsa(half, jnp.zeros(2), key, sigma=0.2, max_pairs=256, rule=rule)
        assert e.converged and e.pairs < 256, rule
    comp = spsa(half, jnp.zeros(2), key, sigma=0.2, max_pairs=256, rule="component")
    assert not comp.converged and comp.pairs == 256


def test_failed_runs_are_dropped_and_flagged():
    def sometimes(p, k):
        fail = jax.random.normal(jax.random.fold_in(k, 7)) > 1.0  # ~16 % of starts
        v, _ = noisy(p, k)
        return jnp.where(fail, jnp.nan, v), ~fail

    e = spsa(sometimes, Z0, jax.random.PRNGKey(0), sigma=0.2, max_pairs=128, max_failed=0.5)
    assert not e.ok and not e.flagged and np.all(np.isfinite(f64(e.grad["z"])))
    assert np.all(np.abs(f64(e.grad["z"]) - TRUE) <= 4 * f64(e.stderr["z"]))
    assert e.runs > 2 * e.pairs  # the failed pairs cost runs but are not in the estimate
    strict = spsa(sometimes, Z0, jax.random.PRNGKey(0), sigma=0.2, max_pairs=128)
    assert strict.flagged and "failed" in strict.reason
    never = spsa(lambda p, k: (jnp.nan, False), Z0, jax.random.PRNGKey(0), sigma=0.2)
    assert never.flagged and never.pairs == 0 and never.runs == 32  # stops after the first round


def test_fixed_keys_center_value_and_one_compilation():
    keys = ensemble_keys(5, 24)
    a = spsa(noisy, Z0, jax.random.PRNGKey(0), sigma=0.2, keys=keys, rel_tol=1e-3)
    b = spsa(noisy, Z0, jax.random.PRNGKey(0), sigma=0.2, keys=keys, rel_tol=1e-3)
    assert a.pairs == 24 and a.runs == 64  # capped at len(keys); the last batch of 16 is padded
    np.testing.assert_array_equal(f64(a.grad["z"]), f64(b.grad["z"]))
    # value: the pair midpoints are biased by sigma^2 tr(A) / 2, the centre runs are not
    sig = 0.5
    quiet = lambda p, k: (quadratic(p["z"]) + 0.01 * jax.random.normal(k), True)  # noqa: E731
    mid = spsa(quiet, Z0, jax.random.PRNGKey(1), sigma=sig, pairs=64, max_pairs=64)
    cen = spsa(quiet, Z0, jax.random.PRNGKey(1), sigma=sig, pairs=64, max_pairs=64, center=True)
    q0 = float(quadratic(Z0["z"]))
    assert float(mid.value) == pytest.approx(q0 + sig**2 * float(jnp.trace(A)) / 2, abs=0.01)
    assert float(cen.value) == pytest.approx(q0, abs=0.01) and cen.runs == 3 * 64
    # one compilation of the batch for a function and batch size, whatever the rounds and calls
    def fresh(p, k):
        return noisy(p, k)

    for seed in range(3):
        e = spsa(fresh, Z0, jax.random.PRNGKey(seed), sigma=0.2, rel_tol=0.05, max_pairs=64)
        assert e.runs == 128  # four rounds
    assert _batch_fn(fresh, False)._cache_size() == 1


def test_central_differences_with_common_random_numbers():
    cd = central_differences(noisy, Z0, ensemble_keys(0, 32), step=0.1)
    assert cd.runs == 2 * 4 * 32 and not cd.flagged
    err = np.abs(f64(cd.grad["z"]) - TRUE)
    assert np.all(err[:2] <= 3 * f64(cd.stderr["z"])[:2])  # the start-dependent slope: within its errors
    assert err[2] < 1e-9 and err[3] < 1e-9  # components without a start-dependent slope are exact


def test_bad_arguments():
    with pytest.raises(ValueError, match="sigma"):
        spsa(noisy, Z0, jax.random.PRNGKey(0), sigma=0.0)
    with pytest.raises(ValueError, match="rule"):
        spsa(noisy, Z0, jax.random.PRNGKey(0), sigma=0.1, rule="max")
    with pytest.raises(ValueError, match="pairs"):
        spsa(noisy, Z0, jax.random.PRNGKey(0), sigma=0.1, pairs=32, max_pairs=16)


# --- the simulator ---------------------------------------------------------------------------------

SMALL = ["simulation.lateral_modes=8", "simulation.torsional_modes=2"]  # keeps the collar's whirl mode


def test_spsa_agrees_with_central_differences_on_a_simulation():
    """da from rest (spud-in: impacts and a stick-slip transient) for 0.5 s; the stick-slip
    severity against the torsional damper's inertia and damping. SPSA (32 pairs on 32 fixed
    starts) against brute-force central differences of the 32-start mean, same starts."""
    case = drilljax.load_case("da", SMALL + ["simulation.duration=0.5", "simulation.window=0.25"])
    space = DesignSpace(free=("damper_inertia", "damper_damping"))
    z = space.to_unconstrained(Design.of(case))
    f = objective_fn(case, space, objectives.objective("stick_slip"))
    keys = ensemble_keys(0, 32)
    fd = central_differences(f, z, keys, step=0.05, batch=16)
    e = spsa(f, z, jax.random.PRNGKey(0), sigma=0.3, keys=keys, pairs=32, batch=16)  # the same compiled batch
    assert e.ok and not e.flagged and fd.ok and e.pairs == 32 and e.runs == 64
    assert _batch_fn(f, False)._cache_size() == 1
    for name in space.free:
        g, s = float(e.grad[name]), float(e.stderr[name])
        g_fd, s_fd = float(fd.grad[name]), float(fd.stderr[name])
        assert abs(g_fd) > 3 * s_fd, name  # both slopes are resolved by the brute force
        assert np.sign(g) == np.sign(g_fd), name
        assert abs(g - g_fd) <= 3 * np.hypot(s, s_fd), name  # consistent within the reported errors
        if s < 0.2 * abs(g):
            assert 0.5 < g / g_fd < 2.0, name


@pytest.mark.slow  # ~40 s; the guard's trip on an impacting transient stays in the fast suite
def test_ad_guard_passes_a_smooth_run_and_matches_finite_differences():
    """No impactors, 0.3 s from rest: the tangent stays small, the guard passes, and the reverse-
    mode gradient of the stick-slip severity matches central differences (of the values the
    same compiled function returns)."""
    case = drilljax.load_case("da", ["simulation.lateral_modes=4", "simulation.torsional_modes=2",
                                     "impactors.enabled=false", "simulation.duration=0.3", "simulation.window=0.15",
                                     "simulation.rtol=1e-9", "simulation.atol=1e-12"])
    space = DesignSpace(free=("damper_inertia", "damper_damping"))
    z = space.to_unconstrained(Design.of(case))
    obj = objectives.objective("stick_slip")
    case_fn = lambda p: space.apply_unconstrained(case, p)  # noqa: E731
    e = ad_gradient(case_fn, obj, z)
    assert e.ok and not e.flagged and e.growth < 1.0, e.reason
    assert e.runs == 2 and e.method == "ad-reverse"
    h = 1e-4
    for name in space.free:
        up, dn = dict(z), dict(z)
        up[name], dn[name] = z[name] + h, z[name] - h
        fd = (float(ad_gradient(case_fn, obj, up).value) - float(ad_gradient(case_fn, obj, dn).value)) / (2 * h)
        assert float(e.grad[name]) == pytest.approx(fd, rel=1e-3), name
        assert float(e.grad[name]) < 0  # more damper inertia or damping, less stick-slip


def test_ad_guard_trips_on_an_impacting_transient():
    """da from rest for 2 s with its impactors (8 lateral modes): the tangent grows by orders
    of magnitude through the impacts and the guard flags the gradient."""
    case = drilljax.load_case("da", SMALL + ["simulation.duration=2.0", "simulation.window=0.5"])
    space = DesignSpace(free=("clearance",))
    z = space.to_unconstrained(Design.of(case))
    e = ad_gradient(lambda p: space.apply_unconstrained(case, p), objectives.objective("whirl_rms", "D"), z,
                    key=jax.random.PRNGKey(0), mode="forward")
    assert e.ok and e.flagged and "tangent growth" in e.reason
    assert e.growth > 1e4 and e.growth_rate > 0


@pytest.mark.slow
def test_ad_guard_trips_on_the_full_da_transient():
    """The full `da` case (32 lateral modes, 9 impactors) for 3 s, reverse mode over the masses
    and the clearance, from two random starts."""
    case = drilljax.load_case("da", ["simulation.duration=3.0", "simulation.window=1.0"])
    space = DesignSpace(free=("masses", "clearance"))
    z = space.to_unconstrained(Design.of(case))
    case_fn = lambda p: space.apply_unconstrained(case, p)  # noqa: E731
    for seed in range(2):
        e = ad_gradient(case_fn, objectives.objective("whirl_rms", "D"), z, key=jax.random.PRNGKey(seed))
        assert e.ok and e.flagged and "tangent growth" in e.reason, (seed, e.growth)


def test_objectives_made_alike_share_their_compiled_functions():
    """An objective is a cache key (`autodiff._ad_fns`, `design_gradient._ensemble_objective`):
    two made alike must compare and hash equal, or every call would trace and compile anew."""
    from drilljax.design import autodiff
    from drilljax.design.gradient import _ensemble_objective

    a, b = objectives.objective("whirl_rms", "D"), objectives.objective("whirl_rms", "D")
    assert a == b and hash(a) == hash(b)
    assert a != objectives.objective("whirl_rms", "B") and a != objectives.objective("whirl_peak", "D")
    assert objectives.objective("stick_slip") == objectives.objective("stick_slip")

    def case_fn(p):
        return p

    assert autodiff._ad_fns(case_fn, a, 0.5, 0.5) is autodiff._ad_fns(case_fn, b, 0.5, 0.5)
    assert _ensemble_objective(case_fn, a, 0.5) is _ensemble_objective(case_fn, b, 0.5)
