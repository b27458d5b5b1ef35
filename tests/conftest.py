import os

import jax
import pytest

jax.config.update("jax_enable_x64", True)

import drilljax  # noqa: E402,F401
from drilljax.simulation.cache import ENV as CACHE_ENV  # noqa: E402
from drilljax.simulation.cache import enable_compilation_cache  # noqa: E402


@pytest.fixture(scope="session", autouse=True)
def compilation_cache(tmp_path_factory):
    """One persistent compilation cache per test run, shared by its xdist workers and by the
    command lines the tests start (through ``DRILLJAX_CACHE_DIR``), so that a program compiled
    once in the run is loaded elsewhere in it. It lives in pytest's folder of the run (pytest
    keeps the last three), not in the user's cache; ``DRILLJAX_CACHE_DIR`` set by the caller
    (``off``, or a folder) is kept."""
    base = tmp_path_factory.getbasetemp()
    run = base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base  # the workers' common folder
    os.environ.setdefault(CACHE_ENV, str(run / "xla-cache"))
    return enable_compilation_cache()


@pytest.fixture(scope="module", autouse=True)
def drop_compiled_programs():
    """After each test file, drop the programs it compiled (later files load theirs from the
    run's disk cache): a worker that kept every program of the suite in memory ran out of the
    memory the compiler maps code into ("LLVM ERROR: Unable to allocate section memory")."""
    yield
    jax.clear_caches()


@pytest.fixture(scope="session")
def rob():
    return drilljax.load_case("rob")


@pytest.fixture(scope="session")
def da():
    return drilljax.load_case("da")


MAX_WORKERS = 4  # each worker compiles its own programs; beyond a few, compilation dominates


def pytest_xdist_auto_num_workers(config):
    """``-n auto`` (pyproject's addopts): one worker per CPU this process may use, at most
    `MAX_WORKERS`. The tests are single-threaded (drilljax gives XLA's CPU pool one thread),
    so two workers on two cores run the default suite in about two thirds of the time.
    ``PYTEST_XDIST_AUTO_NUM_WORKERS`` in the environment sets the number instead (e.g. where a
    CPU quota is smaller than the CPUs a process may use)."""
    if os.environ.get("PYTEST_XDIST_AUTO_NUM_WORKERS"):
        return int(os.environ["PYTEST_XDIST_AUTO_NUM_WORKERS"])
    return max(1, min(MAX_WORKERS, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity")
                      else (os.cpu_count() or 1)))
