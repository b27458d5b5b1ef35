"""Global JAX configuration: drilljax computes in float64 everywhere.

On the CPU, XLA's multi-threaded Eigen pool has been seen to wedge while a vmapped batch of
simulations is being read back: every worker thread parked waiting for work, the caller
waiting for the result, forever (jaxlib 0.10.2, two processes sharing two cores). drilljax's
programs are long chains of small operations that gain nothing from intra-op threads
(a batch of 8 two-second `da` runs: 10.75 s with the pool, 10.70 s without, one core), so
drilljax turns the pool off by adding ``--xla_cpu_multi_thread_eigen=false`` to
``XLA_FLAGS`` before the backend starts. A value of the flag already in ``XLA_FLAGS`` is left
as it is, and ``DRILLJAX_XLA_EIGEN_THREADS=1`` keeps the pool. The flag only reaches XLA if
drilljax is imported before the first JAX computation of the process.
"""

import os

_EIGEN_FLAG = "--xla_cpu_multi_thread_eigen"
if os.environ.get("DRILLJAX_XLA_EIGEN_THREADS") != "1" and _EIGEN_FLAG not in os.environ.get("XLA_FLAGS", ""):
    os.environ["XLA_FLAGS"] = f"{os.environ.get('XLA_FLAGS', '')} {_EIGEN_FLAG}=false".strip()

import jax  # noqa: E402  (after XLA_FLAGS)

jax.config.update("jax_enable_x64", True)
