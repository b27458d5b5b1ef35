"""Impactor stations of a case file: where each impactor sits, what it is, and whether it fits.

A station is a depth in a named section (``[[impactors.stations]]``: `section`, `offset`) and
the impactor it holds: its mass (or, for a slug, its length) and any of the `[impactors]`
table's values that it sets for itself. The mesh (`sections.NAME.elements`) is a choice of
discretisation only: a station between nodes acts through the beam element's shape
functions (`drilljax.model.stations`). Plain Python, so that a design that does not fit is
answered before JAX loads; the same geometry in JAX, differentiable, is
`drilljax.model.case.Impactors` (its properties).

Checks (each a one-line `CaseError` naming the station and the dimension):

- every station lies in its section and its cup inside it (centre +- half the cup length);
- stations are listed top to bottom, and two cups leave `min_spacing` of collar between them;
- ``slug``: the cup (radius ``R2 = radius + clearance``) leaves at least `min_wall` of the
  section's wall, the bore is smaller than the slug, and the slug has a positive radius.
"""

from __future__ import annotations

import math

from drilljax.errors import CaseError
from drilljax.io.schema import SCHEMA, STATION
from drilljax.io.values import check_table

PAPER_RADIUS = 0.05  # m, R1 of the reference paper's spherical impactor (Table 1)
OWN = ("clearance", "friction", "alpha", "radius", "bore", "crown_radius", "density", "youngs_modulus",
       "poisson_ratio")  # what a station may set for itself; the rest is the table's


def station_value(imp: dict, station: dict, key: str):
    """The value of `key` for one station: its own if it sets it, else the `[impactors]` table's."""
    v = station.get(key)
    return imp[key] if v is None else v


def slug_radius(imp: dict, station: dict, section: dict) -> float:
    """R1 (m) of a station's impactor: given, or for a slug the largest whose cup leaves `min_wall`."""
    r = station_value(imp, station, "radius")
    if r is not None:
        return r
    if imp["geometry"] == "paper":
        return PAPER_RADIUS
    return 0.5 * section["outer_diameter"] - imp["min_wall"] - station_value(imp, station, "clearance")


def slug_area(imp: dict, station: dict, section: dict) -> float:
    """Cross-section (m^2) of a slug: ``pi (R1^2 - bore^2)``."""
    return math.pi * (slug_radius(imp, station, section) ** 2 - station_value(imp, station, "bore") ** 2)


def cup_length(imp: dict, station: dict, section: dict) -> float:
    """Axial length (m) of a station's cup: the slug's length, or the sphere's diameter (`paper`)."""
    if imp["geometry"] == "paper":
        return 2.0 * slug_radius(imp, station, section)
    if station.get("length") is not None:
        return station["length"]
    return station["mass"] / (station_value(imp, station, "density") * slug_area(imp, station, section))


def _check_geometry(key: str, imp: dict, st: dict, sec_name: str, sec: dict) -> None:
    if imp["geometry"] == "paper":
        if st.get("length") is not None:
            raise CaseError(f"{key}.length: a `paper` impactor is a sphere of given mass; give its mass "
                            "(or set impactors.geometry = 'slug')")
        if st.get("mass") is None:
            raise CaseError(f"{key}.mass: missing (a `paper` impactor is given by its mass)")
        return
    if (st.get("mass") is None) == (st.get("length") is None):
        raise CaseError(f"{key}: give the slug's mass or its length (one of them)")
    c = station_value(imp, st, "clearance")
    r1 = slug_radius(imp, st, sec)
    outer = 0.5 * sec["outer_diameter"]
    if not r1 > 0:
        raise CaseError(f"{key}.radius: a clearance of {c} m leaves no slug in {sec_name} (outer radius "
                        f"{outer} m, impactors.min_wall {imp['min_wall']} m)")
    bore = station_value(imp, st, "bore")
    if not bore < r1:
        raise CaseError(f"{key}.bore: {bore} m is not smaller than the slug's radius {r1:.6g} m")
    wall = outer - (r1 + c)
    if wall < imp["min_wall"] * (1.0 - 1e-12):
        raise CaseError(f"{key}: the cup (radius {r1 + c:.6g} m = radius + clearance) leaves {wall:.6g} m of "
                        f"{sec_name}'s wall (outer radius {outer} m), less than impactors.min_wall = "
                        f"{imp['min_wall']} m")


def resolve_impactors(raw: dict, sections: dict) -> dict:
    """The checked `[impactors]` table with its resolved `stations` (a list of dicts, top to bottom) and
    `masses`, each station's mass (kg; a slug's from its length where the station gives that)."""
    if not isinstance(raw, dict):
        raise CaseError("impactors: must be a table")
    stations = raw.get("stations", [])
    imp = check_table("impactors", SCHEMA["impactors"], {k: v for k, v in raw.items() if k != "stations"})
    if not isinstance(stations, list) or not all(isinstance(s, dict) for s in stations):
        raise CaseError("impactors.stations: must be an array of tables ([[impactors.stations]])")
    out = []
    for i, st in enumerate(stations):
        key = f"impactors.stations[{i}]"
        s = check_table(key, STATION, st)
        for k in ("section", "offset"):
            if s[k] is None:
                raise CaseError(f"{key}.{k}: missing")
        out.append(s)
    offsets = imp.pop("offsets")
    masses = imp.pop("masses")
    if offsets is not None and masses is not None and len(offsets) == len(masses) != len(out):
        # a new set of stations, each with the table's values, in the first one's section (or the last section)
        section = out[0]["section"] if out else list(sections)[-1]
        out = [{**{k: None for k in STATION}, "section": section, "offset": x, "mass": m}
               for x, m in zip(offsets, masses, strict=True)]
        masses = None
    if offsets is not None:
        if len(offsets) != len(out):
            raise CaseError(f"impactors.offsets: {len(offsets)} depths for {len(out)} stations; give one per station "
                            "(or impactors.masses as many, for a new set of stations)")
        out = [{**s, "offset": x} for s, x in zip(out, offsets, strict=True)]
    if masses is not None:
        if masses and len(masses) != len(out):
            how = ("impactors sit at stations by depth: write one [[impactors.stations]] (section, offset, mass) "
                   "per impactor, as the built-in cases do (drilljax case show rob)") if not out else \
                f"give one mass per station ({len(out)})"
            raise CaseError(f"impactors.masses: {len(masses)} masses for {len(out)} stations; {how} (or "
                            "impactors.offsets as many, for a new set of stations)")
        out = [{**s, "mass": m, "length": None} for s, m in zip(out, masses, strict=False)]
    depth_of_top, depth = {}, 0.0
    for name, sec in sections.items():
        depth_of_top[name] = depth
        depth += sec["length"]
    cups = []
    for i, s in enumerate(out):
        key = f"impactors.stations[{i}]"
        sec = sections.get(s["section"])
        if sec is None:
            raise CaseError(f"{key}.section: no section named {s['section']!r}")
        if s["offset"] > sec["length"]:
            raise CaseError(f"{key}.offset: {s['offset']} m is beyond {s['section']}'s length {sec['length']} m")
        _check_geometry(key, imp, s, s["section"], sec)
        half = 0.5 * cup_length(imp, s, sec)
        if s["offset"] - half < 0 or s["offset"] + half > sec["length"]:
            raise CaseError(f"{key}.offset: the cup ({2 * half:.6g} m long, centred {s['offset']} m below the top "
                            f"of {s['section']}) reaches beyond the section (0 to {sec['length']} m)")
        top = depth_of_top[s["section"]] + s["offset"]
        if cups:
            j, prev_top, prev_half = cups[-1]
            if top < prev_top:
                raise CaseError(f"{key}.offset: the station lies above impactors.stations[{j}]; list the stations "
                                "top to bottom")
            gap = (top - half) - (prev_top + prev_half)
            if gap < imp["min_spacing"] - 1e-12:
                raise CaseError(f"{key}.offset: its cup is {gap:.6g} m below that of impactors.stations[{j}], less "
                                f"than impactors.min_spacing = {imp['min_spacing']} m")
        cups.append((i, top, half))
    imp["stations"] = out
    imp["masses"] = [station_mass(imp, st, sections[st["section"]]) for st in out]
    return imp


def station_mass(imp: dict, station: dict, section: dict) -> float:
    """The mass (kg) of a station's impactor: given, or a slug's from its length."""
    if station.get("mass") is not None:
        return station["mass"]
    return station["length"] * station_value(imp, station, "density") * slug_area(imp, station, section)
