r"""Gradients of design objectives through impacting, chaotic motion.

Two estimators, both returning a `GradientEstimate` (value, gradient, standard
error, cost and a flag that is set, with a reason, when the number should not
be trusted):

- `spsa`: a zeroth-order estimator for transients whose tangents blow up
  (impacts, stick-slip). Each *pair* perturbs every parameter at once by
  ``+sigma * delta`` and ``-sigma * delta`` (``delta`` a random vector of +/-1,
  SPSA-style) and runs both from the **same** random start (common random
  numbers: the same PRNG key for `drilljax.design.objectives.run`), so that what the
  start contributes to the objective cancels in the difference. Pairs are
  `jax.vmap`\ ped in batches and added until the standard error is small enough.
- `ad_gradient` (`drilljax.design.autodiff`, re-exported here): plain automatic
  differentiation through one simulation, with a **guard** that measures how fast
  the trajectory's tangent grows and flags the gradient when it is larger than any
  smooth response would give.

`objective_fn` glues a `DesignSpace`, a base case and an objective into the
``f(params, key) -> (value, ok)`` that `spsa` takes, and `central_differences`
computes brute-force common-random-number differences with the same compiled
batch (for checking either estimator).

Why not plain AD everywhere: the tangents of an impacting transient grow
exponentially with the simulated time, so reverse-mode gradients of a whirl
objective through it grow by many orders of magnitude within a second or two of
impacts; averaging them over an ensemble does not tame them, and differentiating
only a short late window is biased (the guard of `ad_gradient` detects the
growth; docs/validation.md, "Design layer"). The exact derivative of a chaotic
trajectory is dominated by its exponential divergence; what a designer wants is
the slope of the *ensemble mean*, which is smooth, and which a finite-difference
estimator with common random numbers measures directly.
"""

from __future__ import annotations

import functools
from collections.abc import Callable

import jax
import jax.numpy as jnp
import numpy as np
from jax.flatten_util import ravel_pytree

from drilljax.design.autodiff import DEFAULT_GROWTH_THRESHOLD, GUARD_CHANNELS, ad_gradient
from drilljax.design.estimate import GradientEstimate
from drilljax.design.objectives import Objective, run
from drilljax.model.case import Case
from drilljax.simulation.starts import DEFAULT_SPREAD

__all__ = ["DEFAULT_GROWTH_THRESHOLD", "GUARD_CHANNELS", "GradientEstimate", "ad_gradient", "central_differences",
           "objective_fn", "spsa"]


# --- stochastic (SPSA) estimator -----------------------------------------------------------------


@functools.lru_cache(maxsize=32)
def _batch_fn(f: Callable, center: bool):
    """The jitted batch of one `spsa` round for `f` (cached: one compilation per `f` and batch size).

    ``(params, sigma, deltas (b, d), keys_plus (b,), keys_minus (b,)) -> (f+, f-, ok+, ok-[, f0, ok0])``;
    all ``2 b`` (or ``3 b``) runs go through one `jax.vmap`, so they share one batched solve.
    """

    def batch(params, sigma, deltas, kp, km):
        flat, unravel = ravel_pytree(params)
        b = deltas.shape[0]
        zs = [flat + sigma * deltas, flat - sigma * deltas]
        ks = [kp, km]
        if center:
            zs.append(jnp.broadcast_to(flat, deltas.shape))
            ks.append(kp)

        def one(z, k):
            v, ok = f(unravel(z), k)
            return jnp.asarray(v, dtype=float).reshape(()), jnp.asarray(ok, dtype=bool).reshape(())

        v, ok = jax.vmap(one)(jnp.concatenate(zs), jnp.concatenate(ks))
        return tuple(v[i * b:(i + 1) * b] for i in range(len(zs))) + tuple(ok[i * b:(i + 1) * b]
                                                                            for i in range(len(zs)))

    return jax.jit(batch)


def _flat_sigma(sigma, flat, params) -> np.ndarray:
    if np.ndim(sigma) == 0 and not isinstance(sigma, dict):
        s = np.full(flat.shape, float(sigma))
    else:
        s = np.asarray(ravel_pytree(jax.tree.map(lambda p, x: jnp.broadcast_to(x, jnp.shape(p)), params, sigma))[0])
    if not np.all(np.isfinite(s)) or np.any(s <= 0):
        raise ValueError("sigma: every perturbation size must be finite and > 0")
    return s


def _stats(samples: np.ndarray):
    """Mean and standard error of the mean over axis 0 (NaN with fewer than 2 samples)."""
    n = samples.shape[0]
    if n == 0:
        return np.full(samples.shape[1:], np.nan), np.full(samples.shape[1:], np.nan)
    mean = samples.mean(0)
    if n < 2:
        return mean, np.full(samples.shape[1:], np.inf)
    return mean, samples.std(0, ddof=1) / np.sqrt(n)


def _converged(samples: np.ndarray, g: np.ndarray, s: np.ndarray, rel_tol: float, rule: str) -> bool:
    if not (np.all(np.isfinite(g)) and np.all(np.isfinite(s))):
        return False
    if rule == "norm":
        return bool(np.linalg.norm(s) <= rel_tol * np.linalg.norm(g))
    if rule == "component":
        return bool(np.all(s <= rel_tol * np.abs(g)))
    norm = np.linalg.norm(g)
    if norm == 0:
        return False
    _, s_proj = _stats(samples @ (g / norm)[:, None])
    unbiased = np.sqrt(max(norm**2 - np.sum(s**2), 0.0))  # E||g_hat||^2 = ||g||^2 + sum(stderr^2)
    return bool(s_proj[0] <= rel_tol * unbiased)


RULES = ("projection", "norm", "component")


def spsa(f: Callable, params, key, *, sigma, pairs: int = 16, max_pairs: int = 256, rel_tol: float = 0.25,
         batch: int | None = None, keys=None, rule: str = "projection", crn: bool = True, center: bool = False,
         max_failed: float = 0.1) -> GradientEstimate:
    r"""Antithetic simultaneous-perturbation estimate of the gradient of ``E_key f(params, key)``.

    **Arguments:**

    - `f`: ``f(params, prng_key) -> (value, ok)``, a jax function of an unconstrained parameter
      pytree (e.g. from `DesignSpace.to_unconstrained`; see `objective_fn`) and of the key of the
      random start; ``ok`` false marks a failed run.
    - `key`: PRNG key for the perturbation signs (and the random starts, unless `keys` is given).
    - `sigma`: perturbation size in unconstrained units, a scalar or a pytree like `params`. The
      estimate has an ``O(sigma^2)`` bias (third derivatives) and a variance that grows like
      ``1/sigma^2`` for noise the pair does not share, so `sigma` trades one against the other;
      about 8 % of a parameter's range (0.3-0.5 for a logit-mapped bound) is a good start.
    - `pairs`: pairs before the stopping rule is first checked; `max_pairs`: most pairs.
    - `rel_tol`: requested standard error as a fraction of the gradient (see `rule`).
    - `batch`: pairs per vmapped batch (default `pairs`); each batch is ``2 batch`` runs in one
      `jax.vmap`, compiled once and reused for every round and every later call with the same `f`
      object and batch size (so build `f` once, e.g. with `objective_fn`, and keep it).
    - `keys`: fixed PRNG keys for the random starts, one per pair in order; the estimate then
      uses at most ``len(keys)`` pairs (a start is never reused by two pairs, so that pairs stay
      independent and the standard error honest).
    - `rule`: the stopping rule, checked after each batch once `pairs` pairs (or all the `keys`) are in (a
      per-component rule alone would never stop where a true slope is ~0, so the default looks at
      the gradient as a vector):

      - ``"projection"`` (default): the standard error of the per-pair estimates projected on
        the estimated direction ``u = g / ||g||``, i.e. of the slope along ``u``, is at most
        ``rel_tol`` times ``sqrt(||g||^2 - ||stderr||^2)`` (the length of the gradient with the
        noise's share of ``||g||^2`` taken out, so that pure noise, which ``u`` follows by
        construction, does not stop it). The step an optimiser takes along ``-g`` is then known
        to ~``rel_tol``. Its cost does not grow with the number of parameters ``d``: without
        noise the projected variance is at most ``2 ||g||^2``, so ~``2 / rel_tol^2`` pairs
        (32 at 0.25), more with noise. The direction's error across ``u`` is not bounded by it
        (each component's ``stderr`` still says how large it is).
      - ``"norm"``: ``||stderr||_2 <= rel_tol * ||g||_2``, the error of the whole vector: every
        component to within ``rel_tol ||g||``; it costs ~``d / rel_tol^2`` pairs even without
        noise (SPSA's cross terms). Both vector rules depend on the parameters' scaling, which is
        why they should be unconstrained, O(1) quantities.
      - ``"component"``: ``stderr_i <= rel_tol * |g_i|`` for every component; components whose
        slope is ~0 keep it going to `max_pairs`.

      Hitting `max_pairs` without meeting the rule is not an error: the estimate keeps its honest
      standard error and ``converged=False``.
    - `crn`: common random numbers (the same start key for both runs of a pair). ``False`` gives
      each run of a pair its own start; only for comparison, it is much noisier.
    - `center`: also run ``f(params, key_i)`` for each pair's start (50 % more runs) and return
      their mean as the value.
    - `max_failed`: largest fraction of failed pairs before the estimate is flagged.

    **Estimator.** Pair ``i`` with signs ``delta_i`` and start ``k_i`` gives
    ``g_i = (f(z + sigma delta_i, k_i) - f(z - sigma delta_i, k_i)) / (2 sigma) * delta_i``
    (componentwise; ``1/delta = delta``); ``grad`` is the mean of the ``g_i`` and ``stderr`` their
    standard deviation over ``sqrt(n)``. For a smooth ``f`` it is unbiased to ``O(sigma^2)``: the
    cross terms ``g_j sigma_j / sigma_i delta_i delta_j`` average out, and only add variance.

    **Value.** Without `center`, ``value`` is the mean over pairs of ``(f+ + f-) / 2``: the
    objective *smoothed* over the perturbations, ``f(z) + sum_j sigma_j^2 H_jj / 2 + O(sigma^4)``
    (``H`` the Hessian of the ensemble mean), at no extra cost. With `center` it is the
    unbiased mean of ``f(z, k_i)`` over the same starts.

    **Failures.** A pair with a failed or non-finite run is dropped (both runs: the pair's
    difference is what carries the signal). Dropping is only unbiased if failures do not depend
    on the parameters; if more than `max_failed` of the pairs fail the estimate is flagged (and
    the rounds stop, since more runs would not make it usable); with fewer than two good pairs
    it is flagged too.
    """
    if rule not in RULES:
        raise ValueError(f"rule: must be one of {', '.join(RULES)}, got {rule!r}")
    if pairs < 2 or max_pairs < pairs:
        raise ValueError(f"pairs: need 2 <= pairs <= max_pairs, got pairs={pairs}, max_pairs={max_pairs}")
    if not rel_tol > 0:
        raise ValueError(f"rel_tol: must be > 0, got {rel_tol}")
    params = jax.tree.map(lambda x: jnp.asarray(x, dtype=float), params)
    flat, unravel = ravel_pytree(params)
    flat = np.asarray(flat, dtype=float)
    d = flat.shape[0]
    sig = _flat_sigma(sigma, flat, params)
    cap = max_pairs
    if keys is not None:
        keys = jnp.asarray(keys) if not isinstance(keys, jax.Array) else keys
        cap = min(max_pairs, keys.shape[0])
        if cap < 2:
            raise ValueError("keys: need at least 2 keys")
    first = min(pairs, cap)  # the stopping rule is checked from here on
    b = int(batch or first)
    fn = _batch_fn(f, bool(center))
    k_delta, k_start = jax.random.split(key)
    params_j = jax.tree.map(lambda x: jnp.asarray(x, dtype=float), params)  # one signature: no weak types
    sig_j = jnp.asarray(sig)

    samples, mids, centers, n_eval, n_fail, runs, rnd = [], [], [], 0, 0, 0, 0
    g = s = np.full(d, np.nan)
    converged = False
    while n_eval < cap:
        deltas = jax.random.rademacher(jax.random.fold_in(k_delta, rnd), (b, d), dtype=float)
        if keys is None:
            kp = jax.random.split(jax.random.fold_in(k_start, rnd), b)
        else:
            idx = np.minimum(n_eval + np.arange(b), keys.shape[0] - 1)
            kp = keys[idx]
        km = kp if crn else jax.vmap(lambda k: jax.random.fold_in(k, 1))(kp)
        out = jax.device_get(fn(params_j, sig_j, deltas, kp, km))
        runs += (3 if center else 2) * b
        rnd += 1
        take = min(b, cap - n_eval)
        fp, fm = out[0][:take], out[1][:take]
        okp, okm = out[3 if center else 2][:take], out[4 if center else 3][:take]
        good = okp & okm & np.isfinite(fp) & np.isfinite(fm)
        n_eval += take
        n_fail += int(take - good.sum())
        dl = np.asarray(deltas)[:take][good]
        samples.append(((fp - fm)[good] / 2)[:, None] * dl / sig[None, :])
        mids.append(((fp + fm) / 2)[good])
        if center:
            fc, okc = out[2][:take], out[5][:take]
            centers.append(fc[okc & np.isfinite(fc)])
        g, s = _stats(np.concatenate(samples))
        if n_fail > max_failed * n_eval and n_eval >= first:
            break
        if n_eval >= first and _converged(np.concatenate(samples), g, s, rel_tol, rule):
            converged = True
            break
    vals = np.concatenate(centers if center else mids)
    value, value_se = _stats(vals[:, None])
    n_good = n_eval - n_fail
    reasons = []
    if n_fail > max_failed * n_eval:
        reasons.append(f"{n_fail} of {n_eval} pairs failed (more than {max_failed:.0%})")
    if n_good < 2:
        reasons.append(f"only {n_good} successful pairs")
    elif not (np.all(np.isfinite(g)) and np.all(np.isfinite(s))):
        reasons.append("non-finite estimate")
    return GradientEstimate(
        value=jnp.asarray(value[0]), grad=unravel(jnp.asarray(g)), stderr=unravel(jnp.asarray(s)),
        value_stderr=jnp.asarray(value_se[0]), runs=runs, pairs=n_good, ok=n_fail == 0,
        flagged=bool(reasons), reason="; ".join(reasons), converged=converged and not reasons, method="spsa",
    )


def central_differences(f: Callable, params, keys, *, step, batch: int | None = None) -> GradientEstimate:
    """Brute-force gradient of the ensemble mean ``mean_k f(params, k)`` over `keys`: central
    differences, one parameter at a time, each run pair from the same start (common random
    numbers). ``stderr`` is the spread of the per-start differences over ``sqrt(len(keys))``.

    Costs ``2 d len(keys)`` runs (``d`` parameters); it reuses the compiled batch of `spsa`
    for the same `f` when `batch` matches (both default to 16 pairs, 32 runs). A start whose
    pair failed is dropped for that component; ``value`` is the mean of all the midpoints.
    """
    flat, unravel = ravel_pytree(params)
    d = flat.shape[0]
    keys = jnp.asarray(keys) if not isinstance(keys, jax.Array) else keys
    K = keys.shape[0]
    sig = _flat_sigma(step, np.asarray(flat), params)
    jobs = [(j, i) for j in range(d) for i in range(K)]
    b = int(batch or min(len(jobs), 16))
    fn = _batch_fn(f, False)
    per = [[] for _ in range(d)]
    mids, runs, fails = [], 0, 0
    for lo in range(0, len(jobs), b):
        chunk = jobs[lo:lo + b]
        pad = chunk + [chunk[-1]] * (b - len(chunk))
        deltas = np.zeros((b, d))
        for r, (j, _) in enumerate(pad):
            deltas[r, j] = 1.0
        kp = keys[np.array([i for _, i in pad])]
        fp, fm, okp, okm = jax.device_get(fn(jax.tree.map(jnp.asarray, params), jnp.asarray(sig),
                                             jnp.asarray(deltas), kp, kp))
        runs += 2 * b
        for r, (j, _) in enumerate(chunk):
            if okp[r] and okm[r] and np.isfinite(fp[r]) and np.isfinite(fm[r]):
                per[j].append((fp[r] - fm[r]) / (2 * sig[j]))
                mids.append((fp[r] + fm[r]) / 2)
            else:
                fails += 1
    stats = [_stats(np.asarray(p, dtype=float)[:, None]) for p in per]
    g = np.array([m[0] for m, _ in stats])
    s = np.array([e[0] for _, e in stats])
    value, value_se = _stats(np.asarray(mids, dtype=float)[:, None])
    flagged = fails > 0 or not np.all(np.isfinite(g))
    return GradientEstimate(
        value=jnp.asarray(value[0]), grad=unravel(jnp.asarray(g)), stderr=unravel(jnp.asarray(s)),
        value_stderr=jnp.asarray(value_se[0]), runs=runs, pairs=min(len(p) for p in per), ok=fails == 0,
        flagged=bool(flagged), reason=f"{fails} of {len(jobs)} difference pairs failed" if flagged else "",
        method="central_differences",
    )


def objective_fn(base_case: Case, space, objective, *, duration: float | None = None,
                 spread: float = DEFAULT_SPREAD) -> Callable:
    """``f(params, key) -> (value, ok)`` for `spsa`: the unconstrained parameters `params` of
    `space` (a `drilljax.design.space.DesignSpace`) applied to `base_case`, run from the random start
    of `key` (`drilljax.design.objectives.run`; ``key=None``: the case's own start) for `duration`
    (default: the case's), and scored by `objective`: an `Objective`, or a function
    ``(case, key) -> (value, ok)`` such as `drilljax.design.objectives.robust` returns."""

    def f(params, key):
        case = space.apply_unconstrained(base_case, params)
        if isinstance(objective, Objective):
            r = run(case, key, duration=duration, spread=spread)
            return objective(case, r), r.ok
        return objective(case, key)

    return f
