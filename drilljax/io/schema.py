"""The case-file schema: every key, its type, unit, default, bounds and meaning.

One table drives parsing, validation, the defaults and the generated key
reference (`docs/case-reference.md`), so they cannot drift apart.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

STARTS = ("rest", "rotating", "straight", "riding")  # `simulation.start`: `drilljax.simulation.starts.initial_state`
BIT_MODELS = ("coulomb", "stribeck", "none")  # `bit.model`: `drilljax.physics.bit.bit_torque`, `Bit.law`
DAMPING_LAWS = ("relative_velocity", "normal")  # `impactors.damping_along`: `drilljax.physics.contact.impact_forces`
IMPACTOR_GEOMETRIES = ("slug", "paper")  # `impactors.geometry`: `drilljax.io.stations`, `drilljax.model.case.Impactors`
DAMPER_GEOMETRIES = ("cylinder", "paper")  # `torsional_damper.geometry`: `drilljax.io.damper`


@dataclass(frozen=True)
class Key:
    kind: str  # "float" | "int" | "str" | "bool" | "floats" | "strs" | "choice"
    unit: str
    doc: str
    default: object = None
    check: str | None = None  # "positive" | "nonnegative" | "fraction" | "tolerance" | "poisson" | None
    choices: tuple[str, ...] = ()
    # Fixed when the case is built: a static field of the `Case` pytree (it shapes the compiled
    # program), so `drilljax sweep --grid` and `drilljax.replace` cannot vary it.
    static: bool = False


SECTION = {
    "length": Key("float", "m", "Length of the section.", None, "positive"),
    "outer_diameter": Key("float", "m", "Outer diameter.", None, "positive"),
    "inner_diameter": Key("float", "m", "Inner (bore) diameter, smaller than the outer.", None, "nonnegative"),
    "elements": Key("int", "-", "Number of Timoshenko beam elements.", None, "positive"),
    "density": Key("float", "kg/m^3", "Material density.", 8000.0, "positive"),
    "youngs_modulus": Key("float", "Pa", "Young's modulus.", 2.1e11, "positive"),
    "poisson_ratio": Key("float", "-", "Poisson's ratio (0 <= nu < 0.5).", 0.3, "poisson"),
    "lateral_damping": Key("float", "N s/m^2", "Lateral viscous mud damping per unit length.", 0.0, "nonnegative"),
    "torsional_damping": Key("float", "N m s/rad/m", "Torsional viscous mud damping per unit length.", 0.0, "nonnegative"),
}

SCHEMA: dict = {
    "name": Key("str", "-", "Short name of the case.", "case"),
    "description": Key("str", "-", "What the case represents.", ""),
    "gravity": Key("float", "m/s^2", "Gravitational acceleration along the string (down-hole).", 9.81, "nonnegative"),
    "operation": {
        "condition": Key("choice", "-", "`rob`: rotating off bottom, string hanging from the top, collar free. "
                         "`da`: drilling ahead, collar pinned laterally at A and B, bit on bottom.",
                         "rob", choices=("rob", "da")),
        "rpm": Key("float", "rev/min", "Top-drive speed (prescribed at the top node O).", 60.0, "nonnegative"),
        "wob": Key("float", "N", "Weight on bit: compressive reaction at the bit (only in `da`).", 0.0, "nonnegative"),
        "spin_up": Key("float", "s", "Time over which the top drive accelerates from rest to `rpm`, its speed "
                       "following the smoothstep 3x^2 - 2x^3 of x = t / spin_up (needs `simulation.start = "
                       "'rest'`). 0: it turns at `rpm` from t = 0. Metrics compare the bit with `rpm`: let the "
                       "final window start after the spin-up.", 0.0, "nonnegative",
                       static=True),
    },
    "sections": SECTION,  # a table of named sections, top to bottom
    "points": {  # a table of named points, each {section, offset}
        "section": Key("str", "-", "Section in which the point lies."),
        "offset": Key("float", "m", "Distance below the top of that section.", None, "nonnegative", static=True),
    },
    "supports": {
        "lateral_pins": Key("strs", "-", "Named points pinned laterally (y = z = 0), or section names (every node "
                            "of the section: e.g. a long drill pipe whose lateral motion is not modelled). "
                            "Default: none for `rob`, [\"A\", \"B\"] for `da`.", None),
        "bit_axial_fixed": Key("bool", "-", "Bit held axially by the hole bottom. Default: true for `da`.", None),
    },
    "impactors": {
        "enabled": Key("bool", "-", "Whether the impactors are simulated (their weight is always carried).", True),
        "geometry": Key("choice", "-", "`slug`: each impactor is a cylindrical slug (outer radius `radius`, bore "
                        "`bore`, a crowned contact band of axial radius `crown_radius`) in a cylindrical cup of radius "
                        "`radius + clearance` machined into the collar; its mass, polar inertia, Hertz curvatures and "
                        "lever arms follow from those dimensions and `density`, and its cup must fit inside the collar "
                        "with `min_wall` to spare. `paper`: the reference paper's idealisation, a sphere of radius "
                        "`radius` whose mass is given independently (docs/assumptions.md, \"Impactor geometry\").",
                        "slug", choices=IMPACTOR_GEOMETRIES, static=True),
        "masses": Key("floats", "kg", "The stations' masses in order, replacing each station's `mass` (a slug's "
                      "length follows); [] removes every station. Default: the stations' own.", None),
        "offsets": Key("floats", "m", "The stations' depths in order (each below the top of its section), replacing "
                       "each station's `offset`. With `masses` of the same length but not as many as the stations: a new set "
                       "of stations, each with the table's values, in the first station's section. Default: the "
                       "stations' own.", None),
        "clearance": Key("float", "m", "Radial clearance between impactor and cup (a station may set its own).",
                         0.010, "positive"),
        "friction": Key("float", "-", "Sliding friction coefficient impactor/cup (paper: 0.4).", 0.4, "nonnegative"),
        "alpha": Key("float", "s/m", "Hunt-Crossley damping constant (steel 0.1-0.6).", 0.3, "nonnegative"),
        "damping_along": Key("choice", "-", "Direction of the Hunt-Crossley damping force: along the whole "
                             "relative velocity of the centres (the paper's Eqs 10, 13-14) or along the line of "
                             "centres only, on the rate of penetration (`drilljax.physics.contact.impact_forces`).",
                             "relative_velocity", choices=DAMPING_LAWS),
        "radius": Key("float", "m", "Impactor radius R1 (the cup's is R2 = R1 + clearance). `paper`: the sphere's "
                      "(default 0.05); `slug`: the slug's outer radius, default the largest whose cup leaves "
                      "`min_wall` of collar wall: D_collar / 2 - min_wall - clearance.", None, "positive"),
        "bore": Key("float", "m", "`slug`: radius of the slug's through-bore (0: solid).", 0.0, "nonnegative"),
        "crown_radius": Key("float", "m", "`slug`: radius of the crown of the slug's contact band in the axial "
                            "plane, which makes the contact a Hertz point contact (Eq. A1).", 0.5, "positive"),
        "density": Key("float", "kg/m^3", "`slug`: impactor material density (steel 7850; tungsten alloy "
                       "17000-18500).", 7850.0, "positive"),
        "youngs_modulus": Key("float", "Pa", "Impactor Young's modulus (cup: the collar's).", 2.1e11, "positive"),
        "poisson_ratio": Key("float", "-", "Impactor Poisson's ratio.", 0.3, "poisson"),
        "min_wall": Key("float", "m", "`slug`: least collar wall left outside a cup: D_collar / 2 - (radius + "
                        "clearance) must be at least this.", 0.0125, "positive", static=True),
        "min_spacing": Key("float", "m", "Least axial length of collar between two cups (a cup is as long as its "
                           "slug, or 2 radius for `paper`); every cup lies inside its section.", 0.1,
                           "nonnegative", static=True),
    },
    "torsional_damper": {
        "enabled": Key("bool", "-", "Whether the torsional damper is fitted (its weight is always carried).", True),
        "geometry": Key("choice", "-", "`cylinder`: a steel cylinder (`length`, `radius`, `bore`, `density`) standing "
                        "on a thrust face at its base inside the collar; its mass, polar inertia and friction radius "
                        "(uniform pressure on the face) follow from those, and it must fit inside its section with "
                        "`min_wall` to spare and clear of every slug's cup. `paper`: `mass`, `inertia` and "
                        "`friction_radius` given as numbers (the reference paper's Table 1).", "cylinder",
                        choices=DAMPER_GEOMETRIES, static=True),
        "section": Key("str", "-", "Section in which the damper sits. Default: the last (the collar).", None, static=True),
        "offset": Key("float", "m", "Depth of the damper's base (its support) below the top of that section; the "
                      "damper's mud damping and support friction act on the string's twist there. Default: the "
                      "section's bottom (the bit B, as in the paper).", None, "nonnegative", static=True),
        "mass": Key("float", "kg", "`paper`: damper mass (default 226), carried by the string at its base; "
                    "`cylinder`: derived.", None, "nonnegative"),
        "inertia": Key("float", "kg m^2", "`paper`: polar moment of inertia J_A (default 0.4); `cylinder`: derived, "
                       "m (radius^2 + bore^2) / 2.", None, "positive"),
        "friction": Key("float", "-", "Friction coefficient mu_A between damper and its support.", 0.002, "nonnegative"),
        "damping": Key("float", "N m s/rad", "Mud damping c_M between damper and collar.", 8.0, "nonnegative"),
        "friction_radius": Key("float", "m", "Radius at which mu_A acts: T_A = mu_A m_A g r_A. `paper`: given "
                               "(default 0.04); `cylinder`: derived, (2/3)(radius^3 - bore^3)/(radius^2 - bore^2), a "
                               "flat annular face under uniform pressure.", None, "positive"),
        "length": Key("float", "m", "`cylinder`: length (Table 1: 2.5-6 m).", 2.5, "positive", static=True),
        "radius": Key("float", "m", "`cylinder`: outer radius; default the largest that leaves `min_wall` of its "
                      "section's wall.", None, "positive", static=True),
        "bore": Key("float", "m", "`cylinder`: radius of a through-bore (0: solid).", 0.0, "nonnegative", static=True),
        "density": Key("float", "kg/m^3", "`cylinder`: material density (Table 1: 8000).", 7850.0, "positive", static=True),
        "min_wall": Key("float", "m", "`cylinder`: least wall of its section left outside the damper's chamber.",
                        0.0125, "positive", static=True),
    },
    "bit": {
        "model": Key("choice", "-", "Torque-on-bit law.", "coulomb", choices=BIT_MODELS),
        "static_torque": Key("float", "N m", "T_stt (Coulomb) or T_S0 (Stribeck).", 1000.0, "nonnegative"),
        "torque_per_wob": Key("float", "m", "Added static torque per newton of WOB: T_stt = static_torque + "
                              "torque_per_wob * wob (e.g. 2/3 mu R_bit for a flat cutting face).", 0.0, "nonnegative"),
        "sliding_ratio": Key("float", "-", "T_sld / T_stt for the Coulomb law (paper: 0.8).", 0.8, "fraction"),
        "stribeck_lambda": Key("float", "s/rad", "Stribeck decay constant lambda in Eq. 22.", 0.02, "nonnegative"),
    },
    "cross_coupling": {
        "kxy": Key("float", "N/m", "Cross-coupled stiffness [[0, kxy], [-kxy, 0]] at each node of `points`.", 0.0),
        "points": Key("strs", "-", "Named points, or section names (every node of the section), where the "
                      "cross-coupled stiffness acts. Default: every collar node, the bit included.",
                      ["drill_collar"]),
    },
    "unbalance": {
        "eccentricity": Key("float", "m", "Mass eccentricity e of the collar (paper: 1-8 mm).", 0.002, "nonnegative"),
        "mass": Key("float", "kg", "Eccentric rotating mass m_D; default: the collar's own mass.", None, "nonnegative"),
        "point": Key("str", "-", "Named point where the unbalance force acts.", "D"),
    },
    "simulation": {
        "duration": Key("float", "s", "Simulated time; its output grid (duration x save_rate) holds at most 1e7 "
                        "samples.", 10.0, "positive"),
        "window": Key("float", "s", "Final window over which summary metrics are taken.", 2.0, "positive"),
        "save_rate": Key("float", "Hz", "Output samples per second.", 1000.0, "positive"),
        "rtol": Key("float", "-", "Relative tolerance of the adaptive step controller, in (0, 1).", 1e-6, "tolerance"),
        "atol": Key("float", "-", "Absolute tolerance (on modal coordinates, m and m/s).", 1e-9, "positive"),
        "max_steps": Key("int", "-", "Step budget; a solve that exhausts it fails with a result code.", 2_000_000, "positive"),
        "solver": Key("choice", "-", "Runge-Kutta scheme (diffrax).", "tsit5", choices=("tsit5", "dopri5", "dopri8", "bosh3")),
        "start": Key("choice", "-", "`rest`: the string and bit start at rest while the top drive turns at "
                      "`operation.rpm` (spud-in; the bit starts stuck), or with `operation.spin_up` at rest too. `rotating`: steady rotation at that "
                      "speed, wound up by the mean mud drag and sliding bit torque, whirling on the linear "
                      "unbalance orbit, each impactor in the middle of its cup and moving with it. `straight`: "
                      "that rotation with the string straight and still laterally, so that the whirl builds "
                      "up from zero. `riding`: that rotation whirling synchronously with every impactor riding "
                      "its wall on the outer side (the linear estimate `drilljax.analysis.steady` starts Newton from).",
                      "rest", choices=STARTS),
        "lateral_modes": Key("int", "-", "Bending modes kept per plane in the reduced model.", 32, "positive"),
        "torsional_modes": Key("int", "-", "Torsional modes kept in the reduced model.", 8, "positive"),
        "stick_threshold": Key("float", "-", "Stick-slip if the bit speed falls below this fraction of the "
                               "top-drive speed in the final window...", 0.1, "nonnegative"),
        "overspeed_threshold": Key("float", "-", "...or rises above this multiple of it.", 1.5, "positive"),
    },
    "smoothing": {
        "gap": Key("float", "m", "Width of the smoothed contact onset max(delta, 0).", 1e-6, "positive"),
        "sliding_speed": Key("float", "m/s", "Width of the smoothed sign of impactor/housing sliding (fine enough that a "
                              "wall-riding whirl's stability has converged: docs/validation.md).", 1e-3, "positive"),
        "angular_speed": Key("float", "rad/s", "Width of the smoothed sign at the bit and the damper support.", 1e-2, "positive"),
        "coulomb_decay": Key("float", "rad/s", "Bit speed over which the Coulomb torque falls from T_stt to T_sld.", 0.1,
                             "positive"),
        "wall_sliding_speed": Key("float", "m/s", "Width of the smoothed sign of the slip of the string (or a "
                                  "stabiliser) over the borehole wall.", 1e-3, "positive"),
    },
    "wall": {
        "hole_diameter": Key("float", "m", "Diameter of the borehole (its gauge; `intervals` may widen or narrow it "
                             "over depths). Not given: no borehole wall (the paper's model).", None, "positive",
                             static=True),
        "sections": Key("strs", "-", "Sections whose every node (both ends) may touch the wall; laterally pinned "
                        "nodes are left out. Default: the last section (the collar).", None, static=True),
        "stiffness": Key("float", "N/m^2", "Contact stiffness per metre of string on the wall (formation and "
                         "string as one linear spring): a node carries it over half of each element beside it "
                         "that is in `sections` (docs/assumptions.md, \"Borehole wall\").", 1.0e8, "positive"),
        "damping": Key("float", "s/m", "Hunt-Crossley damping constant of the wall contact: normal load "
                       "k delta (1 + 1.5 damping delta_rate).", 0.3, "nonnegative"),
        "friction": Key("float", "-", "Coulomb friction coefficient between string and wall.", 0.3, "nonnegative"),
    },
    "lumped_masses": {  # an array of tables
        "point": Key("str", "-", "Named point of attachment."),
        "mass": Key("float", "kg", "Mass.", None, "nonnegative"),
        "polar_inertia": Key("float", "kg m^2", "Polar moment of inertia.", 0.0, "nonnegative"),
        "diametral_inertia": Key("float", "kg m^2", "Diametral moment of inertia.", 0.0, "nonnegative"),
    },
    "springs": {  # an array of tables
        "point": Key("str", "-", "Named point of attachment."),
        "k": Key("float", "N/m", "Direct lateral stiffness to ground.", 0.0, "nonnegative"),
        "kxy": Key("float", "N/m", "Cross-coupled stiffness [[0, kxy], [-kxy, 0]].", 0.0),
        "c": Key("float", "N s/m", "Direct lateral damping to ground.", 0.0, "nonnegative"),
    },
    "stabilisers": {  # an array of tables
        "point": Key("str", "-", "Named point (a node) where the stabiliser sits; not a laterally pinned one."),
        "clearance": Key("float", "m", "Radial clearance between its blades and the hole: (hole diameter - blade "
                         "diameter) / 2 (0: full gauge; 1/32-1/8 in under gauge is 0.4-1.6 mm).", 0.0016,
                         "nonnegative"),
        "length": Key("float", "m", "Length of the blades' contact with the wall.", 0.4, "positive"),
        "stiffness": Key("float", "N/m", "Contact stiffness of the blades on the wall. Default: wall.stiffness x "
                         "length.", None, "positive"),
        "damping": Key("float", "s/m", "Hunt-Crossley damping constant. Default: wall.damping.", None, "nonnegative"),
        "friction": Key("float", "-", "Friction coefficient blades/wall. Default: wall.friction.", None,
                        "nonnegative"),
    },
}

# A depth interval of the hole with its own diameter (`[[wall.intervals]]`: a washout, an
# under-gauge stretch).
INTERVAL = {
    "section": Key("str", "-", "Section in which the interval lies."),
    "top": Key("float", "m", "Depth of the interval's top below the top of that section.", None, "nonnegative"),
    "bottom": Key("float", "m", "Depth of its bottom below the top of that section (> top).", None, "nonnegative"),
    "diameter": Key("float", "m", "Hole diameter over the interval.", None, "positive"),
}

# One impactor station (`[[impactors.stations]]`): where it sits, and what it holds. A key left out
# takes the `[impactors]` table's value.
STATION = {
    "section": Key("str", "-", "Section in which the station lies."),
    "offset": Key("float", "m", "Depth of the station's centre below the top of that section.", None, "nonnegative"),
    "mass": Key("float", "kg", "Impactor mass (`paper`), or the slug's, which sets its length (`slug`); give "
                "this or `length`.", None, "positive"),
    "length": Key("float", "m", "`slug`: slug length, which sets its mass; give this or `mass`.", None, "positive"),
    **{k: SCHEMA["impactors"][k] for k in ("clearance", "friction", "alpha", "radius", "bore", "crown_radius",
                                            "density", "youngs_modulus", "poisson_ratio")},
}
STATION = {k: replace(v, default=None) if k not in ("section", "offset") else v for k, v in STATION.items()}

# Every simulation setting is static: it fixes the output grid, the tolerances or a threshold.
SCHEMA["simulation"] = {k: replace(v, static=True) for k, v in SCHEMA["simulation"].items()}

# Tables whose entries are user-named (sections, points) or listed (arrays of tables).
NAMED_TABLES = ("sections", "points")
ARRAY_TABLES = ("lumped_masses", "springs", "stabilisers")


def reference_markdown() -> str:
    """The key reference (`docs/case-reference.md`), generated from `SCHEMA`."""
    lines = [
        "# Case-file reference",
        "",
        "Generated from `drilljax/io/schema.py` (`python -m drilljax.io.schema > docs/case-reference.md`).",
        "Every command takes a built-in case name or a TOML path, and `--set KEY=VALUE` overrides",
        "(VALUE a TOML literal, e.g. `--set 'impactors.masses=[31.8, 31.8]'`). All values are SI.",
        "",
    ]
    for table, spec in SCHEMA.items():
        if isinstance(spec, Key):
            lines.append(f"- `{table}` ({spec.unit}, default `{spec.default!r}`): {spec.doc}")
            continue
        where = {"sections": "`[sections.NAME]`, one table per section, top to bottom; the last is the collar",
                 "points": "`[points.NAME]`, named points besides the automatic O (top), A (top of the collar), "
                           "B (bottom, the bit) and D (middle of the collar)",
                 "lumped_masses": "`[[lumped_masses]]`, an array of tables",
                 "springs": "`[[springs]]`, an array of tables",
                 "stabilisers": "`[[stabilisers]]`, an array of tables: a short contact of blades with the "
                                "borehole wall (needs `wall.hole_diameter`)"}.get(table, f"`[{table}]`")
        lines += ["", f"## {table}", "", where, "", "| key | unit | default | meaning |", "|---|---|---|---|"]
        for k, s in spec.items():
            default = "required" if s.default is None and table in ("sections", "points", "lumped_masses", "springs") \
                and not (table == "stabilisers" and k in ("stiffness", "damping", "friction")) \
                else ("derived" if s.default is None else f"`{s.default!r}`")
            choices = f" One of: {', '.join(s.choices)}." if s.choices else ""
            lines.append(f"| `{k}` | {s.unit} | {default} | {s.doc}{choices} |")
        if table == "wall":
            lines += ["", "### wall.intervals", "",
                      "`[[wall.intervals]]`, an array of tables: a depth interval whose hole diameter differs from "
                      "`hole_diameter` (a washout, an under-gauge stretch); a node in it takes its diameter.",
                      "", "| key | unit | default | meaning |", "|---|---|---|---|"]
            lines += [f"| `{k}` | {iv.unit} | required | {iv.doc} |" for k, iv in INTERVAL.items()]
        if table == "impactors":
            lines += ["", "### impactors.stations", "",
                      "`[[impactors.stations]]`, an array of tables, top to bottom: one per impactor, placed by "
                      "depth (the mesh need not have a node there). A key left out takes the `[impactors]` table's "
                      "value; a swept or replaced table value (`impactors.clearance`, ...) sets every station's.",
                      "", "| key | unit | default | meaning |", "|---|---|---|---|"]
            for k, st in STATION.items():
                default = "required" if k in ("section", "offset") else "the table's" if k in SCHEMA["impactors"] \
                    else "-"
                lines.append(f"| `{k}` | {st.unit} | {default} | {st.doc} |")
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    print(reference_markdown(), end="")
