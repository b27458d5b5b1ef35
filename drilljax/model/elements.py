r"""Timoshenko beam finite element with 6 degrees of freedom per node.

Node DOF order (the paper's Eq. 24): ``[u, v, w, phi, psi_v, psi_w]`` —
axial displacement, lateral displacements along y and z, torsion angle about the
string axis x (pointing down-hole), and the cross-section rotations in the x–y
and x–z planes (``psi_v ~ dv/dx``, ``psi_w ~ dw/dx`` when shear is negligible).
With rotations taken as slopes both bending planes share one set of matrices.
The element DOF vector is ``[node 1 (6), node 2 (6)]``.

Bending uses the interdependent interpolation of Friedman & Kosmatka (1993),
which is exact for a uniform Timoshenko beam and free of shear locking; all
bending matrices are integrated from those shape functions by Gauss quadrature
(exact for these polynomials), so mass, stiffness, stress stiffening, damping and
the gyroscopic matrix are mutually consistent. The axial force may vary linearly
along the element (the self-weight of a hanging string).
"""

import jax.numpy as jnp
import numpy as np

from drilljax.model.sections import area, second_moment, shear_coefficient, shear_modulus

# A node's DOFs, in the order above (global DOF ``NODE_DOFS * node + j``).
U, V, W, PHI, PSI_V, PSI_W = range(6)
NODE_DOFS = 6

# Local indices of each sub-problem inside the 12-DOF element vector.
PLANE_V = np.array([1, 4, 7, 10])
PLANE_W = np.array([2, 5, 8, 11])
AXIAL = np.array([0, 6])
TORSION = np.array([3, 9])

_GAUSS_X, _GAUSS_W = np.polynomial.legendre.leggauss(5)
_XI = 0.5 * (_GAUSS_X + 1.0)  # points on [0, 1]
_WQ = 0.5 * _GAUSS_W  # weights on [0, 1]


def shape_functions(xi, L, phi):
    """Timoshenko shape functions on ``[v1, psi1, v2, psi2]`` at ``xi = x / L``.

    Returns ``(N_v, dN_v/dx, N_psi, dN_psi/dx)``, each of shape ``(..., 4)``.
    """
    d = 1.0 + phi
    x2, x3 = xi**2, xi**3
    nv = jnp.stack(
        [
            (2 * x3 - 3 * x2 - phi * xi + 1 + phi) / d,
            L * (x3 - (2 + phi / 2) * x2 + (1 + phi / 2) * xi) / d,
            -(2 * x3 - 3 * x2 - phi * xi) / d,
            L * (x3 - (1 - phi / 2) * x2 - (phi / 2) * xi) / d,
        ],
        axis=-1,
    )
    dnv = jnp.stack(
        [
            (6 * x2 - 6 * xi - phi) / (d * L),
            (3 * x2 - 2 * (2 + phi / 2) * xi + (1 + phi / 2)) / d,
            -(6 * x2 - 6 * xi - phi) / (d * L),
            (3 * x2 - 2 * (1 - phi / 2) * xi - phi / 2) / d,
        ],
        axis=-1,
    )
    npsi = jnp.stack(
        [
            6 * (x2 - xi) / (d * L),
            (3 * x2 - (4 + phi) * xi + 1 + phi) / d,
            -6 * (x2 - xi) / (d * L),
            (3 * x2 - (2 - phi) * xi) / d,
        ],
        axis=-1,
    )
    dnpsi = jnp.stack(
        [
            6 * (2 * xi - 1) / (d * L**2),
            (6 * xi - (4 + phi)) / (d * L),
            -6 * (2 * xi - 1) / (d * L**2),
            (6 * xi - (2 - phi)) / (d * L),
        ],
        axis=-1,
    )
    return nv, dnv, npsi, dnpsi


def _integrate(f, g, weight, L):
    """``L * sum_q w_q weight_q f_q^T g_q`` for shape arrays ``(q, 4)``."""
    return L * jnp.einsum("q,q,qi,qj->ij", _WQ, weight, f, g)


def shear_parameter(L, outer_diameter, inner_diameter, youngs_modulus, poisson_ratio):
    """Timoshenko's ``phi = 12 E I / (kappa G A L^2)`` of an element of length `L` (m)."""
    A, I = area(outer_diameter, inner_diameter), second_moment(outer_diameter, inner_diameter)
    G = shear_modulus(youngs_modulus, poisson_ratio)
    kappa = shear_coefficient(outer_diameter, inner_diameter, poisson_ratio)
    return 12.0 * youngs_modulus * I / (kappa * G * A * L**2)


def bending_matrices(L, E, G, rho, A, I, kappa, tension_top, tension_bottom, c_lat):
    """Per-plane ``(4, 4)`` bending matrices on ``[v1, psi1, v2, psi2]``.

    **Arguments:** element length `L` (m), Young's and shear moduli (Pa),
    density (kg/m^3), area (m^2), second moment (m^4), shear coefficient,
    axial tension (N, compression negative) at both ends, lateral viscous
    damping per unit length `c_lat` (N s/m^2).

    **Returns:** ``(m_trans, m_rot, k, k_sigma, c)``: translational and rotary
    consistent mass, structural (bending + shear) stiffness, stress stiffening,
    damping. The gyroscopic matrix is ``2 * m_rot`` (polar = 2 x diametral
    inertia) coupling the two planes.
    """
    phi = 12.0 * E * I / (kappa * G * A * L**2)
    nv, dnv, npsi, dnpsi = shape_functions(_XI, L, phi)
    one = jnp.ones_like(_XI)
    tension = tension_top + (tension_bottom - tension_top) * _XI
    gamma = dnv - npsi  # shear strain per DOF (constant along the element)
    m_trans = rho * A * _integrate(nv, nv, one, L)
    m_rot = rho * I * _integrate(npsi, npsi, one, L)
    k = E * I * _integrate(dnpsi, dnpsi, one, L) + kappa * G * A * _integrate(
        gamma, gamma, one, L
    )
    k_sigma = _integrate(dnv, dnv, tension, L)
    c = c_lat * _integrate(nv, nv, one, L)
    return m_trans, m_rot, k, k_sigma, c


def _two_node(a, b):
    """The ``(2, 2)`` matrix ``[[a, b], [b, a]]``."""
    return jnp.array([[a, b], [b, a]])


def element_matrices(
    L, outer_diameter, inner_diameter, density, youngs_modulus, poisson_ratio,
    tension_top, tension_bottom, lateral_damping, torsional_damping,
):
    """All ``(12, 12)`` matrices of one element (SI inputs, see module docstring).

    **Returns:** a dict with

    - ``mass``: consistent mass with rotary inertia (kg, kg m, kg m^2);
    - ``stiffness``: axial, torsional and Timoshenko bending stiffness;
    - ``geometric``: stress-stiffening matrix for the given axial tension;
    - ``gyroscopic``: skew matrix per unit spin speed (multiply by rad/s);
    - ``damping``: lateral and torsional viscous (mud) damping.
    """
    E, nu, rho = youngs_modulus, poisson_ratio, density
    A = area(outer_diameter, inner_diameter)
    I = second_moment(outer_diameter, inner_diameter)
    J = 2.0 * I
    G = shear_modulus(E, nu)
    kappa = shear_coefficient(outer_diameter, inner_diameter, nu)
    mt, mr, kb, ks, cb = bending_matrices(
        L, E, G, rho, A, I, kappa, tension_top, tension_bottom, lateral_damping
    )
    z = jnp.zeros((12, 12))

    def put(mat, idx_r, idx_c, block):
        return mat.at[np.ix_(idx_r, idx_c)].add(block)

    mass = put(put(z, PLANE_V, PLANE_V, mt + mr), PLANE_W, PLANE_W, mt + mr)
    mass = put(mass, AXIAL, AXIAL, rho * A * L * _two_node(1 / 3, 1 / 6))
    mass = put(mass, TORSION, TORSION, rho * J * L * _two_node(1 / 3, 1 / 6))
    stiff = put(put(z, PLANE_V, PLANE_V, kb), PLANE_W, PLANE_W, kb)
    stiff = put(stiff, AXIAL, AXIAL, E * A / L * _two_node(1.0, -1.0))
    stiff = put(stiff, TORSION, TORSION, G * J / L * _two_node(1.0, -1.0))
    geo = put(put(z, PLANE_V, PLANE_V, ks), PLANE_W, PLANE_W, ks)
    gyro = put(put(z, PLANE_V, PLANE_W, 2.0 * mr), PLANE_W, PLANE_V, -2.0 * mr)
    damp = put(put(z, PLANE_V, PLANE_V, cb), PLANE_W, PLANE_W, cb)
    damp = put(damp, TORSION, TORSION, torsional_damping * L * _two_node(1 / 3, 1 / 6))
    return dict(mass=mass, stiffness=stiff, geometric=geo, gyroscopic=gyro, damping=damp)
