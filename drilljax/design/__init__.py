"""Damper design: the design space and its unconstrained maps (`space`), named objectives
(`objectives`), gradient estimates (`estimate`, `spsa`, `autodiff`, and `gradient`, which picks
one per case), and vmapped, chunked, sharded, resumable sweeps (`grid`, `checkpoint`, `sweep`).
Imports the layers below."""

from drilljax import _config  # noqa: F401  (float64 and the CPU pool, before JAX starts)
