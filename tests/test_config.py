"""drilljax's process-wide JAX configuration (`drilljax._config`)."""

import os
import subprocess
import sys

import pytest

PROBE = "import os, drilljax, jax; print(os.environ.get('XLA_FLAGS', '')); print(jax.numpy.ones(1).dtype)"


def _probe(**env):
    base = {k: v for k, v in os.environ.items() if k not in ("XLA_FLAGS", "DRILLJAX_XLA_EIGEN_THREADS")}
    out = subprocess.run([sys.executable, "-c", PROBE], env={**base, **env, "JAX_PLATFORMS": "cpu"},
                         capture_output=True, text=True, check=True, stdin=subprocess.DEVNULL)
    flags, dtype = out.stdout.split("\n")[:2]
    return flags.split(), dtype


@pytest.mark.parametrize("given", ["", "--xla_force_host_platform_device_count=4"])
def test_eigen_pool_is_turned_off_and_other_flags_kept(given):
    flags, dtype = _probe(XLA_FLAGS=given)
    assert "--xla_cpu_multi_thread_eigen=false" in flags
    assert set(given.split()) <= set(flags)
    assert dtype == "float64"


def test_a_users_own_eigen_setting_and_the_opt_out_are_respected():
    flags, _ = _probe(XLA_FLAGS="--xla_cpu_multi_thread_eigen=true")
    assert flags == ["--xla_cpu_multi_thread_eigen=true"]
    flags, _ = _probe(DRILLJAX_XLA_EIGEN_THREADS="1")
    assert not any(f.startswith("--xla_cpu_multi_thread_eigen") for f in flags)
