"""The persistent compilation cache (`drilljax.simulation.cache`): simulations compile to programs JAX can
store, the command line stores them and a later process loads them, with the same results."""

import json
import os
import subprocess
import sys
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import drilljax
from drilljax.simulation.cache import _equinox_raises, default_cache_dir, enable_compilation_cache
from drilljax.simulation.simulate import simulate
from drilljax.studies.paper.runs import EVEN, KXY, KXY_D20, MODE, OFF, ST_MU035, STRIBECK


@pytest.fixture(scope="module")
def short_da():
    return drilljax.load_case("da", ["simulation.duration=2.0"])


def test_a_simulation_compiles_without_host_callbacks(short_da):
    """JAX does not store a program that calls back into Python. drilljax sets EQX_ON_ERROR=nan
    so that diffrax's checks of the output times need no callback; a progress bar does need one."""
    if _equinox_raises():
        pytest.skip("EQX_ON_ERROR=raise in this run")
    plain = jax.jit(simulate).lower(short_da).as_text()
    assert "callback" not in plain
    with_bar = jax.jit(lambda c: simulate(c, progress=True)).lower(short_da).as_text()
    assert "callback" in with_bar


@pytest.mark.parametrize("value, expected", [
    ("off", None), ("", None), ("OFF", None), ("no", None),
    ("/somewhere/xla", Path("/somewhere/xla")),
])
def test_default_cache_dir_follows_drilljax_cache_dir(monkeypatch, value, expected):
    monkeypatch.setenv("DRILLJAX_CACHE_DIR", value)
    assert default_cache_dir() == expected


def test_duration_may_be_a_numpy_number_and_t0_an_array(short_da):
    """`simulate` makes `duration` a Python float before its compiled core, which would trace
    a NumPy scalar (and could not build the output grid from it); an array `t0` is traced."""
    jax.jit(lambda c: simulate(c, np.float64(2.0))).lower(short_da)
    lowered = jax.jit(lambda c, t: simulate(c, 2.0, t0=t)).lower(short_da, jnp.asarray(0.5))
    assert lowered.out_info.ts.shape == (2001,)


def test_a_number_t0_is_traced_so_continuations_share_one_program():
    """`simulate(..., t0=float(...))` in a loop must not compile once per value: the wrapper makes
    a number `t0` an array before the compiled core. Counted by the core's jit cache."""
    from drilljax.simulation.simulate import _simulate

    case = drilljax.load_case("da", ["impactors.enabled=false", "simulation.lateral_modes=4",
                                     "simulation.torsional_modes=2"])
    sizes = []
    for t0 in (0.1, 0.2, np.float64(0.3)):
        res = simulate(case, 0.01, t0=t0)
        assert float(res.ts[0]) == pytest.approx(float(t0)) and float(res.ts[-1]) == pytest.approx(t0 + 0.01)
        sizes.append(_simulate._cached._cache_size())
    assert sizes[1] == sizes[0] and sizes[2] == sizes[0], sizes


def test_no_home_folder_means_no_cache(monkeypatch):
    monkeypatch.delenv("DRILLJAX_CACHE_DIR", raising=False)
    monkeypatch.delenv("XDG_CACHE_HOME", raising=False)

    def no_home():
        raise RuntimeError("Could not determine home directory.")

    monkeypatch.setattr(Path, "home", staticmethod(no_home))
    assert default_cache_dir() is None


def test_default_cache_dir_is_under_the_user_cache(monkeypatch, tmp_path):
    monkeypatch.delenv("DRILLJAX_CACHE_DIR", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert default_cache_dir() == tmp_path / "drilljax" / "xla"
    monkeypatch.delenv("XDG_CACHE_HOME")
    monkeypatch.setenv("HOME", str(tmp_path))
    assert default_cache_dir() == tmp_path / ".cache" / "drilljax" / "xla"


def test_a_folder_jax_has_is_kept(compilation_cache, tmp_path):
    """The test run's cache (tests/conftest.py) is already set: enabling another keeps it."""
    if compilation_cache is None:
        pytest.skip("the test run's cache is off (DRILLJAX_CACHE_DIR=off)")
    assert enable_compilation_cache(tmp_path / "other") == Path(jax.config.jax_compilation_cache_dir)
    assert Path(jax.config.jax_compilation_cache_dir) == compilation_cache
    assert not (tmp_path / "other").exists()


def _cli(cache, *args):
    env = dict(os.environ, DRILLJAX_CACHE_DIR=str(cache), JAX_EXPLAIN_CACHE_MISSES="1", JAX_LOG_COMPILES="1")
    env.pop("JAX_COMPILATION_CACHE_DIR", None)  # a cache of the caller's would win over DRILLJAX_CACHE_DIR
    p = subprocess.run([sys.executable, "-m", "drilljax.cli.main", *args], env=env, capture_output=True, text=True,
                       stdin=subprocess.DEVNULL)
    assert p.returncode == 0, p.stderr[-2000:]
    return p


def test_the_command_line_stores_a_run_and_loads_it_in_the_next_process(tmp_path):
    cache = tmp_path / "xla"
    args = ("simulate", "da", "--duration", "2", "--json")
    first = _cli(cache, *args)
    assert "PERSISTENT COMPILATION CACHE MISS for 'jit__simulate'" in first.stderr
    assert any(f.name.startswith("jit__simulate-") for f in cache.iterdir())
    second = _cli(cache, *args)
    assert "Persistent compilation cache hit for 'jit__simulate'" in second.stderr
    assert "COMPILATION CACHE MISS for 'jit__simulate'" not in second.stderr
    assert json.loads(second.stdout) == json.loads(first.stdout)


def test_drilljax_cache_dir_off_stores_nothing(tmp_path):
    p = _cli("off", "modes", "da", "--count", "3", "--json")
    assert "Persistent compilation cache hit" not in p.stderr
    assert "PERSISTENT COMPILATION CACHE MISS" not in p.stderr  # no cache consulted at all
    assert json.loads(p.stdout)


@pytest.mark.parametrize("flags, tty, duration, shown", [
    ((), True, 100.0, True),       # a long run on a terminal
    ((), True, 10.0, False),       # a short one: no bar, so its program can be cached
    ((), False, 100.0, False),     # not a terminal
    (("--progress",), False, 2.0, True),
    (("--no-progress",), True, 100.0, False),
    (("--json",), True, 100.0, False),
])
def test_simulate_shows_a_progress_bar_for_long_runs_on_a_terminal(monkeypatch, flags, tty, duration, shown):
    from drilljax.cli.commands import shows_progress
    from drilljax.cli.parser import build_parser

    args = build_parser().parse_args(["simulate", "da", *flags])
    monkeypatch.setattr(sys.stderr, "isatty", lambda: tty)
    assert shows_progress(args, duration) is shown


def test_progress_and_no_progress_exclude_each_other(capsys):
    from drilljax.cli import main as cli

    assert cli.main(["simulate", "da", "--progress", "--no-progress"]) == 2
    assert "not allowed with argument --progress" in capsys.readouterr().err


@pytest.mark.parametrize("variants", [
    # the paper's runs without dampers: Coulomb / Stribeck bit, with and without Kxy
    [OFF, OFF + STRIBECK, OFF + KXY, OFF + STRIBECK + KXY],
    # with dampers: other masses, clearances, damper friction, spin and bit law
    [(EVEN,), (MODE,), ST_MU035, KXY_D20, (*KXY_D20, *STRIBECK)],
])
def test_cases_that_differ_only_in_values_share_one_program(variants):
    """The runs `drilljax reproduce` groups here differ in values only (the bit law is data,
    `Bit.law`), so a function compiled on a case traces once for all of them, as `simulate`
    does. Counted by tracing a function of the case, which is what keys the compiled program."""
    import equinox as eqx

    traced = []

    @eqx.filter_jit
    def spin(case):
        traced.append(case.bit.law)
        return case.spin

    for overrides in variants:
        spin(drilljax.load_case("da", list(overrides)))
    assert len(traced) == 1


def test_the_bit_law_is_data_read_back_by_name():
    case = drilljax.load_case("da", list(STRIBECK))
    assert case.bit.model == "stribeck" and int(case.bit.law) == 1
    assert drilljax.load_case("da", ["bit.model='none'"]).bit.model == "none"
