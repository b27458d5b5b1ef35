"""Steady-state solvers against the transients that reach the same motion.

(a) `da` at 91 rpm with 3 mm clearance (the impactors ride the wall, stably): the fixed-point
    solve (`drilljax.analysis.steady.steady_metrics`) against the transient from steady rotation that
    first stays within 1 % of the fixed point's amplitude at D over a 1 s window, and the
    implicit gradient (`jax.grad`) of the amplitude against one more solve.
(b) a Stribeck stick-slip cycle (no dampers, 4 lateral / 2 torsional modes): shooting
    (`drilljax.analysis.periodic.shoot`) against a 20 s transient.

Times are wall seconds after compilation (the first call's extra time is printed as compile).
Run pinned: ``taskset -c 1 python benchmarks/bench_steady.py``.
"""

from __future__ import annotations

import os
import time

import jax
import numpy as np

import drilljax as dj
from drilljax.analysis.periodic import orbit_guess, shoot
from drilljax.analysis.steady import steady_metrics
from drilljax.simulation import metrics
from drilljax.simulation.dynamics import build_vector_field
from drilljax.simulation.simulate import simulate


def timed(fn, *args, repeat=3):
    t = time.perf_counter()
    out = jax.block_until_ready(fn(*args))
    first = time.perf_counter() - t
    best = np.inf
    for _ in range(repeat):
        t = time.perf_counter()
        jax.block_until_ready(fn(*args))
        best = min(best, time.perf_counter() - t)
    return out, first - best, best


def main():
    print(f"# load average {os.getloadavg()[0]:.2f}, affinity {sorted(os.sched_getaffinity(0))}, jax {jax.__version__}")
    case = dj.load_case("da", ["impactors.clearance=0.003"])
    m, compile_s, steady_s = timed(jax.jit(steady_metrics), case)
    target = float(m["amplitude_D"])
    print(f"(a) fixed point: amplitude D {1e3 * target:.4f} mm, stable {bool(m['stable'])}, "
          f"{int(m['steps'])} Newton steps; compile {compile_s:.1f} s, solve {steady_s * 1e3:.1f} ms")
    grad = jax.jit(jax.grad(lambda c: steady_metrics(dj.replace(case, "impactors.clearance", c))["amplitude_D"]))
    g, gc, gs = timed(grad, 0.003)
    print(f"    implicit gradient dA_D/dclearance {float(g):.5f}: compile {gc:.1f} s, {gs * 1e3:.1f} ms "
          f"= {gs / steady_s:.1f} fixed-point solves")
    T = 10.0
    long = dj.load_case("da", ["impactors.clearance=0.003", "simulation.start='rotating'", f"simulation.duration={T}"])
    r, tc, ts_ = timed(jax.jit(simulate), long, repeat=1)
    rad = np.asarray(metrics.radius(r, metrics.point_rows(long, r)["D"]))
    t = np.asarray(r.ts)
    reached = np.nan
    for t_end in np.arange(1.0, T + 1e-9, 0.05):
        w = (t > t_end - 1.0) & (t <= t_end)
        later = np.arange(t_end, T + 1e-9, 0.25)
        if abs(rad[w].max() / target - 1) <= 0.01 and all(
                abs(rad[(t > e - 1.0) & (t <= e)].max() / target - 1) <= 0.01 for e in later):
            reached = t_end
            break
    cost = ts_ * reached / T
    print(f"    transient: {T:g} s in {ts_:.2f} s wall ({int(r.steps)} steps); within 1 % from t = {reached:.2f} s, "
          f"so reaching it costs ~{cost:.2f} s: the fixed point is {cost / steady_s:.0f}x cheaper")

    st = dj.load_case("da", ["impactors.enabled=false", "torsional_damper.enabled=false", "bit.model='stribeck'",
                             "bit.static_torque=200.0", "simulation.lateral_modes=4", "simulation.torsional_modes=2"])
    t0 = time.perf_counter()
    y0, P = orbit_guess(st, 6.0)
    t_guess = time.perf_counter() - t0
    vf = build_vector_field(st)
    t0 = time.perf_counter()
    shoot(vf, y0, P)
    t_first = time.perf_counter() - t0
    t0 = time.perf_counter()
    orbit = shoot(vf, y0, P)
    t_shoot = time.perf_counter() - t0
    tr = dj.load_case("da", ["impactors.enabled=false", "torsional_damper.enabled=false", "bit.model='stribeck'",
                             "bit.static_torque=200.0", "simulation.lateral_modes=4", "simulation.torsional_modes=2",
                             "simulation.duration=20.0"])
    _, _, t_tr = timed(jax.jit(simulate), tr, repeat=1)
    print(f"(b) stick-slip cycle: period {float(orbit.period):.4f} s, stable {bool(orbit.stable)}, "
          f"{int(orbit.newton_steps)} Newton steps; guess (6 s transient, first call) {t_guess:.1f} s, "
          f"shooting {t_shoot:.2f} s (first call {t_first:.1f} s); 20 s transient {t_tr:.2f} s")


if __name__ == "__main__":
    main()
