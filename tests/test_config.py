"""drilljax's process-wide JAX configuration (`drilljax._config`)."""

import os
import subprocess
import sys

PROBE = "import os, drilljax, jax; print(os.environ.get('PJRT_NPROC', '-')); print(jax.numpy.ones(1).dtype)"


def _probe(**env):
    base = {k: v for k, v in os.environ.items() if k not in ("PJRT_NPROC", "NPROC")}
    out = subprocess.run([sys.executable, "-c", PROBE], env={**base, "JAX_PLATFORMS": "cpu", **env},
                         capture_output=True, text=True, check=True, stdin=subprocess.DEVNULL)
    nproc, dtype = out.stdout.split("\n")[:2]
    return nproc, dtype


def test_cpu_pool_has_one_thread_and_float64_is_on():
    assert _probe() == ("1", "float64")


def test_a_users_own_pool_size_is_kept():
    assert _probe(PJRT_NPROC="4")[0] == "4"
    assert _probe(NPROC="3")[0] == "-"  # XLA reads NPROC itself; drilljax adds nothing

