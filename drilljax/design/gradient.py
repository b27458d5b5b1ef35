"""The production design gradient: drilljax picks the method that means something for the case.

- If the case's synchronous-whirl fixed point (`drilljax.analysis.steady`) is reached and stable, a
  transient from any start ends on it, so its implicit-function-theorem gradient is the slope
  of the long-run whirl: exact, and about one fixed-point solve in cost (``method="steady"``).
  Only whirl metrics (``whirl_rms``/``whirl_peak``) have a fixed-point counterpart.
- Otherwise the motion is impacting and chaotic, plain AD through it is useless (its tangents
  grow exponentially: `drilljax.design.autodiff.ad_gradient` flags that), and drilljax uses the
  antithetic stochastic estimator with common random numbers (`drilljax.design.spsa.spsa`) on
  the ensemble-mean objective (``method="spsa"``).
"""

from __future__ import annotations

import functools
from collections.abc import Callable

import equinox as eqx
import jax
import jax.numpy as jnp

from drilljax.analysis.steady import steady_metrics
from drilljax.design.estimate import GradientEstimate
from drilljax.design.objectives import Objective, run
from drilljax.design.spsa import spsa
from drilljax.model.case import Case

STEADY_METRIC = {"whirl_rms": "rms", "whirl_peak": "amplitude"}


def choose_method(case: Case, objective: Objective) -> str:
    """``"steady"`` if `objective` is a whirl metric and the fixed point of `case` is reached
    and stable, else ``"spsa"``."""
    base = objective.name.rsplit("_", 1)[0] if objective.point else objective.name
    if base not in STEADY_METRIC:
        return "spsa"
    m = jax.jit(steady_metrics)(case)
    return "steady" if bool(m["ok"]) and bool(m["stable"]) else "spsa"


def design_gradient(case_fn: Callable[..., Case], params, objective: Objective, key, *, method: str = "auto",
                    sigma=0.3, duration: float | None = None, **spsa_kwargs) -> GradientEstimate:
    """Gradient of `objective` with respect to `params` (``case_fn(params) -> Case``).

    ``method="auto"`` applies `choose_method` at `params`; ``"steady"`` or ``"spsa"`` force one.
    `key` seeds the perturbations and random starts of `spsa` (ignored by ``"steady"``);
    `sigma`, `duration` and further keyword arguments go to `spsa`. Build `case_fn` once and
    reuse it: compiled batches are cached per function object.
    """
    if method == "auto":
        method = choose_method(case_fn(params), objective)
    if method == "steady":
        base = objective.name.rsplit("_", 1)[0]
        return steady_gradient(case_fn, params, f"{STEADY_METRIC[base]}_{objective.point}")
    if method != "spsa":
        raise ValueError(f"method: must be 'auto', 'steady' or 'spsa', got {method!r}")
    return spsa(_ensemble_objective(case_fn, objective, duration), params, key, sigma=sigma, **spsa_kwargs)


@functools.lru_cache(maxsize=16)
def _ensemble_objective(case_fn, objective, duration):
    """One function object per (case_fn, objective, duration), so `spsa` reuses its compiled batch
    (the 16 latest, like `drilljax.design.autodiff`'s compiled gradients)."""
    def f(params, prng_key):
        case = case_fn(params)
        r = run(case, prng_key, duration=duration)
        return objective(case, r), r.ok

    return f


def steady_gradient(case_fn, params, metric: str = "rms_D"):
    """Value and implicit-function-theorem gradient of a fixed-point metric with respect to
    `params` (``case_fn(params) -> Case``, e.g. ``lambda z: space.apply_unconstrained(base, z)``).

    Returns a `GradientEstimate` (``method="steady"``, zero standard error: the derivative is
    exact to the Newton tolerance). It is **flagged** when the fixed point was not reached or is
    unstable: a transient need not go there or stay there, so its slope need not be the motion's.
    """
    (value, m), grad = _steady_value_and_grad(_metric_fn(case_fn, metric), params)
    ok, stable = bool(m["ok"]), bool(m["stable"])
    reason = "" if ok and stable else ("fixed point not reached" if not ok else
                                       f"fixed point unstable (max Re = {float(m['max_real_eig']):.3g} /s)")
    return GradientEstimate(value=value, grad=grad, stderr=jax.tree.map(jnp.zeros_like, grad),
                            value_stderr=jnp.zeros(()), runs=1, pairs=0, ok=ok, flagged=bool(reason),
                            reason=reason, method="steady")


@functools.lru_cache(maxsize=64)
def _metric_fn(case_fn, metric: str):
    """One function object per (case_fn, metric), so the jitted gradient compiles once."""

    def f(p):
        m = steady_metrics(case_fn(p))
        return m[metric], m

    return f


@eqx.filter_jit
def _steady_value_and_grad(f, params):
    return jax.value_and_grad(f, has_aux=True)(params)
