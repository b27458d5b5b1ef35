r"""Cost of one gradient of a `da` whirl objective for each method drilljax has.

The case is `da` (9 impactors, torsional damper, Coulomb bit, 32 lateral modes) run for
``--duration`` s (2 by default) from random starts; the objective is the RMS whirl radius at D
over the final ``--window`` s; the parameters are the impactor mass distribution (softmax at a
fixed total) and the clearance, in unconstrained units (10 numbers). Prints, one figure a line:

(a) one forward run (`drilljax.design.objectives.run`): compile time and steady wall time (the unit of
    "forward-run equivalents" below), and the wall time per run inside a vmapped batch of
    ``2 --batch`` runs (what `spsa` evaluates per round);
(b) `drilljax.design.spsa.spsa` with its default stopping rule (16 pairs first, batches of 16
    pairs, the projection rule at ``rel_tol`` 0.25, at most 256 pairs), ``sigma`` ``--sigma``: compile time
    of the batch, then for each of ``--seeds`` fresh seeds the runs, pairs, whether it converged,
    ``||stderr||/||g||``, wall seconds and forward-run equivalents;
(c) `drilljax.design.spsa.ad_gradient` in reverse and forward mode: compile time, steady wall
    time, forward-run equivalents, and the guard's verdict (tangent growth, rate, flagged);
(d) `drilljax.design.gradient.steady_gradient`, if that module provides it (else one line saying so).

Every time is printed as wall and process CPU seconds; forward-run equivalents are the ratio to
one steady run's. Compile time is the first call's time minus a steady call's. The load is printed;
figures from a loaded machine are not comparable with others. Pin to one core for steadier
figures: ``taskset -c 1 python benchmarks/bench_gradients.py [--quick]``.
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import jax
import jax.numpy as jnp
import numpy as np
from jax.flatten_util import ravel_pytree

import drilljax
from drilljax.design import objectives
from drilljax.design.space import Design, DesignSpace
from drilljax.design.spsa import _batch_fn, ad_gradient, objective_fn, spsa
from drilljax.simulation.starts import ensemble_keys


def line(label: str, value: str):
    print(f"  {label:<62s} {value}", flush=True)


class T:
    """Wall and process CPU seconds of a call (pinned to one core on a loaded machine, CPU time
    is close to what the call takes on an idle core)."""

    def __init__(self, wall, cpu):
        self.wall, self.cpu = wall, cpu

    def __sub__(self, o):
        return T(self.wall - o.wall, self.cpu - o.cpu)

    def __str__(self):
        return f"{self.wall:.1f} s wall, {self.cpu:.1f} s CPU"

    def per(self, unit: T) -> str:
        return f"{self.wall / unit.wall:.1f} (wall) / {self.cpu / unit.cpu:.1f} (CPU)"


def timed(fn, *args, **kw):
    w, c = time.perf_counter(), time.process_time()
    out = jax.block_until_ready(fn(*args, **kw))
    return out, T(time.perf_counter() - w, time.process_time() - c)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--duration", type=float, default=2.0, help="simulated seconds per run (default 2)")
    ap.add_argument("--window", type=float, default=1.0, help="objective window, s (default 1)")
    ap.add_argument("--sigma", type=float, default=0.3, help="spsa perturbation, unconstrained units (default 0.3)")
    ap.add_argument("--seeds", type=int, default=2, help="spsa gradients to time (default 2)")
    ap.add_argument("--batch", type=int, default=16, help="spsa pairs per vmapped batch (default 16)")
    ap.add_argument("--max-pairs", type=int, default=256, help="spsa pair budget (default 256)")
    ap.add_argument("--skip-ad", action="store_true", help="leave out ad_gradient")
    ap.add_argument("--quick", action="store_true", help="1 s runs, one spsa seed, at most 64 pairs")
    a = ap.parse_args(argv)
    if a.quick:
        a.duration, a.window, a.seeds, a.max_pairs = 1.0, 0.5, 1, 64

    la = os.getloadavg()
    print(f"# {platform.platform()}, {os.cpu_count()} CPUs (affinity {sorted(os.sched_getaffinity(0))}), "
          f"Python {platform.python_version()}, jax {jax.__version__}, device {jax.devices()[0]}")
    print(f"# load average {la[0]:.2f} {la[1]:.2f} {la[2]:.2f}")
    case = drilljax.load_case("da", [f"simulation.duration={a.duration}", f"simulation.window={a.window}"])
    space = DesignSpace(free=("masses", "clearance"))
    z = space.to_unconstrained(Design.of(case))
    obj = objectives.objective("whirl_rms", "D")
    f = objective_fn(case, space, obj)
    print(f"# case da, {a.duration:g} s from random starts, objective {obj.name} over the last {a.window:g} s, "
          f"parameters masses (9) + clearance, unconstrained")

    print("(a) forward run")
    one = jax.jit(f)
    k0, k1, k2 = ensemble_keys(0, 3)
    (_, _), t_first = timed(one, z, k0)
    runs = [timed(one, z, k)[1] for k in (k1, k2)]
    t_run = T(float(np.mean([r.wall for r in runs])), float(np.mean([r.cpu for r in runs])))
    line("compile (first call - steady call)", str(t_first - t_run))
    line("one run, steady (the forward-run equivalent below)",
         f"{t_run}  ({a.duration / t_run.cpu:.2f} simulated s per CPU s)")
    fn = _batch_fn(f, False)
    b = a.batch
    deltas = jax.random.rademacher(jax.random.PRNGKey(9), (b, 10), dtype=float)
    bk = ensemble_keys(1, b)
    args = (z, jnp.asarray(np.full(10, a.sigma)), deltas, bk, bk)  # not weak-typed: as spsa passes it
    _, t_bfirst = timed(fn, *args)
    _, t_batch = timed(fn, *args)
    line(f"spsa batch compile ({2 * b} vmapped runs)", str(t_bfirst - t_batch))
    line(f"vmapped batch of {2 * b} runs, steady", f"{t_batch}  ({t_batch.cpu / (2 * b) / t_run.cpu:.2f} "
         "forward-run equivalents (CPU) per run)")

    print(f"(b) spsa, default stopping (rel_tol 0.25, projection rule, 16..{a.max_pairs} pairs), sigma {a.sigma:g}")
    for s in range(a.seeds):
        e, t = timed(spsa, f, z, jax.random.PRNGKey(100 + s), sigma=a.sigma, batch=b, max_pairs=a.max_pairs)
        line(f"seed {s}: {e.runs} runs, {e.pairs} pairs, converged {e.converged}, "
             f"||se||/||g|| {e.relative_stderr:.2f}", f"{t} = {t.per(t_run)} forward-run equivalents")
        g, se = (np.asarray(ravel_pytree(x)[0]) for x in (e.grad, e.stderr))
        pairs = " ".join(f"{x:+.2g}/{y:.1g}" for x, y in zip(g, se, strict=True))
        line("  grad (masses 1-9, clearance) / stderr", pairs)

    if not a.skip_ad:
        print("(c) ad_gradient (plain AD through the whole run, with the tangent-growth guard)")
        case_fn = lambda p: space.apply_unconstrained(case, p)  # noqa: E731  (one object: compiled once)
        for mode in ("reverse", "forward"):
            e, t1 = timed(ad_gradient, case_fn, obj, z, key=k0, mode=mode)
            e, t2 = timed(ad_gradient, case_fn, obj, z, key=k1, mode=mode)
            line(f"{mode}: compile (first call - steady call)", str(t1 - t2))
            line(f"{mode}: one gradient, steady (guard included)", f"{t2} = {t2.per(t_run)} forward-run equivalents")
            line(f"{mode}: guard", f"growth {e.growth:.3g}, rate {e.growth_rate:.3g}/s, flagged {e.flagged}")

    print("(d) steady-state implicit gradient (drilljax.design.gradient.steady_gradient)")
    from drilljax.design.gradient import steady_gradient

    riding = drilljax.replace(case, "impactors.clearance", 0.003)
    for label, base in (("da, clearance 10 mm (fixed point unstable)", case),
                        ("da, clearance 3 mm (fixed point stable)", riding)):
        def case_fn(p, base=base):
            return space.apply_unconstrained(base, p)

        zb = space.to_unconstrained(Design.of(base))
        e, t1 = timed(steady_gradient, case_fn, zb)
        e, t2 = timed(steady_gradient, case_fn, zb)
        line(f"{label}: compile (first - second call)", str(t1 - t2))
        line(f"{label}: one gradient", f"{t2} = {t2.per(t_run)} forward-run equivalents")
        line(f"{label}: flagged", f"{e.flagged} {e.reason}")

if __name__ == "__main__":
    main()
