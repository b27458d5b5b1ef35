"""`drilljax sweep` and `drilljax.design.sweep.sweep`: batched runs equal single runs, sharding over
4 devices changes nothing, a failing design is flagged and the rest kept, an interrupted
sweep resumes from its finished chunks, and bad input is refused in one line.

Every sweep here has one structure (the `da` case with 4 lateral and 2 torsional modes,
0.3 s, a two-axis grid of 2 x 2 designs x 2 random starts, chunks of 4 runs), so one
compilation serves the in-process tests. The grid's damper inertia of 1e-4 kg m^2 makes
the torsional coupling so stiff that the explicit solver exhausts the 5000-step budget
(about 700 steps suffice at 0.4 kg m^2): an honest failing design, not a test hook.
"""

import json
import os
import subprocess
import sys
import tomllib

import jax
import numpy as np
import pytest

import drilljax
from drilljax.cli.main import main
from drilljax.design.objectives import metric_arrays, run
from drilljax.design.sweep import STATUS_OK, _dataset, sweep
from drilljax.errors import SweepError
from drilljax.io.grid import checkpoint_dir
from drilljax.simulation.results import load_dataset
from drilljax.simulation.simulate import result_message
from drilljax.simulation.starts import ensemble_keys

SETS = ["simulation.lateral_modes=4", "simulation.torsional_modes=2", "simulation.duration=0.3",
        "simulation.window=0.1", "simulation.max_steps=5000"]
GRID = ["torsional_damper.inertia=1e-4:0.4:2", "impactors.clearance=0.008:0.012:2"]
FAILING_INERTIA = 1e-4
ARGS = ["da", *(a for s in SETS for a in ("--set", s)), *(a for g in GRID for a in ("--grid", g)),
        "--ensemble", "2", "--chunk", "4", "--quiet"]


def cli(capsys, *argv):
    rc = main(list(argv))
    out, err = capsys.readouterr()
    return rc, out, err


@pytest.fixture(scope="module")
def sharded(tmp_path_factory):
    """The same sweep in a fresh process with 4 CPU devices, started at once so that its
    compilation can overlap the in-process one; ``(path, process)``."""
    path = tmp_path_factory.mktemp("sharded") / "sharded.nc"
    code = ("import sys, jax; from drilljax.cli.main import main; assert len(jax.devices()) == 4, jax.devices(); "
            "sys.exit(main(sys.argv[1:]))")
    env = dict(os.environ, XLA_FLAGS="--xla_force_host_platform_device_count=4", JAX_PLATFORMS="cpu")
    p = subprocess.Popen([sys.executable, "-c", code, "sweep", *ARGS, "--out", str(path)], env=env,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    yield path, p
    if p.poll() is None:
        p.kill()
        p.wait()


@pytest.fixture(scope="module")
def reference(tmp_path_factory, sharded):
    """The sweep through the command line, unsharded (1 CPU device)."""
    path = tmp_path_factory.mktemp("sweep") / "ref.nc"
    assert main(["sweep", *ARGS, "--out", str(path)]) == 0
    assert path.exists() and not checkpoint_dir(path).exists()
    return load_dataset(path)


@pytest.fixture(scope="module")
def case():
    return drilljax.load_case("da", SETS)


def test_dataset_layout(reference, case):
    ds = reference
    assert dict(ds.sizes) == {"torsional_damper.inertia": 2, "impactors.clearance": 2, "ensemble": 2}
    np.testing.assert_allclose(ds["torsional_damper.inertia"].values, [1e-4, 0.4])
    np.testing.assert_allclose(ds["impactors.clearance"].values, [0.008, 0.012])
    assert ds["impactors.clearance"].attrs["units"] == "m"
    assert ds["torsional_damper.inertia"].attrs["units"] == "kg m^2"
    for name in ("amplitude_D", "rms_D", "bit_speed_min", "stick_slip", "contact_force_peak", "steps", "result",
                 "status", "ok"):
        assert ds[name].dims == ("torsional_damper.inertia", "impactors.clearance", "ensemble"), name
    assert ds["amplitude_D"].attrs["units"] == "m" and ds["bit_speed_mean"].attrs["units"] == "rad/s"
    for name, v in ds.data_vars.items():  # every stored metric says what it is
        assert name in ("status", "ok", "n_ok") or v.attrs.get("long_name"), name
    assert ds["amplitude_D"].attrs["long_name"].endswith("(D)") and "RMS" in ds["stick_slip"].attrs["long_name"]
    flag, sim = ds["stick_slip_flag"].values, case.simulation  # the yes/no flag: 1 / 0, NaN where a run failed
    lo, hi = ds["bit_speed_min"].values, ds["bit_speed_max"].values
    expected = (lo < sim.stick_threshold * float(case.spin)) | (hi > sim.overspeed_threshold * float(case.spin))
    np.testing.assert_array_equal(flag, np.where(ds["ok"].values, expected.astype(float), np.nan))
    assert np.isnan(flag[0]).all()  # the first inertia's runs fail
    assert (flag[1] == 1.0).all() and (lo[1] < sim.stick_threshold * float(case.spin)).all()  # 0.3 s from rest: stuck
    assert ds["amplitude_D_mean"].dims == ("torsional_damper.inertia", "impactors.clearance")
    assert ds.attrs["method"] == "transient" and ds.attrs["seed"] == 0
    assert ds.attrs["producer"] == f"drilljax {drilljax.__version__} sweep"
    assert ds.attrs["chunks_computed"] == 2 and ds.attrs["chunks_resumed"] == 0
    assert "drilljax sweep da" in ds.attrs["command"] and "--grid=impactors.clearance" in ds.attrs["command"]
    # the stored case reproduces the swept one
    raw = tomllib.loads(ds.attrs["case_toml"])
    assert raw["simulation"]["lateral_modes"] == 4 and raw["simulation"]["duration"] == 0.3
    from drilljax.design.checkpoint import case_hash
    from drilljax.io.casefile import resolve

    assert case_hash(drilljax.build_case(resolve(raw))) == ds.attrs["case_hash"]
    # mean and standard error over the members
    ok = ds.sel({"torsional_damper.inertia": 0.4})
    a = ok["amplitude_D"].values
    np.testing.assert_allclose(ok["amplitude_D_mean"].values, a.mean(-1))
    np.testing.assert_allclose(ok["amplitude_D_stderr"].values, a.std(-1, ddof=1) / np.sqrt(2))


# Runs of impacting, stick-slipping motion are sensitive to rounding: a batched kernel sums in
# another order than a single one, and the adaptive step sequences part after a few impacts.
# Perturbing the damper inertia by k x 1e-13, 1e-11 and 1e-9 (relative, k = -10..10) in single
# runs of these 0.3 s designs moves: steps by up to 50 of 840 (6.0 %), smooth metrics
# (amplitudes, RMS, stick-slip, mean and max bit speed) by up to 1e-5 relative, the sampled peak
# of an impulsive contact force by up to 291 N of 8.2 kN (3.6 %), the impact speed by up to
# 1.8e-4 relative, and the near-zero minimum bit speed (5-9e-3 rad/s, a creep speed of the order
# of the smoothing width) by up to 3.5e-3 rad/s. The contact fraction (101 samples x 9 impactors
# in the window) and the impact rate did not move; one flipped sample would change the fraction
# by 1.1e-3 and add or remove at most one onset, 1 / (9 x 0.1 s) = 1.1 /s. Batching moves them as
# much (the minimum bit speed by 3.4e-3 rad/s). So runs are compared at these bounds with a 2x
# margin; results of one compiled batch function on the same inputs are compared exactly (resume).
TOL = {"bit_speed_min": (1e-5, 7e-3), "contact_force_peak": (7.2e-2, 0.0),
       "contact_fraction": (0.0, 2.5e-3), "impact_rate": (0.0, 1.2),
       "impact_speed": (4e-4, 0.0)}  # (rtol, atol); others (2e-5, 1e-12)
STEPS_RTOL = 0.12


def assert_close(name, a, b, scale=None):
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if name == "steps":
        assert np.all(np.abs(a - b) <= STEPS_RTOL * np.abs(b)), (name, a, b)
        return
    rtol, atol = TOL.get(name.removesuffix("_mean").removesuffix("_stderr"), (2e-5, 1e-12))
    ref = np.abs(b if scale is None else np.asarray(scale, dtype=float))
    ok = (np.isnan(a) & np.isnan(b)) | (np.abs(a - b) <= atol + rtol * ref)
    assert ok.all(), f"{name}: {a} != {b}"


def assert_datasets_close(a, b):
    assert set(a.data_vars) == set(b.data_vars)
    for name in b.data_vars:
        if name in ("status", "result", "ok", "n_ok"):
            np.testing.assert_array_equal(a[name].values, b[name].values, err_msg=name)
        elif name.endswith("_stderr"):
            assert_close(name, a[name].values, b[name].values, scale=b[name.replace("_stderr", "_mean")].values)
        else:
            assert_close(name, a[name].values, b[name].values)


def test_vmap_equals_loop(reference, case):
    """Each run of the batched, chunked sweep equals a single run of that design and start
    (same result code, metrics within the bounds above)."""
    one = jax.jit(lambda c, k: metric_arrays(c, run(c, k)))
    keys = ensemble_keys(0, 2)
    for j in ds_values(reference, "torsional_damper.inertia"):
        for c in ds_values(reference, "impactors.clearance"):
            design = drilljax.replace(drilljax.replace(case, "torsional_damper.inertia", j), "impactors.clearance", c)
            for m in range(2):
                single = one(design, keys[m])
                at = reference.sel({"torsional_damper.inertia": j, "impactors.clearance": c, "ensemble": m})
                assert int(at["result"]) == int(single["result"])
                assert_close("steps", at["steps"], single["steps"])
                if int(single["result"]) != 0:
                    continue
                for name, v in single.items():
                    assert_close(name, at[name], v)


def ds_values(ds, key):
    return [float(v) for v in ds[key].values]


def test_failing_design_flagged_rest_kept(reference):
    ds = reference
    bad = ds.sel({"torsional_damper.inertia": FAILING_INERTIA})
    good = ds.sel({"torsional_damper.inertia": 0.4})
    assert (bad["status"].values == 1).all() and not bad["ok"].values.any()
    assert "maximum number of solver steps" in result_message(1)
    assert json.loads(ds.attrs["status_codes"])["1"] == result_message(1)
    assert (bad["steps"].values == 5000).all()
    assert np.isnan(bad["amplitude_D"].values).all() and np.isnan(bad["amplitude_D_mean"].values).all()
    assert (bad["n_ok"].values == 0).all()
    assert (good["status"].values == STATUS_OK).all() and good["ok"].values.all()
    assert (good["n_ok"].values == 2).all()
    for name in ("amplitude_D", "rms_D", "stick_slip", "bit_speed_mean", "amplitude_D_mean", "amplitude_D_stderr"):
        v = good[name].values
        assert np.isfinite(v).all() and (v > 0).all(), name


def test_sharded_over_four_devices_equals_unsharded(reference, sharded):
    path, p = sharded
    out, err = p.communicate()
    assert p.returncode == 0, err
    sharded = load_dataset(path)
    assert sharded.attrs["devices"] == "4 x cpu" and reference.attrs["devices"] == "1 x cpu"
    assert_datasets_close(sharded, reference)


class Interrupt(Exception):
    pass


def test_killed_sweep_resumes(reference, case, tmp_path, capsys):
    out = tmp_path / "resumed.nc"
    computed = []

    def kill_after_first(i, n):
        computed.append(i)
        raise Interrupt

    kw = dict(ensemble=2, chunk=4, out=out)
    with pytest.raises(Interrupt):
        sweep(case, GRID, on_chunk=kill_after_first, **kw)
    folder = checkpoint_dir(out)
    assert computed == [0] and not out.exists()
    assert sorted(p.name for p in folder.iterdir()) == ["chunk_00000.npz", "manifest.json"]
    # another sweep into the same file is refused, naming what differs, and leaves the checkpoint alone
    with pytest.raises(SweepError, match="seed"):
        sweep(case, GRID, seed=1, **kw)
    rc, o, err = cli(capsys, "sweep", *ARGS, "--seed", "1", "--out", str(out))
    assert rc == 2 and len(err.splitlines()) == 1 and "different sweep" in err and str(folder) in err
    assert (folder / "chunk_00000.npz").exists()
    # the same sweep resumes: only the second chunk is computed
    ds = sweep(case, GRID, on_chunk=lambda i, n: computed.append(i), **kw)
    assert computed == [0, 1]
    assert ds.attrs["chunks_computed"] == 1 and ds.attrs["chunks_resumed"] == 1
    assert out.exists() and not folder.exists()
    for name in reference.data_vars:
        np.testing.assert_array_equal(ds[name].values, reference[name].values, err_msg=name)


def test_dataset_without_ensemble():
    """N = 1 (or no ensemble): no ensemble dimension, no mean; failed runs are NaN, not dropped."""
    from drilljax.io.grid import Axis

    axes = [Axis("operation.rpm", (80.0, 90.0, 100.0), "rev/min")]
    m = dict(amplitude_D=np.array([1e-3, np.inf, 2e-3]), steps=np.array([10, 99, 12]),
             result=np.array([0, 1, 0], dtype=np.int32), stick_slip=np.array([0.1, 0.2, np.nan]))
    ds = _dataset(axes, None, m, {})
    assert dict(ds.sizes) == {"operation.rpm": 3} and "amplitude_D_mean" not in ds
    assert ds["status"].values.tolist() == [0, 1, -1] and ds["ok"].values.tolist() == [True, False, False]
    assert np.isnan(ds["amplitude_D"].values[1:]).all() and ds["amplitude_D"].values[0] == 1e-3
    assert ds["steps"].values.tolist() == [10, 99, 12]


BAD = [
    (["--grid", "impactors.no_such=0:1:3"], "impactors.no_such"),
    (["--grid", "no_such.key=0:1:3"], "no_such.key"),
    (["--grid", "sections.no_such_section.length=1:2:3"], "sections.no_such_section.length"),
    (["--grid", "impactors.clearance=0.02:0.01:3"], "impactors.clearance"),  # LO > HI
    (["--grid", "impactors.clearance=0.01:0.01:3"], "impactors.clearance"),  # LO == HI
    (["--grid", "impactors.clearance=0.01:0.02:0"], "impactors.clearance"),  # N < 1
    (["--grid", "impactors.clearance=0.01:0.02:-2"], "impactors.clearance"),
    (["--grid", "impactors.clearance=0.01:0.02:2.5"], "impactors.clearance"),
    (["--grid", "impactors.clearance=0.01:0.02"], "impactors.clearance"),
    (["--grid", "impactors.clearance=a:0.02:3"], "impactors.clearance"),
    (["--grid", "impactors.clearance=nan:0.02:3"], "impactors.clearance"),
    (["--grid", "impactors.clearance"], "impactors.clearance"),
    (["--grid", "impactors.clearance="], "impactors.clearance"),
    (["--grid", "impactors.clearance=0.01,a"], "impactors.clearance"),
    (["--grid", "impactors.clearance=0.01,inf"], "impactors.clearance"),
    (["--grid", "impactors.clearance=0.01,0.02,0.01"], "impactors.clearance"),  # a value twice
    (["--grid", "impactors.clearance=0.01,0.0"], "impactors.clearance"),  # must be positive
    (["--grid", "=0:1:2"], "--grid"),
    (["--grid", "impactors.clearance=0:0.02:3"], "impactors.clearance"),  # must be positive
    (["--grid", "impactors.masses=1:2:3"], "impactors.masses: a list of numbers, which --grid cannot sweep"),
    (["--grid", "simulation.duration=1:2:3"], "simulation.duration"),  # static
    (["--grid", "operation.condition=1:2:3"], "operation.condition"),
    (["--grid", "sections.drill_collar.inner_diameter=0.07:0.2:3"], "sections.drill_collar.inner_diameter"),
    (["--grid", "operation.rpm=80:100:3", "--grid", "operation.rpm=1:2:2"], "operation.rpm"),
    (["--grid", "operation.rpm=80:100:3", "--ensemble", "0"], "--ensemble"),
    (["--grid", "operation.rpm=80:100:3", "--chunk", "0"], "--chunk"),
    (["--grid", "operation.rpm=80:100:3", "--duration", "-1"], "--duration"),
    (["--grid", "operation.rpm=80:100:3", "--duration", "inf"], "--duration"),
    (["--grid", "operation.rpm=80:100:3", "--duration", "1e300"], "--duration"),  # 1e303 samples
    (["--grid", "operation.rpm=80:100:3", "--set", "no_such=1"], "no_such"),
    (["--grid", "operation.rpm=80:100:3", "--method", "magic"], "--method"),
    ([], "--grid"),
]


def test_buckled_designs_are_flagged(case):
    """A weight-on-bit axis that crosses `da`'s buckling load (30-40 kN) marks the buckled
    designs in the variable ``buckled``, and the summary line counts them."""
    from drilljax.design.sweep import summary_line

    ds = sweep(case, ["operation.wob=20000,40000"], duration=0.05)
    assert ds["buckled"].dims == ("operation.wob",) and ds["buckled"].values.tolist() == [False, True]
    assert ds["ok"].values.all()  # a buckled string still integrates; its motion diverges
    assert "1 with the string buckled" in summary_line(ds, "wob.nc")


def test_grid_of_listed_values():
    """``KEY=V1,V2,...`` gives exactly those values in that order (``LO:HI:N`` spaces them
    evenly, which need not hit a decimal value exactly)."""
    from drilljax.io.grid import parse_grid

    a = parse_grid("impactors.clearance=0.03, 0.01,0.02")
    assert a.key == "impactors.clearance" and a.values == (0.03, 0.01, 0.02)
    assert parse_grid("operation.rpm=91").values == (91.0,)
    assert parse_grid("impactors.clearance=0.01:0.03:3").values[::2] == (0.01, 0.03)


def test_the_schema_knows_which_values_the_built_case_fixes():
    """`Key.static` (what `drilljax.io.grid` refuses to sweep without building the case) is true
    exactly for the float keys the `Case` pytree holds as static fields or does not hold at all
    (the geometry limits and dimensions that building the case turns into its leaves), and the
    grid's methods are the sweep's."""
    import jax

    from drilljax.design.sweep import METHODS
    from drilljax.io.grid import RANDOM_START
    from drilljax.io.schema import ARRAY_TABLES, SCHEMA, Key
    from drilljax.model.case import get

    case = drilljax.load_case("da")
    checked = 0
    for table, spec in SCHEMA.items():
        if table in ARRAY_TABLES or table == "points" or isinstance(spec, Key):
            continue
        names = [s.name for s in case.sections] if table == "sections" else [None]
        for name in names:
            for k, key in spec.items():
                if key.kind != "float":
                    continue
                dotted = ".".join(p for p in (table, name, k) if p)
                try:
                    traced = isinstance(get(case, dotted), jax.Array)
                except AttributeError:  # consumed when the case is built (a cup's least wall, ...)
                    traced = False
                assert traced != key.static, dotted
                checked += 1
    assert checked > 40 and SCHEMA["points"]["offset"].static  # points are resolved to nodes when built
    assert set(METHODS) == set(RANDOM_START)


@pytest.mark.parametrize("extra,field", BAD)
def test_bad_input(capsys, tmp_path, extra, field):
    out = tmp_path / "bad.nc"
    rc, o, err = cli(capsys, "sweep", "da", *extra, "--out", str(out))
    assert rc == 2 and o == "" and "Traceback" not in err
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("drilljax: error: ") and field in lines[0], err
    assert list(tmp_path.iterdir()) == [], "nothing may be written"


def test_steady_method(capsys, tmp_path):
    """``--method steady`` runs `drilljax.analysis.steady.steady_metrics` per design (no ensemble: it does
    not depend on the start)."""
    out = tmp_path / "steady.nc"
    argv = ["sweep", "da", *(a for s in SETS for a in ("--set", s)), "--grid", "operation.rpm=80:100:2",
            "--method", "steady", "--quiet", "--out", str(out)]
    rc, o, err = cli(capsys, *argv, "--ensemble", "2")
    assert rc == 2 and len(err.splitlines()) == 1 and "--ensemble" in err and list(tmp_path.iterdir()) == []
    rc, o, err = cli(capsys, *argv)
    assert rc == 0, err
    ds = load_dataset(out)
    assert dict(ds.sizes) == {"operation.rpm": 2} and ds.attrs["method"] == "steady"
    assert {"amplitude_D", "stable", "status", "ok", "result"} <= set(ds.data_vars)
    assert ds["max_real_eig"].attrs["units"] == "1/s" and "eigenvalue" in ds["max_real_eig"].attrs["long_name"]
    assert all(v.attrs.get("long_name") for n, v in ds.data_vars.items() if n not in ("status", "ok")), ds
    codes = json.loads(ds.attrs["status_codes"])
    for st, ok, amp in zip(ds["status"].values, ds["ok"].values, ds["amplitude_D"].values, strict=True):
        assert str(int(st)) in codes and bool(ok) == (st == 0)
        assert np.isfinite(amp) == (st in (0, -3))
    from drilljax.design.sweep import STATUS_UNSTABLE, summary_line

    n_unstable = int((ds["status"].values == STATUS_UNSTABLE).sum())
    line = summary_line(ds, out)
    assert f"{int((ds['status'].values != 0).sum()) - n_unstable} failed" in line
    assert (f"{n_unstable} unstable steady states" in line) == (n_unstable > 0)


def test_default_chunk_is_one_run_per_cpu_device_and_bounded_by_memory():
    """On the CPU a sweep runs one run per device and batch (there a vmapped batch costs more per
    run than single runs; `benchmarks/README.md`); a cap asked for is bounded by the ~1 GiB of
    saved outputs per CPU device and chunk."""
    from drilljax.design.sweep import MEMORY_BUDGET_CPU, _bytes_per_run, default_chunk

    devices = jax.devices()
    assert devices[0].platform == "cpu"
    case = drilljax.load_case("rob")
    assert default_chunk(case, devices) == len(devices)
    assert default_chunk(case, devices, max_per_device=8) == 8 * len(devices)
    # a 60 s window at 1 kHz: ~127 MB of outputs a run, so memory allows 2 per device, not 64
    wide = drilljax.load_case("rob", ["simulation.duration=60.0", "simulation.window=60.0"])
    per_device = MEMORY_BUDGET_CPU // (3 * _bytes_per_run(wide))
    assert 1 <= per_device < 64
    assert default_chunk(wide, devices, max_per_device=64) == per_device * len(devices)
