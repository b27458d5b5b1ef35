"""The case pytree of a resolved case dict: the step from a checked case file to the model.

`drilljax.io.casefile` reads, overrides and validates a case in plain Python; `build` turns the
result into the `Case` pytree (JAX arrays for every float leaf), and `load_case` does both.
"""

from __future__ import annotations

from pathlib import Path

import jax.numpy as jnp

from drilljax.io.casefile import check_duration, load_case_dict, node_coordinate, node_of_points
from drilljax.io.schema import BIT_MODELS
from drilljax.io.stations import OWN, slug_radius, station_value
from drilljax.io.wall import wall_sites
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
    Wall,
)
from drilljax.model.sections import area


def _per_site(values):
    """One float64 value per station or site, as a 1-D array (empty for none)."""
    return jnp.asarray(values, dtype=jnp.float64).reshape(-1)


def station_node(c: dict, station: dict) -> int:
    """The node a station sits on (within 1e-9 of an element's length), or -1 between nodes."""
    first, x = node_coordinate(c, station["section"], station["offset"])
    return first + round(x) if abs(x - round(x)) < 1e-9 else -1


def damper_position(c: dict) -> dict:
    """``{node, xi}`` of the torsional damper's base: the element holding it and the fraction along it
    (a base on a node is on that node, ``xi = 0``; the bottom of the string is the last node)."""
    td = c["torsional_damper"]
    first, x = node_coordinate(c, td["section"], td["offset"])
    e = min(int(x + 1e-9), c["sections"][td["section"]]["elements"])
    xi = x - e
    return {"node": first + e, "xi": 0.0 if abs(xi) < 1e-9 else float(xi)}


def impactors(c: dict) -> Impactors:
    """The `Impactors` of a resolved case dict: each station's values (its own or the table's), its
    mass from the table's `masses` (which `resolve` fills from the stations), a slug's radius
    from its cup where the case does not give it."""
    imp, st = c["impactors"], c["impactors"]["stations"]
    sec = [c["sections"][s["section"]] for s in st]
    mass = imp["masses"]  # each station's (`drilljax.io.stations.station_mass`), or as a caller set them
    if len(mass) != len(st):
        raise ValueError(f"impactors.masses: {len(mass)} masses for {len(st)} stations")
    own = {k: _per_site([station_value(imp, s, k) for s in st]) for k in OWN if k != "radius"}
    return Impactors(offsets=_per_site([s["offset"] for s in st]), masses=_per_site(mass),
                     radius=_per_site([slug_radius(imp, s, q) for s, q in zip(st, sec, strict=True)]), **own,
                     sections=tuple(s["section"] for s in st), nodes=tuple(station_node(c, s) for s in st),
                     enabled=imp["enabled"], geometry=imp["geometry"], damping_along=imp["damping_along"])


def wall(c: dict) -> Wall:
    """The `Wall` of a resolved case dict: its contact sites (`drilljax.io.wall.wall_sites`)."""
    sites = wall_sites(c, node_of_points(c))
    return Wall(**{k: _per_site([s[k] for s in sites])
                   for k in ("clearance", "radius", "stiffness", "length", "damping", "friction")},
                nodes=tuple(s["node"] for s in sites), names=tuple(s["name"] for s in sites))


def build(c: dict) -> Case:
    """The `Case` pytree of a resolved case dict (its run's output grid checked by `check_duration`)."""
    check_duration(c["simulation"]["duration"], c["simulation"]["save_rate"])
    f = lambda v: jnp.asarray(v, dtype=jnp.float64)  # noqa: E731
    sections = tuple(
        Section(**{k: f(v) for k, v in s.items() if k != "elements"}, elements=s["elements"], name=name)
        for name, s in c["sections"].items()
    )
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
        impactors=impactors(c),
        torsional_damper=TorsionalDamper(**{k: f(td[k]) for k in ("mass", "inertia", "friction", "damping",
                                                                   "friction_radius")},
                                         enabled=td["enabled"], **damper_position(c),
                                         cylinder=(None if td["geometry"] == "paper" else
                                                   (float(td["density"]), float(td["radius"]), float(td["bore"]))),
                                         section=td["section"], offset=float(td["offset"])),
        operation=Operation(rpm=f(op["rpm"]), wob=f(op["wob"]), condition=op["condition"],
                            spin_up=float(op["spin_up"])),
        bit=Bit(static_torque=f(bit["static_torque"]), torque_per_wob=f(bit["torque_per_wob"]),
                sliding_ratio=f(bit["sliding_ratio"]),
                stribeck_lambda=f(bit["stribeck_lambda"]), law=jnp.asarray(BIT_MODELS.index(bit["model"]))),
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
        wall=wall(c),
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
