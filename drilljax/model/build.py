"""The case pytree of a resolved case dict: the step from a checked case file to the model.

`drilljax.io.casefile` reads, overrides and validates a case in plain Python; `build` turns the
result into the `Case` pytree (JAX arrays for every float leaf), and `load_case` does both.
"""

from __future__ import annotations

from pathlib import Path

import jax.numpy as jnp

from drilljax.io.casefile import check_duration, load_case_dict, node_of_points
from drilljax.model.case import (
    Bit,
    Case,
    CrossCoupling,
    Impactors,
    Lumped,
    Operation,
    Section,
    Simulation,
    Smoothing,
    Spring,
    TorsionalDamper,
    Unbalance,
)
from drilljax.model.sections import area


def build(c: dict) -> Case:
    """The `Case` pytree of a resolved case dict (its run's output grid checked by `check_duration`)."""
    check_duration(c["simulation"]["duration"], c["simulation"]["save_rate"])
    f = lambda v: jnp.asarray(v, dtype=jnp.float64)  # noqa: E731
    sections = tuple(
        Section(**{k: f(v) for k, v in s.items() if k != "elements"}, elements=s["elements"], name=name)
        for name, s in c["sections"].items()
    )
    imp = c["impactors"]
    td = c["torsional_damper"]
    op = c["operation"]
    bit = c["bit"]
    ub = c["unbalance"]
    ub_mass = ub["mass"]
    if ub_mass is None:  # the collar's mass, from the dict's plain floats (so `build` also runs under a trace)
        raw = list(c["sections"].values())[-1]
        ub_mass = raw["density"] * area(raw["outer_diameter"], raw["inner_diameter"]) * raw["length"]
    return Case(
        sections=sections,
        impactors=Impactors(masses=jnp.asarray(imp["masses"], dtype=jnp.float64).reshape(-1),
                            **{k: f(v) for k, v in imp.items() if k not in ("masses", "enabled", "damping_along")},
                            enabled=imp["enabled"], damping_along=imp["damping_along"]),
        torsional_damper=TorsionalDamper(**{k: f(v) for k, v in td.items() if k != "enabled"},
                                         enabled=td["enabled"]),
        operation=Operation(rpm=f(op["rpm"]), wob=f(op["wob"]), condition=op["condition"],
                            spin_up=float(op["spin_up"])),
        bit=Bit(static_torque=f(bit["static_torque"]), torque_per_wob=f(bit["torque_per_wob"]),
                sliding_ratio=f(bit["sliding_ratio"]),
                stribeck_lambda=f(bit["stribeck_lambda"]), model=bit["model"]),
        cross_coupling=CrossCoupling(kxy=f(c["cross_coupling"]["kxy"]),
                                     points=tuple(c["cross_coupling"]["points"])),
        unbalance=Unbalance(eccentricity=f(ub["eccentricity"]), mass=f(ub_mass), point=ub["point"]),
        lumped_masses=tuple(Lumped(mass=f(m["mass"]), polar_inertia=f(m["polar_inertia"]),
                                   diametral_inertia=f(m["diametral_inertia"]), point=m["point"])
                            for m in c["lumped_masses"]),
        springs=tuple(Spring(k=f(s["k"]), kxy=f(s["kxy"]), c=f(s["c"]), point=s["point"]) for s in c["springs"]),
        simulation=Simulation(**c["simulation"]),
        smoothing=Smoothing(**{k: f(v) for k, v in c["smoothing"].items()}),
        gravity=f(c["gravity"]),
        points=tuple(sorted(node_of_points(c).items())),
        lateral_pins=tuple(c["supports"]["lateral_pins"]),
        bit_axial_fixed=c["supports"]["bit_axial_fixed"],
        name=c["name"],
    )


def load_case(source: str | Path, overrides: tuple[str, ...] | list[str] = ()) -> Case:
    """Load a built-in case by name, or a TOML file by path, as a `Case` pytree.

    ```python
    case = drilljax.load_case("rob", ["impactors.clearance=0.02"])
    ```
    """
    return build(load_case_dict(source, overrides))
