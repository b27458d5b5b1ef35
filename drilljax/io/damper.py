"""The torsional damper of a case file: where it sits, what it is made of, and whether it fits.

``cylinder`` (the default): a cylinder of `length`, outer `radius` and `bore` of `density`,
standing on a thrust face at its base (`section`, `offset`) inside a chamber of the string.
Its mass is ``density pi (radius^2 - bore^2) length``, its polar inertia
``mass (radius^2 + bore^2) / 2``, and the support friction acts at the friction radius of a
flat annular face under uniform pressure, ``(2/3)(radius^3 - bore^3)/(radius^2 - bore^2)``
(2/3 of the radius for a solid one). Table 1's damper (226 kg, 0.4 kg m^2, 2.5 m, 8000
kg/m^3) is such a cylinder of radius 0.060 m, whose friction radius is the paper's 0.04 m.
``paper``: mass, inertia and friction radius as numbers. Plain Python (no JAX).

Checks (one-line `CaseError`s): the chamber (the damper's radius) leaves `min_wall` of the
section's wall; the damper (from ``offset - length`` to ``offset``) lies inside its section;
and, when the impactors are slugs, no slug's cup overlaps it.
"""

from __future__ import annotations

import math

from drilljax.errors import CaseError
from drilljax.io.stations import cup_length

PAPER = {"mass": 226.0, "inertia": 0.4, "friction_radius": 0.04}  # Table 1's damper


def resolve_damper(td: dict, sections: dict, impactors: dict) -> dict:
    """The checked `[torsional_damper]` table (from `check_table`) with its section, base offset,
    mass, inertia and friction radius filled in."""
    td = dict(td)
    names = list(sections)
    if td["section"] is None:
        td["section"] = names[-1]
    sec = sections.get(td["section"])
    if sec is None:
        raise CaseError(f"torsional_damper.section: no section named {td['section']!r}")
    if td["offset"] is None:
        td["offset"] = sec["length"]
    if td["offset"] > sec["length"]:
        raise CaseError(f"torsional_damper.offset: {td['offset']} m is beyond {td['section']}'s length "
                        f"{sec['length']} m")
    if td["geometry"] == "paper":
        for k, v in PAPER.items():
            if td[k] is None:
                td[k] = v
        return td
    outer = 0.5 * sec["outer_diameter"]
    r = outer - td["min_wall"] if td["radius"] is None else td["radius"]
    b = td["bore"]
    if not r > 0:
        raise CaseError(f"torsional_damper.min_wall: {td['min_wall']} m leaves no damper in {td['section']} "
                        f"(outer radius {outer} m)")
    if not b < r:
        raise CaseError(f"torsional_damper.bore: {b} m is not smaller than the damper's radius {r:.6g} m")
    if outer - r < td["min_wall"] * (1.0 - 1e-12):
        raise CaseError(f"torsional_damper.radius: {r} m leaves {outer - r:.6g} m of {td['section']}'s wall (outer "
                        f"radius {outer} m), less than torsional_damper.min_wall = {td['min_wall']} m")
    top = td["offset"] - td["length"]
    if top < 0:
        raise CaseError(f"torsional_damper.length: {td['length']} m standing on its base {td['offset']} m below the "
                        f"top of {td['section']} reaches above the section")
    if impactors["geometry"] == "slug":
        for i, st in enumerate(impactors["stations"]):
            if st["section"] != td["section"]:
                continue
            half = 0.5 * cup_length(impactors, st, sections[st["section"]])
            if st["offset"] + half > top and st["offset"] - half < td["offset"]:
                raise CaseError(f"impactors.stations[{i}].offset: its cup ({st['offset'] - half:.6g}-"
                                f"{st['offset'] + half:.6g} m) overlaps the torsional damper ({top:.6g}-"
                                f"{td['offset']:.6g} m in {td['section']})")
    mass = td["density"] * math.pi * (r**2 - b**2) * td["length"]
    derived = {"mass": mass, "inertia": 0.5 * mass * (r**2 + b**2),
               "friction_radius": (2.0 / 3.0) * (r**3 - b**3) / (r**2 - b**2)}
    for k, v in derived.items():  # a written-out resolved case repeats them; anything else is a contradiction
        if td[k] is not None and not math.isclose(td[k], v, rel_tol=1e-9):
            raise CaseError(f"torsional_damper.{k}: {td[k]} contradicts the cylinder's {v:.9g} (geometry = "
                            "'cylinder' derives it from length, radius, bore and density; or set geometry = 'paper')")
    return {**td, **derived, "radius": r}
