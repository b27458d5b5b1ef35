"""Impactor stations placed by depth: interpolation by the beam's shape functions, depth as a
differentiable design parameter, the slug and damper geometry against hand calculations, and
designs that do not fit refused in one line."""

import math

import equinox as eqx
import jax
import numpy as np
import pytest
import tomli_w
from scipy.special import ellipe, ellipk

import drilljax
from drilljax.analysis.convergence import study
from drilljax.cli.main import main
from drilljax.io.casefile import read_case_dict, resolve
from drilljax.model.assembly import assemble, free_dofs
from drilljax.model.build import build
from drilljax.model.sections import area, second_moment, shear_coefficient, shear_modulus
from drilljax.model.stations import V, station_rows
from drilljax.simulation.dynamics import build_vector_field
from drilljax.simulation.metrics import rms_radius

L, OD, ID, E, NU, RHO = 6.0, 0.15, 0.075, 2.1e11, 0.3, 8000.0


def shaft(offsets, elements=6, geometry="paper"):
    """A simply supported steel shaft without gravity, carrying paper impactors of negligible mass
    at `offsets` (so that only their interpolation is under test)."""
    raw = dict(name="shaft", gravity=0.0, operation=dict(condition="da", rpm=0.0),
               sections=dict(shaft=dict(length=L, outer_diameter=OD, inner_diameter=ID, elements=elements,
                                        density=RHO, youngs_modulus=E, poisson_ratio=NU)),
               impactors=dict(geometry=geometry, min_spacing=0.0,
                              stations=[dict(section="shaft", offset=x, mass=1e-6) for x in offsets]),
               torsional_damper=dict(geometry="paper", mass=0.0, enabled=False), cross_coupling=dict(points=[]),
               supports=dict(lateral_pins=["B"]))
    return build(resolve(raw))


def timoshenko_centre_load(x, P=1.0e4):
    """Deflection (m) at `x <= L/2` of a simply supported Timoshenko beam under `P` (N) at mid-span:
    bending ``P x (3 L^2 - 4 x^2) / (48 E I)`` plus shear ``P x / (2 kappa G A)``."""
    I, A = second_moment(OD, ID), area(OD, ID)
    kGA = shear_coefficient(OD, ID, NU) * shear_modulus(E, NU) * A
    return P * x * (3 * L**2 - 4 * x**2) / (48 * E * I) + P * x / (2 * kGA)


def test_a_station_between_nodes_reads_the_exact_deflection():
    """The Timoshenko shape functions are exact for a uniform beam loaded at its nodes, so a station
    anywhere in an element reads the exact static deflection: a mid-span load on a 6-element shaft,
    read at stations on and between nodes, against the closed form."""
    xs = [0.3, 0.75, 1.0, 1.6, 2.0, 2.45, 3.0]
    case = shaft(xs)
    K = np.asarray(assemble(case)["stiffness"])
    free = free_dofs(case)
    f = np.zeros(K.shape[0])
    f[6 * 3 + V] = 1.0e4  # node 3 of 6: mid-span
    u = np.zeros(K.shape[0])
    u[free] = np.linalg.solve(K[np.ix_(free, free)], f[free])
    read = np.asarray(station_rows(case).lateral) @ u
    np.testing.assert_allclose(read, [timoshenko_centre_load(x) for x in xs], rtol=1e-9)


def test_interpolation_is_continuous_across_a_node_and_exact_on_it():
    """Just above and just below a node the rows agree (the interpolation is continuous), and on it
    they are the node's own: 1 at its v (or twist) DOF and nothing elsewhere."""
    eps = 1e-9
    below, on, above = (station_rows(shaft([x])) for x in (2.0 - eps, 2.0, 2.0 + eps))
    for rows in (below, above):
        np.testing.assert_allclose(np.asarray(rows.lateral), np.asarray(on.lateral), atol=1e-8)
        np.testing.assert_allclose(np.asarray(rows.twist), np.asarray(on.twist), atol=1e-8)
    lat, tw = np.asarray(on.lateral[0]), np.asarray(on.twist[0])
    assert lat[6 * 2 + V] == 1.0 and np.count_nonzero(lat) == 1
    assert tw[6 * 2 + 3] == 1.0 and np.count_nonzero(tw) == 1


def test_station_weights_split_between_the_nodes_around_them():
    """A station's weight goes to the two nodes of its element in the ratio of the axial shape
    functions, so its moment about any point is kept: the axial tension at the top equals the
    total weight, and the share below a station is the weight below it."""
    rows = np.asarray(station_rows(shaft([0.25, 3.0, 5.5])).axial)
    np.testing.assert_allclose(rows.sum(axis=1), 1.0, rtol=1e-14)
    depths = np.arange(7) * 1.0
    np.testing.assert_allclose(rows @ depths, [0.25, 3.0, 5.5], rtol=1e-14)


def _riding(offset, case):
    """Mean whirl radius at D over the last 0.1 s of a 0.3 s run from the wall-riding start, with
    station 4 moved to `offset` (m below the top of the collar)."""
    case = eqx.tree_at(lambda c: c.impactors.offsets, case, case.impactors.offsets.at[3].set(offset))
    r = drilljax.simulate(case, window_only=True)
    return rms_radius(case, r, "D")


@pytest.fixture(scope="module")
def riding_case():
    return drilljax.load_case("rob", ["simulation.start='riding'", "simulation.duration=0.3", "simulation.window=0.1",
                                      "simulation.lateral_modes=8", "simulation.torsional_modes=2",
                                      "simulation.rtol=1e-9", "simulation.atol=1e-12"])


def test_gradient_with_respect_to_a_station_depth_matches_finite_differences(riding_case):
    """The impactors ride their walls (no impacts, a smooth response): the gradient of the whirl at D
    with respect to where station 4 sits (6.4 m, between nodes) matches central differences."""
    f = jax.jit(lambda x: _riding(x, riding_case))
    x0, h = 6.4, 3e-3  # a step where the differences' truncation and round-off are both small
    g = float(jax.grad(f)(x0))
    fd = (float(f(x0 + h)) - float(f(x0 - h))) / (2 * h)
    assert abs(g) > 0
    assert g == pytest.approx(fd, rel=1e-5)


def _qk_by_hand(b_over_a):
    """Goldsmith's q_k by scipy's elliptic integrals: solve B/A = (E/(1-m) - K)/(K - E) for m."""
    from scipy.optimize import brentq

    r = max(b_over_a, 1 / b_over_a)
    m = brentq(lambda m: (ellipe(m) / (1 - m) - ellipk(m)) / (ellipk(m) - ellipe(m)) - r, 1e-12, 1 - 1e-15)
    K, Ee = ellipk(m), ellipe(m)
    return math.sqrt((1 + r) * (K - Ee) / m) / (2 * K**1.5)


def raw_case(name="rob"):
    """The raw case dict of a built-in case, the paper's impactors and damper taken out."""
    raw = read_case_dict(name)
    raw["impactors"] = {k: v for k, v in raw["impactors"].items() if k not in ("stations", "geometry")}
    raw["torsional_damper"] = {k: v for k, v in raw["torsional_damper"].items()
                               if k not in ("geometry", "mass", "inertia", "friction_radius")}
    return raw


def test_slug_geometry_matches_hand_calculations():
    """A steel slug in the 150 mm collar, 10 mm clearance, 12.5 mm least wall, given by its length:
    R2 = 75 - 12.5 = 62.5 mm, R1 = 52.5 mm; mass, polar inertia, cup length and Hertz stiffness
    (crown 0.5 m along the axis, the cup straight) by hand."""
    raw = raw_case()
    raw["impactors"]["stations"] = [dict(section="drill_collar", offset=7.5, length=0.6, bore=0.01)]
    case = build(resolve(raw))
    imp = case.impactors
    r1, r2, b, rho, length = 0.0525, 0.0625, 0.01, 7850.0, 0.6
    m = rho * math.pi * (r1**2 - b**2) * length
    assert imp.geometry == "slug"
    assert float(imp.radius[0]) == pytest.approx(r1, rel=1e-14)
    assert float(imp.housing_radius[0]) == pytest.approx(r2, rel=1e-14)
    assert float(imp.masses[0]) == pytest.approx(m, rel=1e-12)
    assert float(imp.polar_inertia[0]) == pytest.approx(0.5 * m * (r1**2 + b**2), rel=1e-12)
    assert float(imp.lengths[0]) == pytest.approx(length, rel=1e-12)
    A, B = 0.5 * (1 / r1 - 1 / r2), 0.5 / 0.5
    compliance = 2 * (1 - NU**2) / (math.pi * E)  # delta_1 + delta_2, the same steel both sides
    k = (4 / 3) * _qk_by_hand(B / A) / (compliance * math.sqrt(A + B))
    vf = build_vector_field(case)
    assert float(vf.k_contact[0]) == pytest.approx(k, rel=1e-9)
    assert float(vf.r_impactor[0]) == pytest.approx(r1) and float(vf.r_housing[0]) == pytest.approx(r2)


@pytest.mark.parametrize("bore", [0.0, 0.02])
def test_cylinder_damper_matches_hand_calculations_and_table_1(bore):
    """A steel (8000 kg/m^3) cylinder 2.5 m long of radius 60 mm is Table 1's damper: 226 kg and
    0.41 kg m^2, and a flat support face under uniform pressure has friction radius 2/3 of 60 mm,
    the paper's 40 mm; with a bore the annular formulas."""
    raw = raw_case("da")
    raw["torsional_damper"].update(radius=0.06, density=8000.0, bore=bore)
    td = resolve(raw)["torsional_damper"]
    r, length = 0.06, 2.5
    m = 8000 * math.pi * (r**2 - bore**2) * length
    assert td["mass"] == pytest.approx(m, rel=1e-12)
    assert td["inertia"] == pytest.approx(0.5 * m * (r**2 + bore**2), rel=1e-12)
    assert td["friction_radius"] == pytest.approx(2 / 3 * (r**3 - bore**3) / (r**2 - bore**2), rel=1e-12)
    if bore == 0:
        assert (round(td["mass"], 1), round(td["inertia"], 3)) == (226.2, 0.407)
        assert td["friction_radius"] == pytest.approx(0.04, rel=1e-12)


# --- designs that cannot be built, and old case files ------------------------------------------------

def _slug_rob(**station):
    raw = raw_case()
    raw["impactors"]["stations"] = [dict(section="drill_collar", offset=3.0, mass=30.0),
                                    {**dict(section="drill_collar", offset=9.0, mass=30.0), **station}]
    return raw


def _paper_stations(*offsets):
    raw = read_case_dict("rob")
    raw["impactors"]["stations"] = [dict(section="drill_collar", offset=x, mass=31.8) for x in offsets]
    return raw


def _damper(**td):
    raw = raw_case("da")
    raw["impactors"]["stations"] = [dict(section="drill_collar", offset=3.0, mass=30.0)]
    raw["torsional_damper"].update(td)
    return raw


BAD = [
    (_paper_stations(1.5, 16.0), "impactors.stations[1].offset", "beyond"),
    (_paper_stations(1.5, 14.97), "impactors.stations[1].offset", "reaches beyond the section"),
    (_paper_stations(1.5, 1.6), "impactors.stations[1].offset", "min_spacing"),
    (_paper_stations(3.0, 1.5), "impactors.stations[1].offset", "top to bottom"),
    (_paper_stations(-1.0), "impactors.stations[0].offset", "must not be negative"),
    (_slug_rob(radius=0.06), "impactors.stations[1]", "min_wall"),  # R2 = 70 mm: 5 mm of wall
    (_slug_rob(clearance=0.07), "impactors.stations[1].radius", "leaves no slug"),
    (_slug_rob(bore=0.06), "impactors.stations[1].bore", "not smaller"),
    (_slug_rob(mass=float("nan")), "impactors.stations[1].mass", "finite"),
    (_slug_rob(crown_radius=-0.5), "impactors.stations[1].crown_radius", "positive"),
    (_slug_rob(length=0.5), "impactors.stations[1]", "mass or its length"),
    (_slug_rob(section="drill_pipe_x"), "impactors.stations[1].section", "no section"),
    (_slug_rob(depth=3.0), "impactors.stations[1].depth", "unknown key"),
    (_damper(radius=0.07), "torsional_damper.radius", "min_wall"),
    (_damper(length=16.0), "torsional_damper.length", "above the section"),
    (_damper(offset=4.0), "impactors.stations[0].offset", "overlaps the torsional damper"),
    (_damper(mass=300.0), "torsional_damper.mass", "contradicts"),
    (_damper(bore=0.07), "torsional_damper.bore", "not smaller"),
]


@pytest.mark.parametrize("raw,key,what", BAD, ids=[f"{k}:{w}" for _, k, w in BAD])
def test_a_design_that_cannot_be_built_is_refused_in_one_line(raw, key, what, tmp_path, capsys):
    """In a case file, each such design is one line naming the station (or damper) and the
    dimension, exit 2, and nothing written."""
    path = tmp_path / "bad.toml"
    path.write_text(tomli_w.dumps(raw))
    out = tmp_path / "run"
    rc = main(["simulate", str(path), "--out", str(out)])
    stdout, err = capsys.readouterr()
    assert rc == 2 and stdout == "" and not out.exists()
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("drilljax: error: "), err
    assert key in lines[0] and what in lines[0], lines[0]


def test_an_old_case_file_with_masses_per_node_says_how_to_write_it_now(tmp_path, capsys):
    """``impactors.masses`` without stations (the former one-impactor-per-node layout): one line
    saying to place them by depth, as the built-in cases do."""
    raw = read_case_dict("rob")
    del raw["impactors"]["stations"]
    raw["impactors"]["masses"] = [31.8] * 9
    path = tmp_path / "old.toml"
    path.write_text(tomli_w.dumps(raw))
    rc = main(["modes", str(path)])
    _, err = capsys.readouterr()
    assert rc == 2 and len(err.splitlines()) == 1
    assert "impactors.masses" in err and "[[impactors.stations]]" in err


def test_stations_take_the_tables_values_unless_they_set_their_own():
    raw = _slug_rob(clearance=0.005, friction=0.2)
    imp = build(resolve(raw)).impactors
    np.testing.assert_array_equal(np.asarray(imp.clearance), [0.010, 0.005])
    np.testing.assert_array_equal(np.asarray(imp.friction), [0.4, 0.2])
    # a table value replaced in the built case sets every station's
    both = drilljax.replace(build(resolve(raw)), "impactors.clearance", 0.008)
    np.testing.assert_array_equal(np.asarray(both.impactors.clearance), [0.008, 0.008])
    # and the masses and depths of all stations can be set at once
    case = drilljax.load_case("rob", ["impactors.offsets=[1, 2.5, 4, 5.5, 7, 8.5, 10, 11.5, 13]"])
    np.testing.assert_array_equal(np.asarray(case.impactors.offsets), [1, 2.5, 4, 5.5, 7, 8.5, 10, 11.5, 13])
    assert case.impactors.nodes == (-1,) * 9


# --- a fixed design on two meshes ----------------------------------------------------------------------

BETWEEN = "impactors.offsets=[1.2, 2.9, 4.4, 6.1, 7.3, 8.8, 10.6, 12.2, 13.6]"  # no station on a node of either mesh


@pytest.mark.parametrize("source,overrides", [
    ("rob", ()),
    ("rob", (BETWEEN,)),
    ("da", ("operation.spin_up=1.0",)),
], ids=["rob", "rob-between-nodes", "da-spun-up"])
def test_a_fixed_design_does_not_depend_on_the_mesh(source, overrides):
    """Every section's mesh doubled, the stations (and the damper) where they were: the summary
    metrics (whirl at B, C, D; bit speed extremes) move by less than 1 %."""
    rows = study(source, ("simulation.duration=4.0", "simulation.window=1.0", *overrides), which=("mesh x 2",))
    assert rows[1]["refinement"] == "mesh x 2" and rows[1]["metrics"].keys() == rows[0]["metrics"].keys()
    assert rows[1]["max_rel_change"] < 0.01, rows[1]


@pytest.mark.parametrize("name", ["rob", "da", "da-long"])
def test_the_paper_cases_keep_one_impactor_per_element_of_the_paper_mesh(name):
    """The paper's layout: one station on every interior node of its 10-element collar, so that
    the paper's cases give the numbers they gave when impactors were tied to the mesh."""
    from drilljax.model.assembly import collar_interior_nodes

    case = drilljax.load_case(name)
    assert case.collar.elements == 10 and case.impactors.geometry == "paper"
    assert case.impactors.nodes == tuple(int(n) for n in collar_interior_nodes(case))
