"""Plain automatic differentiation of an objective through one simulation, with a **guard**
that measures how fast the trajectory's tangent grows (forward-mode tangents of the saved
channels, relative to each channel's scale) and flags the gradient when the growth exceeds
a threshold that no smooth response would reach. Usable for short windows or non-impacting
motion; for impacting, stick-slipping transients the guard trips and `drilljax.design.spsa.spsa`
or the steady state (`drilljax.analysis.steady`) is the method to use."""

from __future__ import annotations

import functools
import math
from collections.abc import Callable

import diffrax
import jax
import jax.numpy as jnp
import numpy as np
from jax.flatten_util import ravel_pytree

from drilljax.design.estimate import GradientEstimate
from drilljax.design.objectives import Objective
from drilljax.model.case import Case
from drilljax.simulation.simulate import result_message, simulate
from drilljax.simulation.starts import DEFAULT_SPREAD, case_start

GUARD_CHANNELS = ("lateral", "bit_speed", "damper_speed", "impactor_rel")
DEFAULT_GROWTH_THRESHOLD = 1e3


def _tangent_norms(primal: dict, tangent: dict):
    """Relative tangent size at each output time: for each channel of `GUARD_CHANNELS`, the RMS
    over its components of ``tangent / scale`` with ``scale`` the RMS of the primal channel over
    the whole run; the largest channel at each time."""
    rows = []
    for c in GUARD_CHANNELS:
        if c not in primal or primal[c].size == 0:
            continue
        y, dy = primal[c], tangent[c]
        y2 = y.reshape(y.shape[0], -1)
        dy2 = dy.reshape(dy.shape[0], -1)
        scale = jnp.sqrt(jnp.mean(y2**2)) + 1e-300
        rows.append(jnp.sqrt(jnp.mean(dy2**2, axis=1)) / scale)
    return jnp.max(jnp.stack(rows), axis=0)


@functools.lru_cache(maxsize=16)
def _ad_fns(case_fn: Callable, objective: Objective, duration, spread: float):
    def value(params, key):
        case = case_fn(params)
        r = simulate(case, duration, y0=case_start(case, key, spread), window_only=True)
        return objective(case, r), (r.ok, r.result)

    def trajectory(params, key):
        case = case_fn(params)
        r = simulate(case, duration, y0=case_start(case, key, spread), adjoint=diffrax.ForwardMode())
        return {c: r.outputs[c] for c in GUARD_CHANNELS}, (objective(case, r), r.ok, r.result, r.ts)

    @jax.jit
    def reverse(params, key):
        (v, (ok, code)), g = jax.value_and_grad(value, has_aux=True)(params, key)
        return v, g, ok, code

    @jax.jit
    def guard(params, key, direction):
        primal, tangent, (v, ok, code, ts) = jax.jvp(lambda p: trajectory(p, key), (params,), (direction,),
                                                     has_aux=True)
        return _tangent_norms(primal, tangent), ts, ok, code

    @jax.jit
    def forward(params, key, basis):
        """Every basis direction at once: the objective's tangents (the gradient) and the
        trajectory's (the guard), in one vmapped forward-mode solve."""

        def obj(p):
            traj, (v, ok, code, ts) = trajectory(p, key)
            return v, traj, ok, code, ts

        def one(t):
            (v, traj, ok, code, ts), (dv, dtraj, *_) = jax.jvp(obj, (params,), (t,))
            return v, dv, _tangent_norms(traj, dtraj), ok, code, ts

        v, dv, norms, ok, code, ts = jax.vmap(one)(basis)
        return v[0], dv, jnp.max(norms, axis=0), ok[0], code[0], ts[0]

    return reverse, guard, forward


def _growth_rate(ts: np.ndarray, n: np.ndarray) -> float:
    """Least-squares slope of ``log n(t)`` over the second half of the run (1/s): a finite-time
    Lyapunov-like exponent of the tangent (~0 for a smooth, settled response)."""
    m = (ts >= ts[-1] / 2) & (n > 0) & np.isfinite(n)
    if m.sum() < 3:
        return math.nan
    return float(np.polyfit(ts[m], np.log(n[m]), 1)[0])


def ad_gradient(case_fn: Callable[..., Case], objective: Objective, params, *, key=None,
                duration: float | None = None, growth_threshold: float = DEFAULT_GROWTH_THRESHOLD,
                mode: str = "reverse", spread: float = DEFAULT_SPREAD) -> GradientEstimate:
    r"""Exact gradient of `objective` for one simulation of ``case_fn(params)``, with a guard.

    **Arguments:** `case_fn` maps the parameter pytree to a `Case` (e.g.
    ``lambda z: space.apply_unconstrained(base, z)``); `objective` is an `Objective`; `key`
    draws the random start (`drilljax.design.objectives.run`; ``None``: the case's own start);
    `duration` overrides the case's; `mode` is ``"reverse"`` (`jax.value_and_grad` through the
    solve with diffrax's default `RecursiveCheckpointAdjoint`, plus one forward-mode solve for
    the guard along the gradient's direction) or ``"forward"`` (one vmapped `jax.jvp` per
    parameter with `diffrax.ForwardMode`, which gives the gradient and the guard's tangents in
    the same solves; cheaper for a few parameters).

    **Guard.** The trajectory's tangent ``delta y(t) = (d y(t) / d params) v`` along a unit
    direction ``v`` (the normalised gradient in reverse mode; every unit basis vector in forward
    mode, taking the largest) is computed at every output time for the lateral displacements,
    bit and damper speeds and impactor positions, each channel divided by the RMS of the channel
    itself over the run. ``growth`` is the largest of these relative tangents over the run: how
    many times its own size the trajectory moves per unit change of the (unconstrained)
    parameters. ``growth_rate`` is the slope of its logarithm over the second half (1/s).

    A smooth, well-posed response moves by O(1) of its size per unit of an unconstrained
    parameter (a logit or softmax unit spans a good part of the parameter's range), by O(100)
    on a sharp resonance (1/damping ratio); a diverging tangent grows like ``exp(lambda t)``
    through impacts. Along the clearance of `da` the growth stays of order 1 over a few tenths
    of a second of impacts and reaches many orders of magnitude within one or two seconds
    (`tests/test_gradients.py`; benchmarks/README.md, `bench_gradients.py`). The default
    threshold ``1e3`` (`DEFAULT_GROWTH_THRESHOLD`) lies between smooth responses and diverging
    ones: above it the derivative of this one trajectory says more about its divergence than
    about the ensemble-mean slope a designer wants, and the linearisation holds only for steps
    below ~1e-3 in the parameters. The gradient is then flagged (and still returned); use
    `spsa` instead. Around 1 s of impacts the verdict depends on the start: AD through impacts
    is only for windows of a few tenths of a second.

    Also flagged: a failed solve or a non-finite gradient. ``runs`` counts the simulations
    integrated, not their tangent or adjoint passes: reverse 2 (the gradient's, whose backward
    pass costs a few forward runs more, and the guard's forward-mode solve), forward 1 (one solve
    carrying one tangent per parameter). `benchmarks/bench_gradients.py` measures the real cost.

    The jitted functions are cached per ``(case_fn, objective, duration, spread)``: pass the
    same `case_fn` object on every call (not a fresh lambda) to compile once.
    """
    if mode not in ("reverse", "forward"):
        raise ValueError(f"mode: must be 'reverse' or 'forward', got {mode!r}")
    reverse, guard, forward = _ad_fns(case_fn, objective, duration, float(spread))
    params = jax.tree.map(lambda x: jnp.asarray(x, dtype=float), params)
    flat, unravel = ravel_pytree(params)
    d = flat.shape[0]
    if mode == "reverse":
        v, g, ok, code = reverse(params, key)
        gflat = np.asarray(ravel_pytree(g)[0])
        gn = np.linalg.norm(gflat)
        dirn = gflat / gn if np.isfinite(gn) and gn > 0 else np.ones(d) / np.sqrt(d)
        norms, ts, ok2, _ = guard(params, key, unravel(jnp.asarray(dirn)))
        ok = bool(ok) and bool(ok2)
        runs = 2
    else:
        v, dv, norms, ok, code, ts = forward(params, key, jax.vmap(unravel)(jnp.eye(d)))
        g = unravel(dv)
        gflat = np.asarray(dv)
        ok = bool(ok)
        runs = 1
    norms, ts = np.asarray(norms), np.asarray(ts)
    growth = float(np.max(norms)) if np.all(np.isfinite(norms)) else math.inf
    rate = _growth_rate(ts, norms)
    reasons = []
    if not ok:
        reasons.append(f"simulation failed: {result_message(int(code))}")
    if not np.all(np.isfinite(gflat)):
        reasons.append("non-finite gradient")
    if not growth <= growth_threshold:
        reasons.append(f"tangent growth {growth:.3g} > {growth_threshold:.3g} (rate {rate:.3g}/s): "
                       "the trajectory diverges; use spsa")
    zero = jax.tree.map(jnp.zeros_like, g)
    return GradientEstimate(
        value=jnp.asarray(v), grad=g, stderr=zero, value_stderr=jnp.zeros(()), runs=runs, pairs=0, ok=ok,
        flagged=bool(reasons), reason="; ".join(reasons), method=f"ad-{mode}", growth=growth, growth_rate=rate,
    )


__all__ = ["DEFAULT_GROWTH_THRESHOLD", "GUARD_CHANNELS", "ad_gradient"]
