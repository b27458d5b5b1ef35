"""The assembled linear model against closed-form beam, bar and shaft theory.

Every case here is a single uniform steel shaft built by `helpers.beam_case` with the
same static structure (one compilation of `natural_frequencies`), simply supported
laterally at O and B, torsion fixed at O and free at B, axial fixed at both ends.
"""

import math

import numpy as np
import pytest
from helpers import STEEL, beam_case, cowper, euler_bernoulli_pp, pct, timoshenko_pp, torsion_tip_roots, tube

import drilljax
from drilljax.model.elements import PLANE_V

E, NU, RHO = STEEL["youngs_modulus"], STEEL["poisson_ratio"], STEEL["density"]
G = E / (2 * (1 + NU))

SLENDER = (20.0, 0.100, 0.075)  # L/D = 200: shear and rotary inertia ~1e-4
THICK = (2.0, 0.300, 0.0)  # L/D = 6.7: shear and rotary inertia lower mode 3 by 17 %


def lateral(case):
    return np.asarray(drilljax.natural_frequencies(case)["lateral"])


def test_slender_pinned_pinned_matches_euler_bernoulli():
    L, od, id_ = SLENDER
    A, I = tube(od, id_)
    f = lateral(beam_case(L, od, id_))
    # measured (%, 40 elements, shear and rotary inertia included): 0.0069, 0.028, 0.062; 1.5x margin
    for n, bound in zip((1, 2, 3), (0.011, 0.042, 0.093), strict=True):
        exact = euler_bernoulli_pp(n, L, E, I, RHO, A)
        assert pct(f[n - 1], exact) < bound, (n, f[n - 1], exact)
    # Each bending frequency is reported once although it is a double root (two planes).
    assert f[1] / f[0] == pytest.approx(4.0, rel=3.1e-4)  # measured 3.99917 (2.1e-4)


def test_thick_pinned_pinned_matches_timoshenko():
    L, od, id_ = THICK
    A, I = tube(od, id_)
    kappa = cowper(od, id_, NU)
    f = lateral(beam_case(L, od, id_))
    # measured: 0.00099 %, 0.0135 %, 0.0556 % (40 elements); 1.5x margin
    for n, bound in zip((1, 2, 3), (0.0015, 0.021, 0.084), strict=True):
        timo = timoshenko_pp(n, L, E, G, kappa, RHO, A, I)
        eb = euler_bernoulli_pp(n, L, E, I, RHO, A)
        assert pct(f[n - 1], timo) < bound, (n, f[n - 1], timo)
        # ... while Euler–Bernoulli is off by 2.6 %, 9.1 %, 17 %: the test sees shear.
        assert pct(f[n - 1], eb) > 2.0


@pytest.mark.parametrize("fraction", [0.3, 0.7])
def test_axial_compression_lowers_bending_frequencies(fraction):
    """w^2 = w0^2 (1 + P L^2 / (n^2 pi^2 E I)), P = -WOB (uniform with zero gravity)."""
    L, od, id_ = SLENDER
    A, I = tube(od, id_)
    p_euler = math.pi**2 * E * I / L**2
    case = beam_case(L, od, id_, wob=fraction * p_euler)
    top, bottom = (np.asarray(t) for t in drilljax.axial_tension(case))
    np.testing.assert_allclose(np.r_[top, bottom], -fraction * p_euler, rtol=1e-12)
    f0, f = lateral(beam_case(L, od, id_)), lateral(case)
    # measured (%) at 0.3 / 0.7 of the Euler load, ratio 0.0024, 0.0018, 0.0018 / 0.013, 0.0048, 0.0043
    # and frequency 0.0094, 0.029, 0.064 / 0.020, 0.032, 0.066; each held with a 1.5x margin
    bounds = {0.3: ((0.0037, 0.0028, 0.0027), (0.014, 0.044, 0.096)),
              0.7: ((0.020, 0.0073, 0.0065), (0.031, 0.049, 0.099))}[fraction]
    for n, b_ratio, b_freq in zip((1, 2, 3), *bounds, strict=True):
        ratio = math.sqrt(1 - fraction / n**2)
        assert pct(f[n - 1] / f0[n - 1], ratio) < b_ratio, (n, f[n - 1] / f0[n - 1], ratio)
        assert pct(f[n - 1], euler_bernoulli_pp(n, L, E, I, RHO, A, -fraction * p_euler)) < b_freq, n


def test_buckling_at_the_euler_load():
    """At the Euler load the first frequency is ~0; beyond it natural_frequencies flags the
    buckled mode with a negative value -sqrt(|w^2|)."""
    L, od, id_ = SLENDER
    A, I = tube(od, id_)
    p_euler = math.pi**2 * E * I / L**2
    w0 = lateral(beam_case(L, od, id_))[0]
    at = lateral(beam_case(L, od, id_, wob=p_euler))
    assert abs(at[0]) < 0.016 * w0  # measured -0.0107 w0 (shear lowers the load by 1e-4)
    # the second mode is loaded to a quarter of its own buckling load: w = 4 w0 sqrt(3/4) = sqrt(12) w0
    assert pct(at[1], math.sqrt(12.0) * w0) < 0.042  # measured 3.46312 w0 (0.028 %)
    beyond = lateral(beam_case(L, od, id_, wob=1.05 * p_euler))
    assert beyond[0] < 0
    # |w^2| = w0^2 (P / P_E - 1): -0.22387 w0 measured, -sqrt(0.05) = -0.22361 w0 in theory (0.12 %)
    assert pct(beyond[0], -math.sqrt(0.05) * w0) < 0.18
    assert np.all(beyond[1:] > 0)


@pytest.mark.parametrize("tension", [1.0e5, 1.0e6])
def test_axial_tension_stiffens_bending(tension):
    """Tension from a heavy weight hung at the pinned bottom B (gravity on): the string's own
    weight (5.4 kN here) makes it vary linearly by a few percent, which to first order changes
    sin(n pi x / L) modes like the mean tension (the cos^2 weighting is symmetric about L/2)."""
    L, od, id_ = SLENDER
    A, I = tube(od, id_)
    g = 9.81
    case = beam_case(L, od, id_, gravity=g, tip_mass=tension / g)
    top, bottom = (np.asarray(t) for t in drilljax.axial_tension(case))
    weight = RHO * A * L * g
    assert bottom[-1] == pytest.approx(tension, rel=1e-12)
    assert top[0] == pytest.approx(tension + weight, rel=1e-12)
    mean = tension + weight / 2
    f0, f = lateral(beam_case(L, od, id_)), lateral(case)
    # measured (%): 0.00053, 0.012, 0.020 at 100 kN; 0.0055, 0.021, 0.044 at 1 MN; 1.5x margin
    bounds = {1.0e5: (0.0008, 0.019, 0.030), 1.0e6: (0.0083, 0.032, 0.066)}[tension]
    for n, bound in zip((1, 2, 3), bounds, strict=True):
        ratio = math.sqrt(1 + mean * L**2 / (n**2 * math.pi**2 * E * I))
        assert ratio > 1.25
        assert pct(f[n - 1] / f0[n - 1], ratio) < bound, (n, f[n - 1] / f0[n - 1], ratio)


@pytest.mark.parametrize("tension", [2.0e5, -0.5])
def test_uniform_tension_by_hand_assembly(tension):
    """Exactly uniform axial force, assembled by hand from `element_matrices` (the case API has
    no uniform tension): ``tension`` in N, or as a multiple of the Euler load if negative."""
    L, od, id_ = SLENDER
    A, I = tube(od, id_)
    p_euler = math.pi**2 * E * I / L**2
    T = tension if tension > 0 else tension * p_euler
    n_el = 40
    m = drilljax.element_matrices(L / n_el, od, id_, RHO, E, NU, T, T, 0.0, 0.0)
    k_el = np.asarray(m["stiffness"] + m["geometric"])[np.ix_(PLANE_V, PLANE_V)]
    m_el = np.asarray(m["mass"])[np.ix_(PLANE_V, PLANE_V)]
    n = 2 * (n_el + 1)
    K, M = np.zeros((n, n)), np.zeros((n, n))
    for e in range(n_el):
        idx = np.arange(2 * e, 2 * e + 4)
        K[np.ix_(idx, idx)] += k_el
        M[np.ix_(idx, idx)] += m_el
    free = np.setdiff1d(np.arange(n), [0, n - 2])  # v = 0 at both ends
    from scipy.linalg import eigh

    lam = eigh(K[np.ix_(free, free)], M[np.ix_(free, free)], eigvals_only=True)
    w = np.sign(lam) * np.sqrt(np.abs(lam))
    # measured (%): 0.0017, 0.011, 0.033 at 200 kN; 0.013, 0.031, 0.065 at half the Euler load
    # in compression; 1.5x margin
    bounds = {2.0e5: (0.0025, 0.016, 0.050), -0.5: (0.019, 0.047, 0.098)}[tension]
    for j, bound in zip((1, 2, 3), bounds, strict=True):
        exact = euler_bernoulli_pp(j, L, E, I, RHO, A, T)
        assert pct(w[j - 1], exact) < bound, (j, w[j - 1], exact)


def test_fixed_free_torsion():
    L, od, id_ = 100.0, 0.100, 0.075
    c = math.sqrt(G / RHO)
    f = np.asarray(drilljax.natural_frequencies(beam_case(L, od, id_))["torsional"])
    for n, bound in zip((1, 2, 3), (0.0097, 0.087, 0.24), strict=True):  # measured 0.0064, 0.058, 0.161 %
        exact = (2 * n - 1) * math.pi * c / (2 * L)
        assert pct(f[n - 1], exact) < bound, (n, f[n - 1], exact)


@pytest.mark.parametrize("ratio", [2.0, 0.2])
def test_torsion_with_tip_inertia(ratio):
    """beta tan(beta) = rho J L / J_t, w = beta c / L, for a tip inertia J_t at the free end."""
    L, od, id_ = 100.0, 0.100, 0.075
    _, I = tube(od, id_)
    J = 2 * I
    c = math.sqrt(G / RHO)
    jt = RHO * J * L / ratio
    f = np.asarray(drilljax.natural_frequencies(beam_case(L, od, id_, tip_polar_inertia=jt))["torsional"])
    beta = torsion_tip_roots(ratio, 3)
    # measured (%): 0.0013, 0.027, 0.104 at ratio 2; 3.1e-5, 0.026, 0.103 at 0.2; 1.5x margin
    bounds = {2.0: (0.0020, 0.041, 0.16), 0.2: (4.7e-5, 0.039, 0.15)}[ratio]
    for n in range(3):
        assert pct(f[n], beta[n] * c / L) < bounds[n], (n, f[n], beta[n] * c / L)
    # the tip inertia matters: without it the first frequency is far higher
    assert f[0] < 0.95 * math.pi * c / (2 * L)


def test_fixed_fixed_axial():
    L, od, id_ = 100.0, 0.100, 0.075
    c = math.sqrt(E / RHO)
    f = np.asarray(drilljax.natural_frequencies(beam_case(L, od, id_))["axial"])
    for n, bound in zip((1, 2, 3), (0.039, 0.15, 0.35), strict=True):  # measured 0.026, 0.103, 0.231 %
        assert pct(f[n - 1], n * math.pi * c / L) < bound, n


def test_mesh_convergence():
    """Errors against the exact Timoshenko (bending) and bar (torsion) solutions fall
    monotonically with the number of elements and are small at 40 elements."""
    L, od, id_ = THICK
    A, I = tube(od, id_)
    kappa = cowper(od, id_, NU)
    timo = np.array([timoshenko_pp(n, L, E, G, kappa, RHO, A, I) for n in (1, 2, 3)])
    c = math.sqrt(G / RHO)
    tors = np.array([(2 * n - 1) * math.pi * c / (2 * L) for n in (1, 2, 3)])
    errors_lat, errors_tor = [], []
    for n_el in (10, 20, 40):
        nf = drilljax.natural_frequencies(beam_case(L, od, id_, n_el))
        errors_lat.append(np.asarray(nf["lateral"][:3]) / timo - 1)
        errors_tor.append(np.asarray(nf["torsional"][:3]) / tors - 1)
    for errors in (np.array(errors_lat), np.array(errors_tor)):
        # consistent mass: Rayleigh-Ritz upper bounds, converging from above
        assert np.all(errors > 0), errors
        assert np.all(np.diff(errors, axis=0) < 0), errors
        assert np.all(errors[-1] < 2e-3), errors
        # second order: each halving of the elements cuts the error about fourfold
        assert np.all(errors[-2] / errors[-1] > 3.5), errors
