"""The process-wide settings drilljax makes before JAX starts, without importing JAX: imported
by ``import drilljax`` itself, so that they hold even where a script imports drilljax and then
computes with JAX before it calls drilljax (`drilljax._config` says what each one is for).

``PJRT_NPROC=1`` on the CPU, ``EQX_ON_ERROR=nan``, ``JAX_ENABLE_X64`` and
``JAX_THREEFRY_PARTITIONABLE`` are environment variables that JAX and equinox read when they are
imported; where JAX has been imported already, the two JAX settings are made through
``jax.config`` instead (the CPU pool then is what it is).
"""

import importlib.util
import os
import pkgutil
import sys


def _accelerator_plugin_installed() -> bool:
    """Whether a PJRT plugin (CUDA, ROCm, ...) or libtpu is installed."""
    try:
        import jax_plugins  # namespace package of the PJRT plugins
    except ImportError:
        pass
    else:
        if any(True for _ in pkgutil.iter_modules(jax_plugins.__path__)):
            return True
    return any(importlib.util.find_spec(m) is not None
               for m in ("jax_cuda12_plugin", "jax_cuda13_plugin", "jax_rocm7_plugin", "libtpu"))


def _one_thread_cpu_pool() -> bool:
    if "PJRT_NPROC" in os.environ or "NPROC" in os.environ:
        return False
    platforms = os.environ.get("JAX_PLATFORMS", "").strip().lower()
    return platforms == "cpu" or (not platforms and not _accelerator_plugin_installed())


if _one_thread_cpu_pool():
    os.environ["PJRT_NPROC"] = "1"
os.environ.setdefault("EQX_ON_ERROR", "nan")  # before equinox is imported: programs without callbacks

# float64 everywhere, and random keys that do not depend on how many are split off
# (`drilljax.simulation.starts.start_key`)
SETTINGS = {"jax_enable_x64": True, "jax_threefry_partitionable": True}
if "jax" in sys.modules:
    for _name, _value in SETTINGS.items():
        sys.modules["jax"].config.update(_name, _value)
else:
    for _name in SETTINGS:
        os.environ[_name.upper()] = "1"
