"""Where the impactor stations act on the beam: interpolation by the elements' shape functions.

A station sits at a depth (`Impactors.offsets`, below the top of its section), not on a node.
Its lateral displacement is the Timoshenko interpolation of the element that holds it,
``v(xi) = N_v(xi) . [v1, psi1, v2, psi2]`` (`drilljax.model.elements.shape_functions`, the same
in both planes), and its twist the linear ``(1 - xi) phi1 + xi phi2`` of the torsion element;
a force or torque at the station loads the nodes through the same rows (virtual work), and its
weight through the axial element's linear shape, ``(1 - xi, xi)``. So a design does not depend
on the mesh, and a station's depth is a differentiable parameter (the interpolation is a
polynomial in ``xi``, continuous across nodes). At a node the rows are that node's own, exactly.
"""

from __future__ import annotations

import equinox as eqx
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float

from drilljax.model.case import Case
from drilljax.model.elements import NODE_DOFS, PHI, PSI_V, V, shape_functions, shear_parameter


class StationRows(eqx.Module):
    """The interpolation of every station over the global DOFs (``6 * node + j``)."""

    lateral: Float[Array, "ns dofs"]  # v at each station, from the [v, psi_v] DOFs (the w plane alike)
    twist: Float[Array, "ns dofs"]  # phi at each station
    axial: Float[Array, "ns nodes"]  # each station's share of a load along the string, per node


def station_rows(case: Case) -> StationRows:
    """`StationRows` of the case's impactor stations (differentiable in their depths and the mesh).

    All stations at once: each takes its section's element length and cross-section, finds the
    element that holds it, and scatters its shape functions into its row."""
    imp, n_nodes = case.impactors, case.n_nodes
    n_dof, ns = NODE_DOFS * n_nodes, len(imp.sections)
    if not ns:
        return StationRows(jnp.zeros((0, n_dof)), jnp.zeros((0, n_dof)), jnp.zeros((0, n_nodes)))
    names = list(dict.fromkeys(imp.sections))  # each station's section, once
    secs = [case.section(n) for n in names]
    which = np.array([names.index(n) for n in imp.sections])

    def per_station(f):
        return jnp.stack([jnp.asarray(f(sec), float) for sec in secs])[which]

    h = per_station(lambda sec: sec.length / sec.elements)
    elements = np.array([sec.elements for sec in secs])[which]
    first = np.array([case.nodes(n)[0] for n in names])[which]
    x = imp.offsets / h
    e = jnp.clip(jnp.floor(x), 0, elements - 1)
    xi = x - e
    a = first + e.astype(int)  # the node above each station
    phi = shear_parameter(h, per_station(lambda sec: sec.outer_diameter), per_station(lambda sec: sec.inner_diameter),
                          per_station(lambda sec: sec.youngs_modulus), per_station(lambda sec: sec.poisson_ratio))
    nv = shape_functions(xi, h, phi)[0]  # (ns, 4)
    d = NODE_DOFS * a
    rows = np.arange(ns)[:, None]
    linear = jnp.stack([1.0 - xi, xi], -1)
    lat = jnp.zeros((ns, n_dof)).at[rows, jnp.stack([d + V, d + PSI_V, d + NODE_DOFS + V, d + NODE_DOFS + PSI_V], -1)]
    tw = jnp.zeros((ns, n_dof)).at[rows, jnp.stack([d + PHI, d + NODE_DOFS + PHI], -1)]
    ax = jnp.zeros((ns, n_nodes)).at[rows, jnp.stack([a, a + 1], -1)]
    return StationRows(lat.add(nv), tw.add(linear), ax.add(linear))
