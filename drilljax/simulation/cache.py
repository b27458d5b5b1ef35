"""A persistent cache of compiled programs, so that a second process skips XLA's compilation.

Compiling a simulation takes most of a short run's time on the CPU, far more than tracing it
or running it (benchmarks/README.md, `bench_startup.py`). JAX can keep compiled programs on disk
and load them in a later process whose program is the same (`jax_compilation_cache_dir`); a case
with other values but the same structure (switches, counts, duration, save rate) compiles to the
same program. The command line turns the cache on (`drilljax.cli.main`); a script or notebook
calls `enable_compilation_cache`.

JAX will not store a program that calls back into Python. Equinox's run-time checks do unless
``EQX_ON_ERROR`` says otherwise (diffrax checks its output times that way), so `drilljax._config`
sets ``EQX_ON_ERROR=nan`` before equinox is imported (see there).

Where: ``DRILLJAX_CACHE_DIR`` if set (empty or ``off``: no cache), else
``$XDG_CACHE_HOME/drilljax/xla`` (``~/.cache/drilljax/xla``). A cache folder JAX was given
already (``JAX_COMPILATION_CACHE_DIR``, or ``jax.config``) is left as it is. The folder may be
deleted at any time; entries are keyed by the program, jaxlib's version and XLA's flags.
"""

from __future__ import annotations

import importlib.util
import os
import warnings
from pathlib import Path

import jax

ENV = "DRILLJAX_CACHE_DIR"
OFF = ("", "off", "0", "false", "no")
# Keep every program, however quickly it compiles (JAX's default keeps those of 1 s or more): the
# summary metrics are many small programs, each quick to compile but costly together, and small on
# disk (benchmarks/README.md, `bench_startup.py`, gives the cache folder's size).
MIN_COMPILE_TIME_S = 0.0
# Least recently used entries go beyond this (JAX's eviction, which locks the folder with filelock)
MAX_SIZE_BYTES = 2 << 30


def default_cache_dir() -> Path | None:
    """The folder drilljax caches compiled programs in: ``DRILLJAX_CACHE_DIR`` (None if it is
    empty or ``off``), else ``$XDG_CACHE_HOME/drilljax/xla``, ``~/.cache/drilljax/xla`` (None
    if this user has no home folder)."""
    if ENV in os.environ:
        value = os.environ[ENV].strip()
        return None if value.lower() in OFF else Path(value).expanduser()
    base = os.environ.get("XDG_CACHE_HOME")
    if not base:
        try:
            base = Path.home() / ".cache"
        except RuntimeError:  # no HOME and no home directory for this user (e.g. docker --user)
            return None
    return Path(base) / "drilljax" / "xla"


def enable_compilation_cache(directory: str | os.PathLike | None = None) -> Path | None:
    """Keep compiled programs in `directory` (default `default_cache_dir`) for later processes.

    Returns the folder in use, or None where the cache stays off (``DRILLJAX_CACHE_DIR=off``
    and no `directory`, or a folder that cannot be created). A folder JAX was given already is
    kept and returned, with its settings. Otherwise every program is stored
    (`MIN_COMPILE_TIME_S`) and the folder is held to `MAX_SIZE_BYTES`, unless
    ``JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS`` or ``JAX_COMPILATION_CACHE_MAX_SIZE`` say otherwise.
    """
    current = jax.config.jax_compilation_cache_dir
    if current:
        return Path(current)
    folder = default_cache_dir() if directory is None else Path(directory).expanduser()
    if folder is None:
        return None
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError:
        return None
    if not os.access(folder, os.W_OK | os.X_OK):
        return None
    if "JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS" not in os.environ:
        jax.config.update("jax_persistent_cache_min_compile_time_secs", MIN_COMPILE_TIME_S)
    if "JAX_COMPILATION_CACHE_MAX_SIZE" not in os.environ and importlib.util.find_spec("filelock"):
        jax.config.update("jax_compilation_cache_max_size", MAX_SIZE_BYTES)
    jax.config.update("jax_compilation_cache_dir", str(folder))
    if _equinox_raises():
        warnings.warn("equinox's run-time checks raise in this process (EQX_ON_ERROR=raise, or equinox was "
                      "imported before drilljax), so they call back into Python and JAX will not cache "
                      "simulations", stacklevel=2)
    return folder


def _equinox_raises() -> bool:
    """Whether equinox's checks raise (through a callback) in this process: its mode is read
    when equinox is imported, so `drilljax._config`'s ``EQX_ON_ERROR=nan`` may have come late."""
    try:
        from equinox import _errors
    except ImportError:  # a future equinox that moved it: nothing to say
        return False
    return getattr(_errors, "EQX_ON_ERROR", "nan") in ("raise", "breakpoint")
