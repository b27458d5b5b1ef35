"""`GradientEstimate`: what every gradient method of drilljax returns (value, gradient,
standard error, cost, and a flag with its reason when the number should not be trusted)."""

from __future__ import annotations

import math

import equinox as eqx
import jax
import numpy as np
from jax.flatten_util import ravel_pytree


class GradientEstimate(eqx.Module):
    """A gradient estimate with its uncertainty and cost.

    - ``value``: the objective at the parameters (see the estimator for what exactly);
    - ``grad``: pytree like the parameters; ``stderr``: pytree like ``grad``, the standard
      error of each component (for `spsa` from the spread of the per-pair estimates; for
      `ad_gradient` zero: an exact derivative of one run, whose trust is the guard's);
    - ``value_stderr``: standard error of ``value`` (zero for one deterministic run);
    - ``runs``: forward simulations run (for `spsa` every run of every batch, discarded padding
      and failed pairs included: the cost; for `ad_gradient` see there);
    - ``pairs``: antithetic pairs in the estimate (`spsa`; 0 for `ad_gradient`);
    - ``ok``: every run succeeded; ``converged``: the stopping rule was met (`spsa`);
    - ``flagged`` and ``reason``: set when the estimate should not be used (too many failed
      runs, a failed solve, non-finite numbers, tangent growth over the guard's threshold);
    - ``growth``, ``growth_rate``: the AD guard's tangent growth and rate (1/s); NaN for `spsa`.
    """

    value: jax.Array
    grad: dict
    stderr: dict
    value_stderr: jax.Array
    runs: int = eqx.field(static=True)
    pairs: int = eqx.field(static=True)
    ok: bool = eqx.field(static=True)
    flagged: bool = eqx.field(static=True)
    reason: str = eqx.field(static=True, default="")
    converged: bool = eqx.field(static=True, default=True)
    method: str = eqx.field(static=True, default="")
    growth: float = eqx.field(static=True, default=math.nan)
    growth_rate: float = eqx.field(static=True, default=math.nan)

    @property
    def relative_stderr(self) -> float:
        """``||stderr|| / ||grad||`` (Euclidean norms over all components)."""
        g = np.asarray(ravel_pytree(self.grad)[0])
        s = np.asarray(ravel_pytree(self.stderr)[0])
        n = np.linalg.norm(g)
        return float(np.linalg.norm(s) / n) if n > 0 else math.inf

    def __str__(self) -> str:
        g = np.asarray(ravel_pytree(self.grad)[0])
        s = np.asarray(ravel_pytree(self.stderr)[0])
        comps = ", ".join(f"{a:.4g} +/- {b:.2g}" for a, b in zip(g, s, strict=True))
        flag = f"  FLAGGED: {self.reason}" if self.flagged else ""
        return (f"{self.method}: value {float(self.value):.6g} +/- {float(self.value_stderr):.2g}, "
                f"grad [{comps}], {self.runs} runs, {self.pairs} pairs{flag}")
