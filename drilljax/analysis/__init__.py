"""Steady states and numerical studies on top of the simulation: the synchronous-whirl fixed
point in the turning frame (`steady`), shooting for stick-slip limit cycles (`periodic`) and
convergence under refinement (`convergence`). Imports the layers below."""

from drilljax import _config  # noqa: F401  (float64 and the CPU pool, before JAX starts)
