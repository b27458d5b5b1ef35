"""The persistent compilation cache (`drilljax.cache`): simulations compile to programs JAX can
store, the command line stores them and a later process loads them, with the same results."""

import json
import os
import subprocess
import sys
from pathlib import Path

import jax
import pytest

import drilljax
from drilljax.cache import default_cache_dir, enable_compilation_cache
from drilljax.simulate import simulate


@pytest.fixture(scope="module")
def short_da():
    return drilljax.load_case("da", ["simulation.duration=2.0"])


def test_a_simulation_compiles_without_host_callbacks(short_da):
    """JAX does not store a program that calls back into Python. drilljax sets EQX_ON_ERROR=nan
    so that diffrax's checks of the output times need no callback; a progress bar does need one."""
    assert os.environ["EQX_ON_ERROR"] == "nan"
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
    p = subprocess.run([sys.executable, "-m", "drilljax.cli", *args], env=env, capture_output=True, text=True,
                       stdin=subprocess.DEVNULL)
    assert p.returncode == 0, p.stderr[-2000:]
    return p


def test_the_command_line_stores_a_run_and_loads_it_in_the_next_process(tmp_path):
    cache = tmp_path / "xla"
    args = ("simulate", "da", "--duration", "2", "--json")
    first = _cli(cache, *args)
    assert "PERSISTENT COMPILATION CACHE MISS for 'jit_simulate'" in first.stderr
    assert any(f.name.startswith("jit_simulate-") for f in cache.iterdir())
    second = _cli(cache, *args)
    assert "Persistent compilation cache hit for 'jit_simulate'" in second.stderr
    assert "COMPILATION CACHE MISS for 'jit_simulate'" not in second.stderr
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
    from drilljax import cli

    args = cli.build_parser().parse_args(["simulate", "da", *flags])
    monkeypatch.setattr(sys.stderr, "isatty", lambda: tty)
    assert cli._progress(args, duration) is shown


def test_progress_and_no_progress_exclude_each_other():
    from drilljax import cli

    assert cli.main(["simulate", "da", "--progress", "--no-progress"]) == 2
