"""jit, vmap and grad through the linear model, against plain loops and finite differences."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from helpers import RPM

import drilljax

OD = "sections.drill_collar.outer_diameter"
WOB = "operation.wob"
DIAMETERS = (0.13, 0.14, 0.15, 0.16)


def spectra(case):
    """The lowest lateral natural frequencies and forward critical speeds (rad/s)."""
    return (drilljax.natural_frequencies(case)["lateral"][:12],
            drilljax.critical_speeds_rad(case)["forward"][:12])


def test_jit_and_vmap_over_cases_match_loop(da):
    """`jax.jit(jax.vmap(...))` over four stacked cases equals a Python loop of the (separately
    compiled) single-case functions, up to round-off of the differently fused programs."""
    cases = [drilljax.load_case("da", [f"{OD}={d}"]) for d in DIAMETERS]
    loop = [tuple(np.asarray(x) for x in spectra(c)) for c in cases]
    stacked = jax.tree.map(lambda *x: jnp.stack(x), *cases)
    assert stacked.collar.outer_diameter.shape == (4,)
    batched = jax.jit(jax.vmap(spectra))(stacked)
    for k in range(2):
        np.testing.assert_allclose(np.asarray(batched[k]), np.stack([r[k] for r in loop]), rtol=1e-8)
    # the diameters really change the answer: a stiffer collar whirls faster
    fwd = np.stack([r[1] for r in loop])
    assert np.all(np.diff(fwd[:, 10]) > 0)


@pytest.fixture(scope="module")
def collar_mode(da):
    """Index of the da collar mode (91 rpm) among the lateral frequencies and forward critical speeds."""
    nf, fw = (np.asarray(x) for x in spectra(da))
    return int(np.argmin(np.abs(nf - 9.6))), int(np.argmin(np.abs(fw / RPM - 91.0)))


def test_grad_of_frequency_and_critical_speed(da, collar_mode):
    i_nf, i_cs = collar_mode

    def f(p):
        case = drilljax.replace(drilljax.replace(da, OD, p[0]), WOB, p[1])
        nf, fw = spectra(case)
        return jnp.stack([nf[i_nf], fw[i_cs]])

    p0 = jnp.array([0.15, 20600.0])
    jac = np.asarray(jax.jit(jax.jacrev(f))(p0))
    steps = (1e-5, 10.0)
    for j, h in enumerate(steps):
        dp = jnp.zeros(2).at[j].set(h)
        fd = (np.asarray(f(p0 + dp)) - np.asarray(f(p0 - dp))) / (2 * h)
        np.testing.assert_allclose(jac[:, j], fd, rtol=1e-5)
    # signs: a thicker collar raises both; more WOB compresses the collar and lowers both
    assert np.all(jac[:, 0] > 0) and np.all(jac[:, 1] < 0)


def test_grad_of_complex_eigenvalue_wrt_cross_coupling():
    case = drilljax.load_case("da", ["cross_coupling.kxy=7000"])

    def growth(kxy):
        lam = drilljax.complex_modes(drilljax.replace(case, "cross_coupling.kxy", kxy), 93.0).eigenvalues
        return jnp.max(jnp.real(lam))  # the unstable collar mode, 0.459 1/s

    g = float(jax.grad(growth)(7000.0))
    h = 1.0
    fd = (float(growth(7000.0 + h)) - float(growth(7000.0 - h))) / (2 * h)
    assert g > 0  # more cross coupling, faster growth
    assert g == pytest.approx(fd, rel=1e-5)


def test_a_case_can_be_loaded_inside_a_traced_function():
    """A design function that loads its case (as the README's `design_gradient` example does)
    runs under `jit` and `grad`: building the case needs no concrete value of a traced one
    (the default unbalance mass, the collar's mass, comes from the case file's numbers)."""
    f = lambda od: drilljax.critical_speeds_rad(drilljax.replace(drilljax.load_case("da"), OD, od))["forward"][0]  # noqa: E731
    g = jax.jit(jax.value_and_grad(f))(0.15)
    assert float(g[0]) == pytest.approx(float(f(0.15)), rel=1e-9)  # compiled against eager: 3e-11
    assert np.isfinite(float(g[1])) and float(g[1]) != 0.0
    assert float(jax.jit(lambda: drilljax.load_case("da").unbalance.mass)()) == pytest.approx(1590.431, rel=1e-6)
