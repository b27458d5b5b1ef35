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
from jaxtyping import Array, Float

from drilljax.model.case import Case
from drilljax.model.elements import NODE_DOFS, PHI, PSI_V, V, shape_functions, shear_parameter


class StationRows(eqx.Module):
    """The interpolation of every station over the global DOFs (``6 * node + j``)."""

    lateral: Float[Array, "ns dofs"]  # v at each station, from the [v, psi_v] DOFs (the w plane alike)
    twist: Float[Array, "ns dofs"]  # phi at each station
    axial: Float[Array, "ns nodes"]  # each station's share of a load along the string, per node


def station_rows(case: Case) -> StationRows:
    """`StationRows` of the case's impactor stations (differentiable in their depths and the mesh)."""
    imp, n_nodes = case.impactors, case.n_nodes
    n_dof = NODE_DOFS * n_nodes
    lat, tw, ax = [], [], []
    for i, name in enumerate(imp.sections):
        sec = case.section(name)
        h = sec.length / sec.elements
        x = imp.offsets[i] / h
        e = jnp.clip(jnp.floor(x), 0, sec.elements - 1)
        xi = x - e
        a = case.nodes(name)[0] + e.astype(int)
        phi = shear_parameter(h, sec.outer_diameter, sec.inner_diameter, sec.youngs_modulus, sec.poisson_ratio)
        nv = shape_functions(xi, h, phi)[0]
        d = NODE_DOFS * a
        lat.append(jnp.zeros(n_dof).at[jnp.stack([d + V, d + PSI_V, d + NODE_DOFS + V, d + NODE_DOFS + PSI_V])]
                   .add(nv))
        tw.append(jnp.zeros(n_dof).at[jnp.stack([d + PHI, d + NODE_DOFS + PHI])].add(jnp.stack([1.0 - xi, xi])))
        ax.append(jnp.zeros(n_nodes).at[jnp.stack([a, a + 1])].add(jnp.stack([1.0 - xi, xi])))
    if not lat:
        return StationRows(jnp.zeros((0, n_dof)), jnp.zeros((0, n_dof)), jnp.zeros((0, n_nodes)))
    return StationRows(jnp.stack(lat), jnp.stack(tw), jnp.stack(ax))
