"""The borehole wall and stabilisers (`drilljax.physics.wall`, `drilljax.io.wall`): the contact law
against its own potential and friction kinematics, the rolling backward whirl's closed form, the
no-contact run equal to the no-wall run, the energy balance, convergence, differentiability, bad
input, and the built-in cases that use it."""

from __future__ import annotations

import subprocess
import sys

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import drilljax
from drilljax.errors import CaseError
from drilljax.io.casefile import apply_override, load_case_dict, read_case_dict, resolve
from drilljax.model.build import build
from drilljax.physics.wall import rolling_whirl_speed, wall_forces
from drilljax.simulation.audit import dissipation_audit
from drilljax.simulation.dynamics import build_vector_field
from drilljax.simulation.metrics import whirl_rate_ratio
from drilljax.simulation.starts import initial_state
from drilljax.studies.tier.findings.wall import stabilised_rob  # rob in a hole, touching at B's stabiliser only

K, ALPHA, MU, W, WV = 1e8, 0.3, 0.3, 1e-6, 1e-3


def law(pos, vel, spin=10.0, clearance=0.01, radius=0.075, k=K, alpha=ALPHA, mu=MU):
    return wall_forces(jnp.asarray(pos), jnp.asarray(vel), spin, clearance, radius, k, alpha, mu, gap_width=W,
                       speed_width=WV)


def test_the_elastic_force_is_the_gradient_of_the_stored_potential():
    """At rest (no damping, no slip) the wall's force is minus the gradient of its potential
    0.5 k delta_s^2 with respect to the string's position, exactly (smoothing included), and
    k max(delta, 0) once the penetration exceeds the smoothing width."""
    for d in (-3e-6, 0.0, 2e-6, 1e-4):
        pos = jnp.array([0.6, 0.8]) * (0.01 + d)
        f = law(pos, jnp.zeros(2), spin=0.0)
        grad = jax.grad(lambda p: law(p, jnp.zeros(2), spin=0.0).potential)(pos)
        np.testing.assert_allclose(np.asarray(f.force), -np.asarray(grad), rtol=1e-12, atol=1e-18)
    f = law(jnp.array([0.0, 0.0101]), jnp.zeros(2), spin=0.0)
    assert float(f.normal_force) == pytest.approx(K * 1e-4, rel=1e-9)
    np.testing.assert_allclose(np.asarray(f.force), [0.0, -K * 1e-4], rtol=1e-9, atol=1e-9)


def test_far_from_the_wall_nothing_acts():
    f = law(jnp.array([0.005, 0.0]), jnp.array([1.0, 2.0]))
    assert float(jnp.max(jnp.abs(f.force))) == 0.0 and float(f.torque) == 0.0 and float(f.dissipated_power) == 0.0


def test_friction_drives_a_forward_turning_string_backward_and_brakes_its_spin():
    """Touching the wall at +y while turning forward (counter-clockwise), the contact point slides
    along +z over the wall; friction pushes the string along -z (backward, clockwise round the hole)
    and brakes the spin with the torque -R mu N; the power dissipated is mu N times the slip."""
    f = law(jnp.array([0.0101, 0.0]), jnp.zeros(2), spin=10.0)
    n = K * 1e-4
    assert float(f.slip_speed) == pytest.approx(10.0 * 0.075, rel=1e-12)
    np.testing.assert_allclose(np.asarray(f.force), [-n, -MU * n * np.tanh(0.75 / WV)], rtol=1e-9)
    assert float(f.torque) == pytest.approx(-0.075 * MU * n, rel=1e-9)
    assert float(f.dissipated_power) == pytest.approx(MU * n * 0.75, rel=1e-9)


def test_rolling_without_slip_takes_no_friction():
    """A centre moving along -t at spin R / |u|... i.e. whirling backward at -spin R / c: no slip,
    no friction, no dissipation (without normal motion)."""
    c, spin, r = 0.0101, 10.0, 0.075
    whirl = rolling_whirl_speed(spin, r, c)
    f = law(jnp.array([c, 0.0]), jnp.array([0.0, whirl * c]), spin=spin)
    assert abs(float(f.slip_speed)) < 1e-15 and abs(float(f.torque)) < 1e-12
    assert abs(float(f.dissipated_power)) < 1e-12


def test_dissipated_power_is_never_negative():
    key = jax.random.PRNGKey(0)
    pos = 0.0101 * jax.random.normal(key, (2000, 2)) / jnp.sqrt(2.0) + 0.01
    vel = jax.random.normal(jax.random.PRNGKey(1), (2000, 2))
    spin = 20.0 * jax.random.normal(jax.random.PRNGKey(2), (2000,))
    assert float(jnp.min(law(pos, vel, spin=spin).dissipated_power)) >= -1e-9


# --- whole runs ---------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def rolling():
    case = stabilised_rob()
    return case, drilljax.simulate(case)


def test_a_rolling_collar_whirls_backward_at_the_closed_form_speed(rolling):
    """rob at 60 rpm in a hole 10 mm wider (radially) than B's stabiliser (R = 75 mm, 1e9 N/m,
    mu = 0.5): the unbalance's forward whirl reaches the wall and friction turns B into backward
    whirl, rolling on the wall: its mean whirl speed over the last second is -Omega R / c = -7.5
    times the spin to 1.1 % (measured -7.42; the 2 % the closed form is held to). The rest of the
    collar keeps whirling forward (D: +0.98 of the spin)."""
    case, r = rolling
    assert r.ok and case.wall.names == ("B",)
    closed = float(rolling_whirl_speed(1.0, case.wall.radius[0], case.wall.clearance[0]))
    assert closed == pytest.approx(-7.5, rel=1e-12)
    ratio = float(whirl_rate_ratio(case, r, "B"))
    assert ratio == pytest.approx(closed, rel=0.02)
    s = drilljax.summary(case, r)
    assert s["whirl_direction"]["B"] == "backward" and s["backward_whirl_fraction"]["B"] == 1.0
    assert s["whirl_direction"]["D"] == "forward" and s["wall_contact_fraction"]["B"] > 0.5


def test_inside_the_clearance_the_wall_changes_nothing():
    """rob's unbalance orbit (21 mm at B) inside an 8-1/2 in hole (32.9 mm of radial clearance
    round the collar): every output equals the run without a wall to round-off."""
    short = ["simulation.duration=0.5", "simulation.window=0.2", "simulation.lateral_modes=12",
             "simulation.torsional_modes=4"]
    plain = drilljax.load_case("rob", short)
    walled = drilljax.load_case("rob", [*short, "wall.hole_diameter=0.2159"])
    assert walled.wall.count == 11 and plain.wall.count == 0
    a, b = drilljax.simulate(plain), drilljax.simulate(walled)
    assert float(jnp.max(b.outputs["wall_force"])) == 0.0
    rows = [list(b.nodes).index(n) for n in a.nodes]
    for k in ("lateral", "lateral_velocity", "bit_speed", "contact_force", "energy", "dissipated"):
        x, y = np.asarray(a.outputs[k]), np.asarray(b.outputs[k])
        y = y[:, rows] if k.startswith("lateral") else y
        np.testing.assert_allclose(y, x, rtol=1e-13, atol=1e-300)
    assert int(a.steps) == int(b.steps)


def test_the_wall_dissipation_closes_the_energy_balance():
    """No mud, no impactors, no unbalance, the top drive still: a straight string thrown sideways at
    a wall 2 mm away on an orbit strikes it and rubs (its twist moves too). Only the wall dissipates
    (Hunt-Crossley damping and friction), and the mechanical energy, the wall's potential included,
    falls by what it dissipates: 3.5 mJ of the 0.125 J given, to 9.4e-9 (tolerances 1e-9 / 1e-12;
    at the default 1e-6 the integration error, ~1e-6 of the energy exchanged, would dominate)."""
    raw = read_case_dict("rob")
    for o in ("simulation.duration=0.3", "simulation.window=0.1", "operation.rpm=0.0", "impactors.enabled=false",
              "unbalance.eccentricity=0.0", "simulation.start='straight'", "wall.hole_diameter=0.154",
              "simulation.rtol=1e-9", "simulation.atol=1e-12", "wall.damping=3.0",
              *[f"sections.{s}.{k}=0.0" for s in ("drill_pipe", "drill_collar")
                for k in ("lateral_damping", "torsional_damping")]):
        raw = apply_override(raw, o)
    case = build(resolve(raw))
    vf = build_vector_field(case)
    y = initial_state(vf, "straight")
    nl = vf.n_lat
    y0 = eqx.tree_at(lambda s: s.qd, y, y.qd.at[0].set(0.4).at[nl + 1].set(0.3))  # an orbit: it rubs
    a = jax.jit(lambda c, y: dissipation_audit(c, y0=y))(case, y0)
    assert int(a["result"]) == 0
    assert float(a["mud"]) == 0.0 and float(a["contact"]) == 0.0 and float(a["damper"]) == 0.0
    lost = float(a["wall"]) * 0.3
    assert lost > 0.02 * 0.5 * float(y0.qd @ y0.qd)  # the wall takes a good part of what was given
    assert -float(a["energy_change"]) == pytest.approx(lost, rel=5e-8)  # measured 9.4e-9
    assert -float(a["energy_change"]) == pytest.approx(float(a["total"]) * 0.3, rel=5e-8)


RIDE = ["simulation.duration=8.0", "simulation.window=2.0"]


def riding_rob(overrides=()):
    """rob's B pressed on the wall by the unbalance's forward whirl (10 mm of clearance at B's
    stabiliser, 21 mm of orbit without it), without friction and with a well-damped contact
    (alpha = 3 s/m): it rides the wall, in contact throughout the last 2 s of 8."""
    return stabilised_rob([*RIDE, *overrides], clearance=0.010, friction=0.0, stiffness=1e8, wall=dict(damping=3.0))


def _ride_metrics(case):
    r = drilljax.simulate(case)
    s = drilljax.summary(case, r)
    m = np.asarray(r.ts) >= float(r.ts[-1]) - case.simulation.window
    return dict(force=float(np.mean(np.asarray(r.outputs["wall_force"])[m, 0])),
                contact=s["wall_contact_fraction"]["B"], amplitude=s["amplitude_mm"]["B"], rms=s["rms_mm"]["B"])


@pytest.mark.slow
@pytest.mark.parametrize("which", ["tolerance", "mesh", "smoothing"])
def test_wall_metrics_converge(which):
    """Riding the wall (`riding_rob`), the mean wall force at B over the window (1146 N), its
    contact fraction (1.0) and B's whirl radius move by less than 1 % when the tolerances are cut
    tenfold, the mesh doubled, or the smoothing widths (gap and wall slip) halved. Measured: force
    0.11 / 0.06 / 0.10 %, radius 0.03 % at most. (The RMS force, 1191 N, carries a residual
    high-frequency vibration of the pressed collar, std 330 N, and moves by up to 1.1 %.)"""
    refined = {"tolerance": ["simulation.rtol=1e-7", "simulation.atol=1e-10"],
               "mesh": ["sections.drill_collar.elements=20", "sections.drill_pipe.elements=80"],
               "smoothing": ["smoothing.gap=5e-7", "smoothing.wall_sliding_speed=5e-4"]}[which]
    a, b = _ride_metrics(riding_rob()), _ride_metrics(riding_rob(refined))
    assert a["contact"] == 1.0 and b["contact"] == pytest.approx(1.0, abs=0.01)
    for k in ("force", "amplitude", "rms"):
        assert b[k] == pytest.approx(a[k], rel=0.01), k


def test_wall_outputs_differentiate_and_vmap():
    """The energy dissipated while B's stabiliser, pressed 0.2 mm into the wall, springs back off it
    (one smooth contact, 50 ms) is differentiable in the wall's friction and stiffness: AD through
    the solve agrees with central differences to 1.9e-4 and 8.6e-4 (tolerances 1e-9 / 1e-12), and
    the run vmaps over the friction. (Through a run of many impacts the reverse-mode gradient
    diverges, as for the impactors: optimise wall objectives with spsa.)"""
    case = stabilised_rob(["simulation.duration=0.05", "simulation.window=0.02", "simulation.start='straight'",
                           "simulation.rtol=1e-9", "simulation.atol=1e-12"], clearance=0.005, stiffness=1e8,
                          friction=0.3)

    def dissipated(mu, k=2.5e9):
        c = drilljax.replace(drilljax.replace(case, "wall.friction", mu), "wall.stiffness", k)
        vf = build_vector_field(c)
        y = initial_state(vf, "straight")
        row = list(vf.model.nodes).index(c.node("B"))
        y = eqx.tree_at(lambda s: s.q, y, y.q.at[0].set((0.005 + 2e-4) / vf.model.lat_rows[row, 0]))
        return drilljax.simulate(c, y0=y).final.dissipated

    g = float(jax.grad(dissipated)(0.3))
    fd = (float(dissipated(0.3 + 1e-5)) - float(dissipated(0.3 - 1e-5))) / 2e-5
    assert g > 0 and g == pytest.approx(fd, rel=2e-3)
    gk = float(jax.grad(dissipated, argnums=1)(0.3, 2.5e9))
    fdk = (float(dissipated(0.3, 2.5e9 * (1 + 1e-5))) - float(dissipated(0.3, 2.5e9 * (1 - 1e-5)))) / 5e4
    assert gk == pytest.approx(fdk, rel=2e-3)
    many = jax.vmap(dissipated)(jnp.array([0.1, 0.3]))
    assert float(many[1]) == pytest.approx(float(dissipated(0.3)), rel=1e-9)


# --- input ---------------------------------------------------------------------------------------

def _raw(**wall):
    raw = read_case_dict("da")
    raw["wall"] = dict(hole_diameter=0.2, **wall)
    return raw


@pytest.mark.parametrize("change,field", [
    (lambda r: r["wall"].update(hole_diameter=0.14), "wall.hole_diameter"),
    (lambda r: r["wall"].update(stiffness=0.0), "wall.stiffness"),
    (lambda r: r["wall"].update(stiffness=-1e8), "wall.stiffness"),
    (lambda r: r["wall"].update(friction=float("nan")), "wall.friction"),
    (lambda r: r["wall"].update(sections=["collar"]), "wall.sections"),
    (lambda r: r["wall"].update(stifness=1e8), "wall.stifness"),
    (lambda r: r["wall"].update(intervals=[dict(section="drill_collar", top=14.0, bottom=16.0, diameter=0.3)]),
     "wall.intervals[0].bottom"),
    (lambda r: r["wall"].update(intervals=[dict(section="drill_collar", top=5.0, bottom=4.0, diameter=0.3)]),
     "wall.intervals[0].bottom"),
    (lambda r: r["wall"].update(intervals=[dict(section="bha", top=1.0, bottom=2.0, diameter=0.3)]),
     "wall.intervals[0].section"),
    (lambda r: r["wall"].update(intervals=[dict(section="drill_collar", top=5.0, bottom=8.0, diameter=0.14)]),
     "wall.intervals[0].diameter"),
    (lambda r: r.update(stabilisers=[dict(point="C", clearance=-0.001)]), "stabilisers[0].clearance"),
    (lambda r: r.update(stabilisers=[dict(point="Q", clearance=0.001)]), "stabilisers[0].point"),
    (lambda r: r.update(stabilisers=[dict(point="A", clearance=0.001)]), "stabilisers[0].point"),  # pinned in da
    (lambda r: r.update(stabilisers=[dict(point="D", clearance=0.03)]), "stabilisers[0].clearance"),  # blades < body
    (lambda r: r.update(stabilisers=[dict(point="D", clearance=0.001, stiffness=0.0)]), "stabilisers[0].stiffness"),
    (lambda r: r.update(stabilisers=[dict(clearance=0.001)]), "stabilisers[0].point"),
])
def test_bad_wall_input_is_one_line_naming_the_field(change, field):
    raw = _raw()
    change(raw)
    with pytest.raises(CaseError) as e:
        resolve(raw)
    msg = str(e.value)
    assert msg.startswith(field) and "\n" not in msg, msg


def test_a_stabiliser_needs_the_hole():
    raw = read_case_dict("rob")
    raw["stabilisers"] = [dict(point="B", clearance=0.001)]
    with pytest.raises(CaseError, match=r"^stabilisers\[0\]: a stabiliser needs the borehole"):
        resolve(raw)


def test_bad_wall_input_from_the_command_line(tmp_path):
    out = tmp_path / "out"
    p = subprocess.run([sys.executable, "-m", "drilljax.cli", "simulate", "rob", "--set", "wall.hole_diameter=0.1",
                        "--out", str(out)], capture_output=True, text=True)
    assert p.returncode == 2 and len(p.stderr.strip().splitlines()) == 1
    assert "wall.hole_diameter: 0.1 m" in p.stderr and "not wider than the string" in p.stderr
    assert not out.exists()


def test_a_washout_widens_the_hole_over_its_interval():
    raw = _raw(intervals=[dict(section="drill_collar", top=4.5, bottom=7.5, diameter=0.3)])
    case = build(resolve(raw))
    first = case.nodes("drill_collar")[0]
    cl = dict(zip(case.wall.nodes, np.asarray(case.wall.clearance), strict=True))
    assert cl[first + 4] == pytest.approx(0.075, rel=1e-12)  # 6 m: in the washout, (0.3 - 0.15) / 2
    assert cl[first + 3] == pytest.approx(0.075, rel=1e-12)  # 4.5 m: its top
    assert cl[first + 6] == pytest.approx(0.025, rel=1e-12)  # 9 m: gauge, (0.2 - 0.15) / 2
    assert first not in cl and first + 10 not in cl  # A and B are pinned in da


def test_stabiliser_site_and_tributary_lengths():
    """A wall node carries the string over half of each element beside it in the wall's sections;
    a stabiliser's site is its blades: radius the hole's less its clearance, its own length and
    stiffness per metre (stiffness / length)."""
    raw = read_case_dict("rob")
    raw["wall"] = dict(hole_diameter=0.2, stiffness=2e8)
    raw["stabilisers"] = [dict(point="C", clearance=0.002, length=0.5, stiffness=3e8)]
    case = build(resolve(raw))
    w = case.wall
    sites = dict(zip(w.nodes, range(w.count), strict=True))
    top, c = case.node("A"), sites[case.node("C")]
    assert float(w.length[sites[top]]) == pytest.approx(0.75) and float(w.length[sites[top + 2]]) == pytest.approx(1.5)
    assert float(w.length[sites[case.node("B")]]) == pytest.approx(0.75)
    assert w.names[c] == "C" and float(w.radius[c]) == pytest.approx(0.098) and float(w.clearance[c]) == 0.002
    assert float(w.stiffness[c] * w.length[c]) == pytest.approx(3e8)
    vf = build_vector_field(case)
    assert float(vf.wall_k[sites[top + 2]]) == pytest.approx(2e8 * 1.5)


# --- the built-in cases --------------------------------------------------------------------------

def test_the_stabilised_da_replaces_the_pins_by_stabilisers():
    case = drilljax.load_case("da-stabilised")
    assert case.lateral_pins == ()
    named = {n: float(r) for n, r in zip(case.wall.names, case.wall.clearance, strict=True) if n}
    assert set(named) == {"A", "B"}
    assert all(v == pytest.approx(0.0008) for v in named.values())
    assert case.wall.count == 11  # every collar node, A and B as stabilisers


def test_the_bha_case_has_its_documented_dimensions():
    """docs/assumptions.md, "The bha case": linear masses of the API sizes (kg/m), clearances."""
    c = load_case_dict("bha")
    lin = {n: s["density"] * np.pi / 4 * (s["outer_diameter"] ** 2 - s["inner_diameter"] ** 2)
           for n, s in c["sections"].items()}
    assert lin["drill_collar"] == pytest.approx(149.8, abs=0.05)  # 100.6 lb/ft
    assert lin["hwdp"] == pytest.approx(73.4, abs=0.05)  # 49.3 lb/ft
    assert lin["drill_pipe"] == pytest.approx(35.0, abs=0.05)  # 23.52 lb/ft adjusted
    assert sum(s["length"] for s in c["sections"].values()) == pytest.approx(3019.45)
    case = build(c)
    w = case.wall
    cl = {n: float(x) for n, x in zip(w.names, w.clearance, strict=True)}
    assert cl["NB"] == 0.0004 and cl["S1"] == cl["S2"] == 0.0008
    assert float(w.clearance[0]) == pytest.approx((0.2159 - 0.127) / 2)  # the heavy-weight pipe's top node
    assert float(w.clearance[list(w.nodes).index(case.node("D"))]) == pytest.approx((0.2159 - 0.17145) / 2)
    assert "drill_pipe" in case.lateral_pins


def test_a_results_file_carries_the_wall(tmp_path):
    """A run in a hole writes its wall series, labelled by site, and reads back."""
    from drilljax.simulation.results import load_dataset, save_dataset, to_dataset

    case = drilljax.load_case("da-stabilised", ["simulation.duration=0.2", "simulation.window=0.1",
                                                "simulation.lateral_modes=8", "simulation.torsional_modes=2"])
    r = drilljax.simulate(case)
    save_dataset(to_dataset(case, r, "", drilljax.summary(case, r)), tmp_path / "w.nc")
    ds = load_dataset(tmp_path / "w.nc")
    assert ds["wall_force"].attrs["units"] == "N" and ds["wall_force"].shape == (201, 11)
    assert list(ds["wall_site_name"].values[[0, -1]]) == ["A", "B"]
    np.testing.assert_array_equal(ds["wall_force"].values, np.asarray(r.outputs["wall_force"]))


def test_the_readme_wall_example_loads(tmp_path):
    """README, "Your own string": its three-section case with the wall table added is a case in a
    hole, a stabiliser at S1 and the heavy-weight pipe and collars (A and B pinned) on the wall."""
    import re
    from pathlib import Path

    text = (Path(__file__).resolve().parent.parent / "README.md").read_text()
    base, wall = re.findall(r"```toml\n(.*?)```", text, flags=re.S)[:2]
    path = tmp_path / "in-a-hole.toml"
    path.write_text(base + "\n" + wall)
    case = drilljax.load_case(path)
    w = case.wall
    assert "S1" in w.names and float(w.clearance[w.names.index("S1")]) == pytest.approx(0.0008)
    assert case.node("A") not in w.nodes and case.node("B") not in w.nodes
    assert w.count == 10 + 10 - 1  # the heavy-weight pipe's 11 nodes and the collar's 9 interior ones, less A


@pytest.mark.slow
@pytest.mark.parametrize("which", ["tolerance", "smoothing"])
def test_chaotic_wall_statistics_agree_across_refinement(which):
    """rob's collar bouncing in a 166 mm hole (8 mm round it, friction 0.3) is chaotic: its metrics
    are ensemble statistics. Over 12 random starts (2 s, the last 1 s): the mean share of site-time
    in contact (0.3451 +- 0.0032), D's whirl amplitude (8.705 +- 0.014 mm) and D's RMS wall force
    (27.24 +- 0.54 kN).

    - Tolerances / 10 is pure numerics: the ensemble must agree within 3 combined standard
      errors (measured 0.2, 2.1 and 0.2 SE).
    - Halving the smoothing widths also changes the model a little. Its bias is held, as on the
      non-chaotic case, to 1 % of the value on top of the 3 SE. Measured: 0.3387 +- 0.0047
      (1.1 SE), 8.777 +- 0.014 mm (+0.8 %, 3.7 SE: the smoothing's bias shows with 12 starts)
      and 26.53 +- 0.79 kN (0.7 SE).

    With 6 starts the RMS force had looked 2.7 SE apart under tolerance / 10; with 12 starts it
    is 0.2 SE apart."""
    from drilljax.simulation.starts import case_start, start_key

    base = ["simulation.duration=2.0", "simulation.window=1.0", "simulation.lateral_modes=12",
            "simulation.torsional_modes=4", "wall.hole_diameter=0.166"]
    refined = {"tolerance": ["simulation.rtol=1e-7", "simulation.atol=1e-10"],
               "smoothing": ["smoothing.gap=5e-7", "smoothing.wall_sliding_speed=5e-4"]}[which]

    def ensemble(extra):
        c = drilljax.load_case("rob", base + extra)
        rows = []
        for k in range(12):
            s = drilljax.summary(c, drilljax.simulate(c, y0=case_start(c, start_key(0, k))))
            rows.append((s["wall_contact_fraction"]["any"], s["amplitude_mm"]["D"], s["wall_force_rms_n"]["D"]))
        a = np.array(rows)
        return a.mean(0), a.std(0, ddof=1) / np.sqrt(len(a))

    (m0, se0), (m1, se1) = ensemble([]), ensemble(refined)
    assert m0[0] > 0.2  # the collar does bounce on the wall
    bias = {"tolerance": 0.0, "smoothing": 0.01}[which] * np.abs(m0)
    assert np.all(np.abs(m1 - m0) < 3 * np.sqrt(se0**2 + se1**2) + bias), (m0, se0, m1, se1)


def test_a_run_without_impactors_or_wall_writes_a_file_that_reads_back(tmp_path):
    """The series over no impactors and no wall sites are left out, so the file reads back."""
    from drilljax.simulation.results import load_dataset, save_dataset, to_dataset

    case = drilljax.load_case("rob", ["impactors.enabled=false", "simulation.duration=0.2", "simulation.window=0.1",
                                      "simulation.lateral_modes=8", "simulation.torsional_modes=2"])
    r = drilljax.simulate(case)
    save_dataset(to_dataset(case, r, "", drilljax.summary(case, r)), tmp_path / "r.nc")
    ds = load_dataset(tmp_path / "r.nc")
    assert "lateral" in ds and "bit_speed" in ds
    assert not {"contact", "impactor_rel", "wall_force"} & set(ds.data_vars)
