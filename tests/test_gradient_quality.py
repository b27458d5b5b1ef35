"""Are drilljax's design gradients useful? Checked against brute-force ensemble response curves.

For the `da` whirl objective (RMS radius at D over the final window, from random impactor
starts) the true slope at a point is estimated by brute force: central differences of the
ensemble mean over 48 common random starts (paired, so the standard error is that of the
paired differences). The production gradient (`drilljax.design_gradient`, which picks the
fixed point's implicit gradient where the fixed point is stable and the stochastic estimator
otherwise) is then computed with several fresh seeds at every point where the slope is
resolved (at least 3 standard errors from zero), and must

- have the slope's sign for every seed,
- have a median (over seeds) within 25 % of the slope,
- be honest: its error against the slope within 3 combined standard errors.

Slow (about an hour of CPU): `pytest -m slow tests/test_gradient_quality.py -s` prints the table.
"""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import drilljax as dj
from drilljax.design.gradient import choose_method, design_gradient
from drilljax.design.objectives import objective, run
from drilljax.design.space import DesignSpace
from drilljax.simulation.starts import ensemble_keys

pytestmark = pytest.mark.slow

SETTINGS = ["simulation.start='rotating'", "simulation.duration=2.5", "simulation.window=1.0",
            "simulation.lateral_modes=12", "simulation.torsional_modes=4"]
EVEN = jnp.full(9, 31.8)
MODE = jnp.array([15.9, 15.9, 31.8, 47.7, 63.6, 47.7, 31.8, 15.9, 15.9])
N_STARTS, SEEDS = 48, (11, 12, 13)
OBJ = objective("whirl_rms", "D")


def _study(case_fn, points, step, sigma):
    """Rows (point, slope, slope stderr, [estimates], [stderrs], methods)."""
    keys = ensemble_keys(1000, N_STARTS)

    @jax.jit
    def ensemble(p):
        def one(k):
            case = case_fn({"x": p})
            r = run(case, k)
            return OBJ(case, r)

        return jax.vmap(one)(keys)

    rows = []
    for x in points:
        d = (np.asarray(ensemble(x + step)) - np.asarray(ensemble(x - step))) / (2 * step)
        slope, se = d.mean(), d.std(ddof=1) / np.sqrt(len(d))
        ests = [design_gradient(case_fn, {"x": jnp.asarray(x)}, OBJ, jax.random.PRNGKey(s), sigma=sigma,
                                pairs=16, max_pairs=64) for s in SEEDS]
        rows.append((x, slope, se, [float(e.grad["x"]) for e in ests], [float(e.stderr["x"]) for e in ests],
                     {e.method for e in ests}, all(not e.flagged for e in ests)))
        print(f"x={x:.3f} slope {slope:.4g} +/- {se:.2g} | estimates "
              + ", ".join(f"{g:.4g}+/-{s:.2g}" for g, s in zip(rows[-1][3], rows[-1][4], strict=True))
              + f" | {rows[-1][5]}", flush=True)
    return rows


def _check(rows):
    resolved = [r for r in rows if abs(r[1]) >= 3 * r[2]]
    assert len(resolved) >= 5, f"only {len(resolved)} points with a resolved slope"
    for x, slope, se, g, s, _, unflagged in resolved:
        g, s = np.asarray(g), np.asarray(s)
        assert unflagged
        assert np.all(np.sign(g) == np.sign(slope)), (x, slope, g)
        assert abs(np.median(g) / slope - 1) <= 0.25, (x, slope, g)
        assert np.all(np.abs(g - slope) <= 3 * np.sqrt(s**2 + se**2)), (x, slope, se, g, s)


def test_clearance_gradient_against_brute_force():
    base = dj.load_case("da", SETTINGS)
    space = DesignSpace(free=("clearance",), bounds=(("clearance", 0.002, 0.035),))

    def case_fn(p):
        return space.apply_unconstrained(base, {"clearance": p["x"]})

    # clearance 5-17 mm in the unconstrained (logit) coordinate the optimiser sees; above ~20 mm
    # the chaotic spread of the ensemble leaves the slope barely resolved with 48 starts
    points = [float(space.to_unconstrained(dj.design.Design.of(dj.replace(base, "impactors.clearance", c)))
                    ["clearance"]) for c in (0.005, 0.007, 0.009, 0.011, 0.013, 0.015, 0.017)]
    assert choose_method(case_fn({"x": jnp.asarray(points[1])}), OBJ) == "spsa"  # 9 mm: unstable fixed point
    _check(_study(case_fn, points, step=0.12, sigma=0.12))


def test_mass_fraction_gradient_against_brute_force():
    """Mass parameter: the fraction ``phi`` of the way from the even 9 x 31.8 kg to the paper's
    mode-oriented distribution (same 286.2 kg total)."""
    base = dj.load_case("da", SETTINGS)

    def case_fn(p):
        import equinox as eqx

        return eqx.tree_at(lambda c: c.impactors.masses, base, (1 - p["x"]) * EVEN + p["x"] * MODE)

    _check(_study(case_fn, [0.1, 0.25, 0.4, 0.55, 0.7, 0.85], step=0.08, sigma=0.08))
