"""Process-wide JAX configuration: float64 everywhere, random keys that do not depend on how
many are split off, and a CPU thread pool that cannot wedge.

**The CPU pool.** With jaxlib 0.10.2, batched LAPACK kernels on the CPU split their batch into
tasks on XLA's intra-op thread pool and then block that thread until the tasks are done
(``ParallelBatchMap``). When as many such kernels run at once as the pool has threads, every
thread waits and none runs the tasks: the process hangs for good, all threads asleep, each one
blocked in a kernel's batch (e.g. ``EigenvalueDecompositionSymmetric`` → ``ParallelBatchMap`` →
``BlockingCounter::Wait``). drilljax runs into this whenever a vmapped batch changes the model's
matrices, e.g. an spsa gradient or a sweep over impactor masses (the impactors' weight changes
the stress stiffening and so the modal basis). With a pool of one thread the kernels run their
batch inline and cannot block (benchmarks/README.md, "Known problem: the vmapped batch can hang
on CPU").

So, on the CPU, drilljax sets ``PJRT_NPROC=1`` (the size XLA gives its CPU pools) before the
backend starts. drilljax's programs are long chains of small operations that gain little from
that pool; what it costs is parallelism between forced host devices, which a sweep sharded over
them then no longer runs fully in parallel (benchmarks/README.md). It is left alone if
``PJRT_NPROC`` or ``NPROC`` is set already (``PJRT_NPROC`` = the number of cores restores XLA's
default), or if an accelerator plugin is installed and ``JAX_PLATFORMS`` is not ``cpu``. It only
takes effect if drilljax is imported before the first JAX computation of the process.

**Equinox's run-time checks.** `eqx.error_if` raises through a callback into Python by default,
and JAX does not keep a program with callbacks in its persistent compilation cache
(`drilljax.simulation.cache`). Every diffrax solve that saves at given times checks them that
way (that they are ordered and inside the interval), so no simulation could be cached. drilljax
therefore sets ``EQX_ON_ERROR=nan`` unless it is set already: a check that fails turns its
outputs into NaN instead of raising. Those two checks are the only ones in the program of
`drilljax.simulate` (`drilljax.simulation.simulate`), and drilljax builds its output times
ordered and inside the run; its solves run with ``throw=False`` and report failure in their
result codes either way. It takes effect only if drilljax is imported before equinox;
``EQX_ON_ERROR=raise`` in the environment restores raising, and the cache then skips those
programs.

**One-shot programs.** `ONE_SHOT` is the XLA compiler option for programs that run once per
call on small data (the modal analysis, a run's summary): without the backend's optimisation
passes they compile in about 60 % of the time and run as fast, since their time is spent in
LAPACK calls and a few reductions (benchmarks/README.md, "bench_startup.py"). The simulation's
own program keeps every pass: its vector field runs thousands of times. JAX takes compiler
options only on a top-level program, so only functions that are never traced inside another
(they return host values) use it.
"""

import jax  # noqa: E402  (after drilljax._env has set PJRT_NPROC)

from drilljax._env import SETTINGS

for _name, _value in SETTINGS.items():
    jax.config.update(_name, _value)

ONE_SHOT = {"xla_backend_optimization_level": 0}  # `compiler_options` of a one-shot program
