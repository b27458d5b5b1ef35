"""The `drilljax` command line (in process through `drilljax.cli.main.main`, and once as the
installed console script) and case-file validation through `drilljax.load_case`."""

import importlib.metadata
import json
import os
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest
import tomli_w

import drilljax
from drilljax.cli.main import main
from drilljax.errors import CaseError

# (--set override, the key the message must name)
BAD_OVERRIDES = [
    ("sections.drill_collar.inner_diameter=0.15", "sections.drill_collar.inner_diameter"),  # id == od
    ("sections.drill_pipe.inner_diameter=0.2", "sections.drill_pipe.inner_diameter"),  # id > od
    ("sections.drill_pipe.length=0", "sections.drill_pipe.length"),
    ("sections.drill_collar.length=-15", "sections.drill_collar.length"),
    ("impactors.masses=[31.8,31.8,31.8,-5.0,31.8,31.8,31.8,31.8,31.8]", "impactors.masses[3]"),
    ("torsional_damper.mass=-226", "torsional_damper.mass"),
    ("sections.drill_pipe.elements=0", "sections.drill_pipe.elements"),
    ("sections.drill_pipe.length=nan", "sections.drill_pipe.length"),
    ("sections.drill_pipe.length=inf", "sections.drill_pipe.length"),
    ("sections.drill_pipe.stiffness=1", "sections.drill_pipe.stiffness"),
    ("no_such_key=1", "no_such_key"),
    ("impactors.masses=[15.9,15.9]", "impactors.masses"),
    ("sections.drill_pipe.elements=2.5", "sections.drill_pipe.elements"),
    ("operation.condition=hovering", "operation.condition"),
    ("supports.lateral_pins=['Z']", "supports.lateral_pins"),
    ("simulation.duration=1e300", "simulation.duration"),  # 1e303 output samples at 1 kHz
    ("simulation.duration=inf", "simulation.duration"),
    ("simulation.rtol=5", "simulation.rtol"),
    ("simulation.rtol=0", "simulation.rtol"),
    ("simulation.window=0.0001", "simulation.window"),  # a window holding a single sample has no metrics
    ("impactors.damping_along='tangent'", "impactors.damping_along"),
]


def run(capsys, *argv):
    rc = main(list(argv))
    out, err = capsys.readouterr()
    return rc, out, err


def assert_one_line_error(rc, out, err, key):
    assert rc == 2
    assert out == ""
    assert "Traceback" not in err
    lines = err.splitlines()
    assert len(lines) == 1 and err.endswith("\n"), err
    assert lines[0].startswith("drilljax: error: ")
    assert key in lines[0]


@pytest.mark.parametrize("override,key", BAD_OVERRIDES)
def test_bad_override_cli(capsys, override, key):
    assert_one_line_error(*run(capsys, "modes", "rob", "--set", override), key)


def test_case_show_checks_what_a_run_checks(capsys):
    assert_one_line_error(*run(capsys, "case", "show", "da", "--set", "simulation.duration=1e300"),
                          "simulation.duration")


@pytest.mark.parametrize("override,key", BAD_OVERRIDES)
def test_bad_override_load_case(override, key):
    with pytest.raises(CaseError) as e:
        drilljax.load_case("rob", [override])
    msg = str(e.value)
    assert "\n" not in msg and msg.startswith(key), msg


def test_unknown_case(capsys):
    assert_one_line_error(*run(capsys, "modes", "no-such-case"), "no-such-case")
    assert_one_line_error(*run(capsys, "case", "show", "no-such-case"), "no-such-case")
    with pytest.raises(CaseError, match="no-such-case: unknown case"):
        drilljax.load_case("no-such-case")


def test_malformed_toml(capsys, tmp_path):
    bad = tmp_path / "broken.toml"
    bad.write_text('name = "broken"\n[sections.pipe\nlength = 10.0\n')
    assert_one_line_error(*run(capsys, "modes", str(bad)), "broken.toml")
    with pytest.raises(CaseError, match="malformed TOML"):
        drilljax.load_case(bad)
    missing = tmp_path / "missing.toml"
    assert_one_line_error(*run(capsys, "modes", str(missing)), "missing.toml")


def test_case_file_that_is_not_text_or_has_bad_points(capsys, tmp_path):
    binary = tmp_path / "binary.toml"
    binary.write_bytes(b"\xff\xfe\x00name = 1\n")
    assert_one_line_error(*run(capsys, "case", "show", str(binary)), "binary.toml: not a UTF-8 text file")
    raw = tomllib.loads(drilljax.to_toml(drilljax.load_case_dict("rob")))
    for points in (5, ["a"]):
        raw["points"] = points
        path = tmp_path / "points.toml"
        path.write_text(tomli_w.dumps(raw))
        assert_one_line_error(*run(capsys, "case", "show", str(path)), "points: must be a table")


def test_a_run_shorter_than_one_output_interval_is_refused(capsys, tmp_path):
    """Its final window would hold one sample: no metrics, so one line, exit 2, nothing written."""
    out = tmp_path / "run"
    for argv in (("simulate", "da", "--duration", "0.0001", "--json", "--out", str(out)),
                 ("simulate", "da", "--duration", "0.2", "--set", "simulation.save_rate=1.0", "--json"),
                 ("sweep", "da", "--grid", "impactors.clearance=0.01,0.02", "--duration", "0.0001",
                  "--out", str(tmp_path / "s.nc"))):
        assert_one_line_error(*run(capsys, *argv), "--duration")
    assert list(tmp_path.iterdir()) == []


def test_invalid_case_file(capsys, tmp_path):
    """A well-formed file with a physical error and one with a missing required key."""
    text = drilljax.to_toml(drilljax.load_case_dict("rob"))
    raw = tomllib.loads(text)
    raw["sections"]["drill_collar"]["outer_diameter"] = 0.05  # below its 0.075 bore
    path = tmp_path / "thin.toml"
    path.write_text(tomli_w.dumps(raw))
    assert_one_line_error(*run(capsys, "modes", str(path)), "sections.drill_collar.inner_diameter")
    del raw["sections"]["drill_collar"]["elements"]
    path.write_text(tomli_w.dumps(raw))
    assert_one_line_error(*run(capsys, "case", "show", str(path)), "sections.drill_collar.elements")


def test_a_window_inside_the_spin_up_is_warned_about(capsys):
    """Metrics read over a window that starts before the top drive is up to speed describe the
    spin-up: `drilljax simulate` says so on stderr (and still prints its JSON)."""
    base = ("simulate", "da", "--set", "impactors.enabled=false", "--set", "simulation.lateral_modes=4",
            "--set", "simulation.torsional_modes=2", "--json", "--no-progress")
    rc, out, err = run(capsys, *base, "--set", "operation.spin_up=1.0", "--duration", "0.5")
    assert rc == 0 and json.loads(out)["steps"] > 0
    assert "warning: the metrics' window (0-0.5 s) starts before the top drive's spin-up ends" in err
    rc, out, err = run(capsys, *base, "--set", "operation.spin_up=0.2", "--duration", "0.5",
                       "--set", "simulation.window=0.2")
    assert rc == 0 and "spin-up" not in err


def test_a_buckled_string_is_reported_unstable(capsys):
    """At 40 kN on bit the drill pipe of `da` is compressed past buckling (a negative lateral
    eigenvalue of the non-rotating string). Its root is real and positive, a divergence, which
    the table of oscillatory modes cannot show: `least_stable` (of all roots) does, and it
    agrees between the reduced and the full eigenproblem."""
    case = drilljax.load_case("da", ["operation.wob=40000.0"])
    assert float(drilljax.natural_frequencies(case)["lateral"][0]) < 0
    rc, out, err = run(capsys, "modes", "da", "--json", "--set", "operation.wob=40000.0")
    assert rc == 0
    res = json.loads(out)
    ls = res["least_stable"]
    assert ls["stable"] is False and ls["oscillatory"] is False
    assert ls["eigenvalue"][0] > 0.1 and abs(ls["eigenvalue"][1]) < 1e-3 * ls["eigenvalue"][0]
    assert not any(m["unstable"] for m in res["modes"])  # every oscillatory mode is damped
    assert res["slowest_overdamped"]["real_part"] < 0  # a divergence is not an overdamped root
    full = complex(drilljax.complex_modes(case, method="full").least_stable)
    assert full.real == pytest.approx(ls["eigenvalue"][0], rel=5e-10)  # measured 1.9e-10 apart (0.31832 /s)
    # At the paper's 20.6 kN the string is stable; with Kxy = 7 kN/m the least stable root is
    # the collar's forward whirl mode of the table.
    da = drilljax.modal_analysis(drilljax.load_case("da"))
    assert da["least_stable"]["stable"] is True
    assert da["slowest_overdamped"] is None  # on bottom every root oscillates (the lowest at zeta 0.9988)
    kxy = drilljax.modal_analysis(drilljax.load_case("da", ["cross_coupling.kxy=7000.0"]), 93.0, count=40)
    unstable = [m for m in kxy["modes"] if m["unstable"]]
    assert len(unstable) == 1 and unstable[0]["eigenvalue"] == kxy["least_stable"]["eigenvalue"]
    assert kxy["least_stable"]["oscillatory"] is True and kxy["least_stable"]["undamped"] is False


def test_unusable_output_paths_fail_before_any_work(capsys, tmp_path):
    """A file where a folder is asked for (or the reverse), or a path under a file: one line,
    exit 2, before anything is computed, and nothing written."""
    afile, adir = tmp_path / "afile", tmp_path / "adir"
    afile.write_text("x")
    adir.mkdir()
    for argv, flag in [
        (("simulate", "rob", "--out", str(afile)), "--out"),
        (("simulate", "rob", "--out", str(afile / "run")), "--out"),
        (("sweep", "rob", "--grid", "operation.rpm=100,110", "--out", str(adir)), "--out"),
        (("sweep", "rob", "--grid", "operation.rpm=100,110", "--out", str(afile / "x.nc")), "--out"),
        (("reproduce", "--quick", "--out", str(afile)), "--out"),
        (("modes", "rob", "--plot", str(adir)), "--plot"),
        (("campbell", "rob", "--rpm-range", "0", "100", "--plot", str(afile / "c.png")), "--plot"),
    ]:
        assert_one_line_error(*run(capsys, *argv), flag)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["adir", "afile"]
    assert list(adir.iterdir()) == [] and afile.read_text() == "x"


@pytest.mark.skipif(not Path("/proc/self").is_dir(), reason="needs Linux's /proc, where nothing can be created")
def test_an_output_folder_that_cannot_be_made_fails_before_any_work(capsys):
    """Nothing can be made in /proc: for root, whom permissions let write there, the check finds
    it out by trying (a traceback after the run, before), for others by the permissions."""
    for argv in (("simulate", "rob", "--out", "/proc/drilljax-run"),
                 ("sweep", "rob", "--grid", "operation.rpm=100,110", "--out", "/proc/drilljax.nc"),
                 ("reproduce", "--quick", "--out", "/proc/drilljax-reproduce")):
        code, out, err = run(capsys, *argv)
        assert_one_line_error(code, out, err, "--out")
        assert ("cannot create" if os.geteuid() == 0 else "cannot write") in err, err


def test_set_says_what_it_cannot_set(capsys):
    """Keys the case reference documents but `--set` cannot take get a message that says so
    and where to write them, not "unknown key"."""
    for assignment, words in [('lumped_masses=[{point="D", mass=3.0}]', "an array of tables cannot be set"),
                              ("springs=[]", "write [[springs]] in a case file"),
                              ('points.E={section="drill_collar", offset=9.0}', "no point named 'E'"),
                              ("impactors={clearance=0.01}", "a table, not a value"),
                              ("impactors.foo=1", "impactors.foo: unknown key")]:
        code, out, err = run(capsys, "modes", "da", "--set", assignment)
        assert_one_line_error(code, out, err, assignment.split("=")[0])
        assert words in err, err


def test_bad_command_line(capsys):
    assert_one_line_error(*run(capsys, "case"), "{list,show}")  # the choices, not an internal name
    assert_one_line_error(*run(capsys, "modes", "rob", "--rpm-range", "130", "100"), "--rpm-range")
    assert_one_line_error(*run(capsys, "modes", "rob", "--set", "novalue"), "novalue")
    assert_one_line_error(*run(capsys, "modes", "rob", "--count", "0"), "--count")
    for rpm in ("nan", "inf", "-5"):
        assert_one_line_error(*run(capsys, "modes", "rob", "--rpm", rpm), "--rpm")
    assert_one_line_error(*run(capsys, "modes", "rob", "--rpm-range", "0", "inf"), "--rpm-range")
    assert_one_line_error(*run(capsys, "campbell", "rob", "--rpm-range", "nan", "100"), "--rpm-range")
    assert_one_line_error(*run(capsys, "frobnicate"), "frobnicate")


def test_case_list(capsys):
    rc, out, err = run(capsys, "case", "list")
    assert rc == 0 and err == ""
    names = [line.split()[0] for line in out.splitlines()]
    assert {"rob", "da", "da-long"} <= set(names)


def test_case_show_round_trip(capsys, tmp_path, rob):
    rc, out, err = run(capsys, "case", "show", "rob")
    assert rc == 0 and err == ""
    parsed = tomllib.loads(out)
    assert parsed["name"] == "rob" and parsed["operation"]["condition"] == "rob"
    path = tmp_path / "rob-copy.toml"
    path.write_text(out)
    again = drilljax.load_case(path)
    a, b = drilljax.critical_speeds_rad(rob), drilljax.critical_speeds_rad(again)
    for k in ("forward", "backward", "torsional", "axial"):
        np.testing.assert_array_equal(np.asarray(a[k]), np.asarray(b[k]))
    # overrides are written out too
    rc, out, _ = run(capsys, "case", "show", "rob", "--set", "impactors.clearance=0.02")
    assert tomllib.loads(out)["impactors"]["clearance"] == 0.02


def test_modes_json(capsys, rob):
    rc, out, err = run(capsys, "modes", "rob", "--json", "--rpm", "119")
    assert rc == 0 and err == ""
    assert len(out.strip().splitlines()) == 1
    res = json.loads(out)
    assert set(res) == {"case", "rpm", "modes", "critical_speeds", "attached_impactors", "least_stable",
                        "slowest_overdamped"}
    # the hanging string's mud-damped pendulum root, which the table of oscillatory modes leaves out
    slow = res["slowest_overdamped"]
    assert slow["real_part"] < 0 and slow["time_constant_s"] == pytest.approx(-1 / slow["real_part"], rel=1e-12)
    assert slow["real_part"] > max(m["eigenvalue"][0] for m in res["modes"])  # slower than every listed mode
    assert res["least_stable"]["stable"] is True and res["least_stable"]["eigenvalue"][0] < 1e-9 * np.hypot(
        *res["least_stable"]["eigenvalue"])  # undamped modes sit on the axis up to round-off
    assert res["least_stable"]["undamped"] is True  # rob's torsion: no mud damping reaches it
    assert res["case"] == "rob" and res["rpm"] == 119.0 and res["attached_impactors"] is False
    modes = res["modes"]
    assert len(modes) == 20
    freqs = [m["frequency_hz"] for m in modes]
    assert freqs == sorted(freqs) and freqs[0] > 0
    for m in modes:
        assert set(m) == {"frequency_hz", "eigenvalue", "damping_ratio", "unstable", "kind", "whirl"}
        assert m["unstable"] is False
        re, im = m["eigenvalue"]
        assert im == pytest.approx(2 * np.pi * m["frequency_hz"], rel=1e-12)
        assert m["damping_ratio"] == pytest.approx(-re / np.hypot(re, im), rel=1e-12)
        assert m["kind"] in ("lateral", "torsional", "axial")
        assert (m["whirl"] in ("forward", "backward")) == (m["kind"] == "lateral")
    crit = res["critical_speeds"]
    rpms = [c["rpm"] for c in crit]
    assert rpms == sorted(rpms) and all(0 <= r <= 300 for r in rpms) and len(rpms) > 10
    assert all(set(c) == {"rpm", "kind", "whirl"} for c in crit)
    fwd = [c["rpm"] for c in crit if c["whirl"] == "forward" and 100 <= c["rpm"] <= 130]
    assert len(fwd) == 1 and fwd[0] == pytest.approx(118.86, abs=0.01)
    # the same numbers as the library
    lib = drilljax.modal_analysis(rob, 119.0)
    assert lib["modes"] == modes and lib["critical_speeds"] == crit


def test_modes_shapes_and_text(capsys, rob):
    rc, out, _ = run(capsys, "modes", "rob", "--json", "--shapes", "--count", "3", "--rpm-range", "100", "130")
    assert rc == 0
    res = json.loads(out)
    assert len(res["modes"]) == 3
    n = rob.n_nodes
    for e in res["modes"] + [c for c in res["critical_speeds"] if c["kind"] == "lateral"]:
        s = e["shape"]
        assert set(s) == {"depth_m", "lateral", "torsional"}
        assert len(s["depth_m"]) == len(s["lateral"]) == len(s["torsional"]) == n
        assert s["depth_m"][0] == 0.0 and s["depth_m"][-1] == pytest.approx(95.0)
        assert max(abs(x) for x in s["lateral"]) == pytest.approx(1.0)
    rc, out, _ = run(capsys, "modes", "rob", "--count", "3")
    assert rc == 0
    assert out.startswith("case rob at 119 rpm") and "critical speeds in 0-300 rpm:" in out
    assert "lateral forward" in out
    assert "slowest overdamped root: re -0.0631 1/s (time constant 15.8 s;" in out
    # The least stable root of rob is its undamped first axial mode, the 36th by frequency: the line says so
    res = json.loads(run(capsys, "modes", "rob", "--json", "--count", "40")[1])
    ls = res["least_stable"]
    assert res["modes"][ls["mode"]]["eigenvalue"] == ls["eigenvalue"] and res["modes"][ls["mode"]]["kind"] == "axial"
    line = next(x for x in out.splitlines() if x.startswith("least stable root"))
    assert f"mode {ls['mode']} (axial), beyond the 3 listed: --count {ls['mode'] + 1} lists it" in line
    rc, out, _ = run(capsys, "modes", "rob", "--count", str(ls["mode"] + 1))
    listed = next(x for x in out.splitlines() if x.startswith(f"{ls['mode']:3d} "))
    assert "axial" in listed and f"mode {ls['mode']}: stable" not in out  # tied to the listed row
    assert f", mode {ls['mode']} (undamped" in out


def test_a_pinned_point_is_reported_as_pinned(capsys):
    """da pins the collar laterally at A and B: the summary line says B is pinned instead of 0.00 mm."""
    rc, out, _ = run(capsys, "simulate", "da", "--duration", "0.2", "--no-progress")
    assert rc == 0 and "B pinned" in out and "B 0.00 mm" not in out and " D " in out


def test_plots_are_png(capsys, tmp_path):
    png = tmp_path / "figs" / "shape.png"
    rc, _, err = run(capsys, "modes", "rob", "--plot", str(png), "--count", "3")
    assert rc == 0 and err == ""
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    png = tmp_path / "campbell.png"
    rc, out, err = run(capsys, "campbell", "rob", "--rpm-range", "100", "130", "--points", "31",
                       "--json", "--plot", str(png))
    assert rc == 0 and err == ""
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    res = json.loads(out)
    assert len(res["rpm"]) == 31 and len(res["frequency_hz"]) == 31
    assert [c["rpm"] for c in res["critical_speeds"] if c["whirl"] == "forward"] == [pytest.approx(118.86, abs=0.01)]


def test_version_is_the_installed_one():
    ok = subprocess.run([*_console_command(), "--version"], capture_output=True, text=True)
    assert ok.returncode == 0 and ok.stderr == ""
    assert ok.stdout == f"drilljax {importlib.metadata.version('drilljax')}\n"
    assert drilljax.__version__ == importlib.metadata.version("drilljax")


def test_campbell_text_names_what_it_lists(capsys):
    rc, out, err = run(capsys, "campbell", "rob", "--rpm-range", "100", "130", "--points", "5")
    assert rc == 0 and err == ""
    head, *rows = out.splitlines()
    assert head.startswith("rob: critical speeds in 100-130 rpm")
    assert [r.split() for r in rows] == [["118.84", "rpm", "lateral", "backward"],
                                         ["118.86", "rpm", "lateral", "forward"]]
    rc, out, _ = run(capsys, "campbell", "rob", "--rpm-range", "1", "2", "--points", "2")
    assert rc == 0 and out.splitlines()[1:] == ["  none"]


def _console_command() -> list[str]:
    """The installed `drilljax` script, or the module where it is not on the PATH."""
    exe = shutil.which("drilljax")
    return [exe] if exe else [sys.executable, "-m", "drilljax.cli.main"]


def test_console_script():
    cmd = _console_command()
    ok = subprocess.run([*cmd, "case", "list"], capture_output=True, text=True)
    assert ok.returncode == 0, ok.stderr
    assert {"rob", "da", "da-long"} <= {line.split()[0] for line in ok.stdout.splitlines()}
    bad = subprocess.run([*cmd, "modes", "rob", "--set", "sections.drill_pipe.length=nan"],
                         capture_output=True, text=True)
    assert bad.returncode == 2 and bad.stdout == ""
    assert bad.stderr.splitlines() == ["drilljax: error: sections.drill_pipe.length: must be finite, got nan"]


def test_closed_stdout_ends_quietly():
    """A reader that stops early (``drilljax case show da | head -1``) leaves no traceback."""
    cmd = _console_command()
    env = {k: v for k, v in os.environ.items() if k != "PYTHONUNBUFFERED"}  # buffered, as a terminal user runs it
    proc = subprocess.Popen([*cmd, "case", "show", "da"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env)
    proc.stdout.close()  # before anything is written: the first write fails with EPIPE
    err = proc.stderr.read().decode()
    assert proc.wait() == 1
    assert "Traceback" not in err and "BrokenPipeError" not in err, err


def test_outputs_get_the_usual_permissions(tmp_path):
    """Atomic writes (results, summaries, figures) end up readable by others as a plain
    ``open(path, "w")`` would leave them under the umask, not owner-only like their temporary file."""
    import matplotlib.pyplot as plt

    from drilljax.io.files import write_atomic
    from drilljax.plots import save

    old = os.umask(0o022)
    try:
        write_atomic(tmp_path / "summary.json", lambda p: open(p, "w").write("{}"))
        save(plt.figure(), tmp_path / "figure.png")
        os.umask(0o077)
        write_atomic(tmp_path / "private.json", lambda p: open(p, "w").write("{}"))
    finally:
        os.umask(old)
    modes = {p.name: p.stat().st_mode & 0o777 for p in tmp_path.iterdir()}
    assert modes == {"summary.json": 0o644, "figure.png": 0o644, "private.json": 0o600}
