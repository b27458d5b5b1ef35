"""Impactors that ride their walls, as masses fixed to the collar.

Once the collar's orbit is several clearances wide, each impactor is pressed on the outer
side of its cup and carried round with the whirl: it rolls there without slipping, so it
neither impacts nor rubs. With the textbook contact damping (``impactors.damping_along =
'normal'``) it dissipates nothing; the paper's law also damps the turning of the line of
centres, ``c (w C0)^2`` per impactor, which is small against the whirl's energy once the
orbit is wide (docs/assumptions.md, "Hunt-Crossley damping"; docs/paper-comparison.md,
"Kxy = 7 kN/m"). The string then moves as if each impactor were a point mass fixed at its
collar station, and the linear model of that string (`attach_impactors`, then
`drilljax.model.modal.complex_modes`) predicts the whirl's growth rate and frequency. The
simulation converges to it as the orbit grows against the clearance (`tests/test_attached.py`);
the impactors' offset of one clearance beyond the station is what is left at smaller orbits.

```python
case = drilljax.load_case("da", ["cross_coupling.kxy=7000.0", "operation.rpm=93.0"])
modes = drilljax.complex_modes(drilljax.attach_impactors(case))
```
"""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp

from drilljax.model.case import Case, Lumped


def attach_impactors(case: Case) -> Case:
    """The case with every impactor replaced by a lumped mass at its station's node.

    Each impactor becomes a `Lumped` mass (its own mass) at a new named point
    ``impactor1``, ``impactor2``, ... on its station's node, and the case keeps no
    impactor bodies. The lumped masses carry no polar or diametral inertia: the model is
    one of the lateral whirl. A riding impactor spins on its own, rolling on its wall,
    rather than turning with the collar; the rolling ties its spin to the collar's speed
    only through the contact, which this model leaves out of the torsional modes.

    The weight carried by the string is unchanged (an impactor's weight is counted once,
    now as a lumped mass), so the axial load and the stress stiffening are those of the
    original case. A case whose impactors are disabled, or that has none, is returned
    unchanged.
    """
    imp = case.impactors
    if not imp.enabled or imp.count == 0:
        return case
    nodes = imp.nodes
    between = [i for i, n in enumerate(nodes) if n < 0]
    if between:
        raise ValueError(f"impactors.stations[{between[0]}]: lies between nodes; attach_impactors puts each impactor "
                         "on its station's node (refine the mesh so that a node falls on every station)")
    names = tuple(f"impactor{i + 1}" for i in range(len(nodes)))
    taken = set(dict(case.points)) & set(names)
    if taken:
        raise ValueError(f"points: the case already names {sorted(taken)}, which attach_impactors adds")
    zero = jnp.zeros_like(imp.masses[0])
    lumps = tuple(Lumped(mass=imp.masses[i], polar_inertia=zero, diametral_inertia=zero, point=name)
                  for i, name in enumerate(names))
    return dataclasses.replace(
        case,
        impactors=dataclasses.replace(jax.tree_util.tree_map(lambda x: x[:0], imp), sections=(), nodes=()),
        points=case.points + tuple(zip(names, (int(n) for n in nodes), strict=True)),
        lumped_masses=case.lumped_masses + lumps,
    )
