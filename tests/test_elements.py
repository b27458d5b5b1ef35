"""The Timoshenko element and the tube section, against textbook literals."""

import math

import numpy as np
import pytest
from helpers import STEEL, cowper, tube

import drilljax
from drilljax.model.assembly import lumped_weights
from drilljax.model.elements import AXIAL, PLANE_V, PLANE_W, TORSION, bending_matrices
from drilljax.model.sections import area, second_moment, shear_coefficient, shear_modulus

E, NU, RHO = STEEL["youngs_modulus"], STEEL["poisson_ratio"], STEEL["density"]
G = E / (2 * (1 + NU))

# (L, od, id, tension_top, tension_bottom, lateral_damping, torsional_damping):
# a drill-pipe element in hanging tension, a thick collar element in linearly varying
# compression, a stubby solid element (large shear parameter).
ELEMENTS = [
    (2.0, 0.100, 0.075, 3.0e5, 2.9e5, 50.0, 2.0),
    (1.5, 0.150, 0.075, -2.0e4, -1.0e4, 300.0, 6.0),
    (0.2, 0.300, 0.0, 1.0e3, 0.0, 0.0, 0.0),
]


def element(L, od, id_, t_top, t_bot, c_lat, c_tor):
    mats = drilljax.element_matrices(L, od, id_, RHO, E, NU, t_top, t_bot, c_lat, c_tor)
    return {k: np.asarray(v) for k, v in mats.items()}


def plane(v1, psi1, v2, psi2, which=PLANE_V):
    """A 12-vector with the given bending DOFs in one plane."""
    x = np.zeros(12)
    x[which] = [v1, psi1, v2, psi2]
    return x


def hermite_stiffness(EI, L):
    return EI / L**3 * np.array([[12, 6 * L, -12, 6 * L], [6 * L, 4 * L**2, -6 * L, 2 * L**2],
                                 [-12, -6 * L, 12, -6 * L], [6 * L, 2 * L**2, -6 * L, 4 * L**2]])


def hermite_mass(m, L):
    """Consistent mass of the Euler–Bernoulli element, m = rho A L."""
    return m / 420 * np.array([[156, 22 * L, 54, -13 * L], [22 * L, 4 * L**2, 13 * L, -3 * L**2],
                               [54, 13 * L, 156, -22 * L], [-13 * L, -3 * L**2, -22 * L, 4 * L**2]])


def hermite_geometric(P, L):
    """Geometric (stress) stiffness of the Euler–Bernoulli element under tension P; also the
    shape of its rotary-inertia matrix (P -> rho I)."""
    return P / (30 * L) * np.array([[36, 3 * L, -36, 3 * L], [3 * L, 4 * L**2, -3 * L, -L**2],
                                    [-36, -3 * L, 36, -3 * L], [3 * L, -L**2, -3 * L, 4 * L**2]])


def timoshenko_stiffness(EI, L, Phi):
    return EI / ((1 + Phi) * L**3) * np.array([
        [12, 6 * L, -12, 6 * L],
        [6 * L, (4 + Phi) * L**2, -6 * L, (2 - Phi) * L**2],
        [-12, -6 * L, 12, -6 * L],
        [6 * L, (2 - Phi) * L**2, -6 * L, (4 + Phi) * L**2]])


def _sym(upper):
    a = np.array(upper, dtype=float)
    return np.triu(a) + np.triu(a, 1).T


def timoshenko_mass(rhoA, rhoI, L, P):
    """Consistent translational and rotary mass of the Timoshenko element (Przemieniecki;
    Friedman & Kosmatka 1993), shear parameter P = Phi."""
    a1 = 13 / 35 + 7 * P / 10 + P**2 / 3
    a2 = (11 / 210 + 11 * P / 120 + P**2 / 24) * L
    a3 = 9 / 70 + 3 * P / 10 + P**2 / 6
    a4 = (13 / 420 + 3 * P / 40 + P**2 / 24) * L
    a5 = (1 / 105 + P / 60 + P**2 / 120) * L**2
    a6 = (1 / 140 + P / 60 + P**2 / 120) * L**2
    mt = rhoA * L / (1 + P) ** 2 * _sym([[a1, a2, a3, -a4], [0, a5, a4, -a6], [0, 0, a1, -a2], [0, 0, 0, a5]])
    b2 = (1 / 10 - P / 2) * L
    b5 = (2 / 15 + P / 6 + P**2 / 3) * L**2
    b6 = (-1 / 30 - P / 6 + P**2 / 6) * L**2
    mr = rhoI / (L * (1 + P) ** 2) * _sym([[6 / 5, b2, -6 / 5, b2], [0, b5, -b2, b6],
                                           [0, 0, 6 / 5, -b2], [0, 0, 0, b5]])
    return mt, mr


def timoshenko_geometric(T, L, P):
    """Stress stiffening of the Timoshenko element under uniform tension T (Przemieniecki)."""
    a = 6 / 5 + 2 * P + P**2
    b = L / 10
    c = (2 / 15 + P / 6 + P**2 / 12) * L**2
    d = (-1 / 30 - P / 6 - P**2 / 12) * L**2
    return T / (L * (1 + P) ** 2) * _sym([[a, b, -a, b], [0, c, -b, d], [0, 0, a, -b], [0, 0, 0, c]])


@pytest.mark.parametrize("params", ELEMENTS)
def test_symmetry(params):
    m = element(*params)
    for k in ("mass", "stiffness", "geometric", "damping"):
        scale = np.abs(m[k]).max()
        assert scale > 0 or k == "damping"
        np.testing.assert_allclose(m[k], m[k].T, rtol=0, atol=1e-13 * max(scale, 1.0), err_msg=k)
    g = m["gyroscopic"]
    assert np.abs(g).max() > 0
    np.testing.assert_allclose(g, -g.T, rtol=0, atol=1e-13 * np.abs(g).max())


@pytest.mark.parametrize("params", ELEMENTS)
def test_block_structure(params):
    """No coupling between axial, torsion and the two bending planes except through the
    gyroscopic matrix, which couples only v and w; both bending planes identical."""
    m = element(*params)
    groups = [AXIAL, TORSION, PLANE_V, PLANE_W]
    for k in ("mass", "stiffness", "geometric", "damping"):
        for i, a in enumerate(groups):
            for j, b in enumerate(groups):
                if i != j:
                    assert np.all(m[k][np.ix_(a, b)] == 0), (k, i, j)
        np.testing.assert_array_equal(m[k][np.ix_(PLANE_V, PLANE_V)], m[k][np.ix_(PLANE_W, PLANE_W)])
    g = m["gyroscopic"]
    np.testing.assert_array_equal(g[np.ix_(PLANE_V, PLANE_V)], 0)
    np.testing.assert_array_equal(g[np.ix_(PLANE_W, PLANE_W)], 0)
    # The gyroscopic coupling is twice the rotary inertia (polar = 2 x diametral).
    L, od, id_ = params[:3]
    _, I = tube(od, id_)
    _, mr = timoshenko_mass(0.0, RHO * I, L, 12 * E * I / (cowper(od, id_, NU) * G * tube(od, id_)[0] * L**2))
    np.testing.assert_allclose(g[np.ix_(PLANE_V, PLANE_W)], 2 * mr, rtol=1e-11, atol=1e-14 * np.abs(mr).max())


@pytest.mark.parametrize("params", ELEMENTS)
def test_rigid_body_modes_are_strain_free(params):
    L = params[0]
    m = element(*params)
    K, Kg = m["stiffness"], m["geometric"]
    axial = np.zeros(12)
    axial[AXIAL] = 1.0
    torsion = np.zeros(12)
    torsion[TORSION] = 1.0
    theta = 1e-3
    rigid = {
        "axial translation": axial,
        "torsional rotation": torsion,
        "lateral translation v": plane(1, 0, 1, 0, PLANE_V),
        "lateral translation w": plane(1, 0, 1, 0, PLANE_W),
        "rigid rotation v": plane(0, theta, theta * L, theta, PLANE_V),
        "rigid rotation w": plane(0, theta, theta * L, theta, PLANE_W),
    }
    scale = np.abs(K).max()
    for name, x in rigid.items():
        f = K @ x
        assert np.abs(f).max() <= 1e-12 * scale * np.abs(x).max(), name
        assert abs(x @ K @ x) <= 1e-12 * scale * (x @ x), name
    for name in ("axial translation", "torsional rotation", "lateral translation v", "lateral translation w"):
        x = rigid[name]
        assert np.abs(Kg @ x).max() <= 1e-12 * np.abs(Kg).max(), name
    # A rigid rotation v = theta x (no shear) is stiffened by the tension: energy theta^2 int T dx.
    t_top, t_bot = params[3], params[4]
    x = rigid["rigid rotation v"]
    np.testing.assert_allclose(x @ Kg @ x, theta**2 * L * (t_top + t_bot) / 2, rtol=1e-10)
    # A deformation mode is not strain free.
    bend = plane(0, theta, 0, -theta)
    assert bend @ K @ bend > 0


@pytest.mark.parametrize("params", ELEMENTS)
def test_mass_positive_definite_and_total(params):
    L, od, id_ = params[:3]
    A, I = tube(od, id_)
    m = element(*params)
    M = m["mass"]
    assert np.linalg.eigvalsh(M).min() > 0
    mass = RHO * A * L
    axial = np.zeros(12)
    axial[AXIAL] = 1.0
    for x in (axial, plane(1, 0, 1, 0, PLANE_V), plane(1, 0, 1, 0, PLANE_W)):
        np.testing.assert_allclose(x @ M @ x, mass, rtol=1e-12)
    torsion = np.zeros(12)
    torsion[TORSION] = 1.0
    np.testing.assert_allclose(torsion @ M @ torsion, RHO * 2 * I * L, rtol=1e-12)
    # Mud damping: the total lateral and torsional damping forces of a rigid motion.
    c_lat, c_tor = params[5], params[6]
    C = m["damping"]
    np.testing.assert_allclose(plane(1, 0, 1, 0) @ C @ plane(1, 0, 1, 0), c_lat * L, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(torsion @ C @ torsion, c_tor * L, rtol=1e-12, atol=1e-14)


def test_axial_and_torsion_blocks():
    L, od, id_ = 2.0, 0.1, 0.075
    A, I = tube(od, id_)
    m = element(L, od, id_, 0.0, 0.0, 0.0, 0.0)
    np.testing.assert_allclose(m["stiffness"][np.ix_(AXIAL, AXIAL)], E * A / L * np.array([[1, -1], [-1, 1]]),
                               rtol=1e-12)
    np.testing.assert_allclose(m["stiffness"][np.ix_(TORSION, TORSION)],
                               G * 2 * I / L * np.array([[1, -1], [-1, 1]]), rtol=1e-12)
    consistent = np.array([[2, 1], [1, 2]]) / 6
    np.testing.assert_allclose(m["mass"][np.ix_(AXIAL, AXIAL)], RHO * A * L * consistent, rtol=1e-12)
    np.testing.assert_allclose(m["mass"][np.ix_(TORSION, TORSION)], RHO * 2 * I * L * consistent, rtol=1e-12)
    c = element(L, od, id_, 0.0, 0.0, 0.0, 6.0)["damping"]
    np.testing.assert_allclose(c[np.ix_(TORSION, TORSION)], 6.0 * L * consistent, rtol=1e-12)


def test_euler_bernoulli_limit_of_bending_matrices():
    """With the shear stiffness taken to infinity the element is the Hermite cubic."""
    L, A, I, T, c = 0.7, 3.4e-3, 4.2e-6, 2.5e4, 40.0
    mt, mr, k, ks, cb = (np.asarray(x) for x in bending_matrices(L, E, G, RHO, A, I, 1e16, T, T, c))
    np.testing.assert_allclose(k, hermite_stiffness(E * I, L), rtol=1e-9, atol=1e-9 * np.abs(k).max())
    np.testing.assert_allclose(mt, hermite_mass(RHO * A * L, L), rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(mr, hermite_geometric(RHO * I, L), rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(ks, hermite_geometric(T, L), rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(cb, hermite_mass(c * L, L), rtol=1e-9, atol=1e-12)


def test_slender_element_is_euler_bernoulli():
    """A thin slender element through the public API: Phi ~ 1e-6, so the Hermite literals hold
    to that order."""
    L, od, id_, T = 50.0, 0.02, 0.01, 1.0e3
    A, I = tube(od, id_)
    Phi = 12 * E * I / (cowper(od, id_, NU) * G * A * L**2)
    assert Phi < 1e-5
    m = element(L, od, id_, T, T, 0.0, 0.0)
    v = np.ix_(PLANE_V, PLANE_V)
    kb = hermite_stiffness(E * I, L)
    np.testing.assert_allclose(m["stiffness"][v], kb, rtol=3 * Phi, atol=3 * Phi * np.abs(kb).max())
    mb = hermite_mass(RHO * A * L, L) + hermite_geometric(RHO * I, L)
    np.testing.assert_allclose(m["mass"][v], mb, rtol=3 * Phi, atol=3 * Phi * np.abs(mb).max())
    gb = hermite_geometric(T, L)
    np.testing.assert_allclose(m["geometric"][v], gb, rtol=3 * Phi, atol=3 * Phi * np.abs(gb).max())


@pytest.mark.parametrize("params", ELEMENTS)
def test_timoshenko_literals(params):
    """Bending stiffness, translational and rotary mass and stress stiffening of the
    interdependent-interpolation element equal the closed-form Timoshenko matrices."""
    L, od, id_ = params[:3]
    A, I = tube(od, id_)
    kappa = cowper(od, id_, NU)
    Phi = 12 * E * I / (kappa * G * A * L**2)
    T = 0.5 * (params[3] + params[4])
    m = element(L, od, id_, T, T, 0.0, 0.0)  # uniform tension: the literal assumes it
    for which in (PLANE_V, PLANE_W):
        blk = np.ix_(which, which)
        kl = timoshenko_stiffness(E * I, L, Phi)
        np.testing.assert_allclose(m["stiffness"][blk], kl, rtol=1e-11, atol=1e-13 * np.abs(kl).max())
        mt, mr = timoshenko_mass(RHO * A, RHO * I, L, Phi)
        np.testing.assert_allclose(m["mass"][blk], mt + mr, rtol=1e-11, atol=1e-13 * np.abs(mt).max())
        kg = timoshenko_geometric(T, L, Phi)
        np.testing.assert_allclose(m["geometric"][blk], kg, rtol=1e-11, atol=1e-13 * np.abs(kg).max())
    if params[0] == 0.2:
        assert Phi > 1.0  # the stubby element really exercises shear


def test_shear_coefficient():
    for nu in (0.0, 0.3, 0.49):
        solid = float(shear_coefficient(0.2, 0.0, nu))
        assert solid == pytest.approx(6 * (1 + nu) / (7 + 6 * nu), rel=1e-14)
        thin = float(shear_coefficient(0.2, 0.2 * (1 - 1e-9), nu))
        assert thin == pytest.approx(2 * (1 + nu) / (4 + 3 * nu), rel=1e-8)
        for ratio in (0.25, 0.5, 0.75):
            assert float(shear_coefficient(0.2, 0.2 * ratio, nu)) == pytest.approx(cowper(1.0, ratio, nu), rel=1e-14)
    assert float(shear_coefficient(0.1, 0.0, 0.3)) == pytest.approx(0.886, abs=5e-4)
    assert float(shear_coefficient(0.1, 0.1 - 1e-12, 0.3)) == pytest.approx(0.531, abs=5e-4)


def test_section_properties():
    od, id_ = 0.15, 0.075
    assert float(area(od, id_)) == pytest.approx(math.pi * (od**2 - id_**2) / 4, rel=1e-15)
    assert float(second_moment(od, id_)) == pytest.approx(math.pi * (od**4 - id_**4) / 64, rel=1e-15)
    assert float(shear_modulus(2.1e11, 0.3)) == pytest.approx(2.1e11 / 2.6, rel=1e-15)


def test_axial_tension_of_hanging_and_drilling_strings(rob, da):
    """Stress-stiffening input: a hanging string carries everything below it; drilling ahead the
    bit pushes back with the WOB, and the force varies linearly along each element."""
    for case in (rob, da):
        top, bottom = (np.asarray(t) for t in drilljax.axial_tension(case))
        # Across a node the force jumps by the weight hung there (impactors, damper, lumps).
        g_lumps = float(case.gravity) * np.asarray(lumped_weights(case))
        np.testing.assert_allclose(bottom[:-1] - top[1:], g_lumps[1:-1], rtol=1e-9, atol=1e-9 * top[0])
        assert g_lumps.sum() > 0
        g = float(case.gravity)
        beam = sum(float(s.density * area(s.outer_diameter, s.inner_diameter) * s.length) for s in case.sections)
        hung = float(np.sum(case.impactors.masses)) + float(case.torsional_damper.mass)
        wob = float(case.operation.wob) if case.operation.condition == "da" else 0.0
        assert top[0] == pytest.approx(g * (beam + hung) - wob, rel=1e-12)
        # Impactors hang at the interior collar nodes and the damper at B, so the bottom
        # element carries only its own weight in addition to the damper weight and the WOB.
        assert bottom[-1] == pytest.approx(g * float(case.torsional_damper.mass) - wob, rel=1e-12)
    # In `da` the neutral point lies in the collar: the pipe is in tension, the bit in compression.
    top, bottom = (np.asarray(t) for t in drilljax.axial_tension(da))
    assert top[0] > 0 > bottom[-1]
