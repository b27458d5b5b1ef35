r"""Speed of a `da` simulation (9 impactors, torsional damper, Coulomb bit) and what limits its step size.

Prints, one figure a line, with units:

(a) compile time of ``jax.jit(lambda c: simulate(c))`` (first call minus second call);
(b) wall time, steps and simulated seconds per wall second of the compiled run;
(c) the same with SciPy's ``solve_ivp(method="RK45")`` on the NumPy port of the right-hand
    side (`numpy_model.py`), same initial state, span and tolerances, and the speed ratio
    (run in full when it fits ``--scipy-budget``, else extrapolated, saying from what); then the
    JAX run again, and the ratio against the best, median and worst of all JAX runs, since a
    shared machine drifts over the minutes the SciPy run takes;
(d) steps per simulated second of ~1 s runs with one thing changed at a time (impactors
    off, damper off, bit torque off, smoothing widths doubled, modes, solver, tolerance), and
    a stability analysis along the trajectory: the step the explicit scheme may take, from
    the eigenvalues of the Jacobian, against the step the controller took;
(e) the cost of one right-hand-side evaluation (jitted call; inside a compiled loop), of
    one solver step (wall / steps), and of the output saving.

``python benchmarks/bench_simulate.py [--quick] [--pin-core 0]``; the machine's load is printed
since the figures depend on it (wall and process CPU time are both shown for the main runs).
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time
from pathlib import Path

import diffrax
import jax
import jax.numpy as jnp
import numpy as np
from jax.flatten_util import ravel_pytree

import drilljax
from drilljax.simulation.dynamics import build_vector_field
from drilljax.simulation.simulate import SOLVERS, flat_term, simulate, solve, time_grid
from drilljax.simulation.starts import initial_state

sys.path.insert(0, str(Path(__file__).resolve().parent))
from numpy_model import NumpyVectorField  # noqa: E402

STAGES_PER_STEP = {"tsit5": 6, "dopri5": 6, "dopri8": 12, "bosh3": 3}  # new RHS evaluations per step (FSAL)


def load() -> str:
    a, b, c = os.getloadavg()
    return f"load average {a:.2f} {b:.2f} {c:.2f} (1/5/15 min) on {os.cpu_count()} cores"


class Timer:
    """Wall (perf_counter) and process CPU time of a block."""

    def __enter__(self):
        self.w, self.c = time.perf_counter(), time.process_time()
        return self

    def __exit__(self, *exc):
        self.wall, self.cpu = time.perf_counter() - self.w, time.process_time() - self.c


def line(label: str, value: str):
    print(f"  {label:<58s} {value}", flush=True)


def flat_rhs(vf, start):
    """The right-hand side `simulate` integrates (`flat_term`), as ``f(t, y)`` on the flat state."""
    term, y0, unravel = flat_term(vf, initial_state(vf, start))
    return (lambda t, y: term.vector_field(t, y, None)), y0, unravel


# --- (a), (b) ---------------------------------------------------------------------------------


def bench_jax(case, duration, repeats=3):
    f = jax.jit(lambda c: simulate(c)) if duration is None else jax.jit(lambda c: simulate(c, duration))
    T = case.simulation.duration if duration is None else duration
    with Timer() as first:
        r = jax.block_until_ready(f(case))
    runs = []
    for _ in range(repeats):
        with Timer() as tm:
            r = jax.block_until_ready(f(case))
        runs.append(tm)
    best = min(runs, key=lambda tm: tm.wall)
    steps, ok = int(r.steps), bool(r.ok)
    print(f"(a)/(b) JAX/diffrax simulate, {T:g} s simulated, solver {case.simulation.solver}, "
          f"rtol {case.simulation.rtol:g}, atol {case.simulation.atol:g}, start {case.simulation.start!r}")
    line("first call (trace + compile + run)", f"{first.wall:.2f} s wall")
    line("(a) compile time = first call - second call", f"{first.wall - runs[0].wall:.2f} s")
    line(f"(b) wall time of the compiled run (calls 2-{repeats + 1})",
         ", ".join(f"{tm.wall:.3f}" for tm in runs) + " s (CPU " + ", ".join(f"{tm.cpu:.3f}" for tm in runs) + " s)")
    line("(b) steps (result.steps, accepted + rejected)", f"{steps}  (ok={ok})")
    line("(b) simulated seconds per wall second (best run)", f"{T / best.wall:.3f} sim-s/wall-s")
    line("(b) simulated seconds per CPU second (best run)", f"{T / best.cpu:.3f} sim-s/CPU-s")
    line("(b) mean step", f"{T / steps * 1e6:.1f} us simulated; {best.wall / steps * 1e6:.1f} us wall per step")
    bit = np.asarray(r.outputs["bit_speed"])
    win = np.asarray(r.ts) >= T - min(case.simulation.window, T / 2)
    line("bit speed over the final window (min / mean / max)",
         f"{bit[win].min():.2f} / {bit[win].mean():.2f} / {bit[win].max():.2f} rad/s (spin {float(case.spin):.2f})")
    return dict(T=T, wall=best.wall, cpu=best.cpu, steps=steps, ok=ok, walls=[tm.wall for tm in runs],
                rerun=lambda: _timed(f, case))


def _timed(f, case):
    with Timer() as tm:
        jax.block_until_ready(f(case))
    return tm.wall


def ratio_over_time(jax_fig, scipy_fig, repeats=3):
    """The JAX run again after the SciPy run, and the ratio against every JAX run: on a shared
    machine the speed drifts over the minutes the SciPy run takes."""
    after = [jax_fig["rerun"]() for _ in range(repeats)]
    walls = sorted(jax_fig["walls"] + after)
    line("(b) JAX wall again after (c)", ", ".join(f"{w:.3f}" for w in after) + " s")
    line(f"speed ratio, SciPy wall / JAX wall: best, median, worst of {len(walls)} JAX runs",
         " / ".join(f"{scipy_fig['wall'] / w:.2f}x" for w in (walls[0], walls[len(walls) // 2], walls[-1])))


# --- (c) ----------------------------------------------------------------------------------------


def run_scipy(fun, y0, T, rtol, atol):
    from scipy.integrate import solve_ivp

    with Timer() as tm:
        sol = solve_ivp(fun, (0.0, T), y0, method="RK45", rtol=rtol, atol=atol)
    return sol, tm


def bench_scipy(case, T, jax_fig, jax_step_times, short, budget):
    from scipy import __version__ as scipy_version

    vf = build_vector_field(case)
    fun = NumpyVectorField.from_vector_field(vf)
    y0 = np.asarray(ravel_pytree(initial_state(vf, case.simulation.start))[0])
    sim = case.simulation
    print(f"(c) SciPy {scipy_version} solve_ivp RK45 on the NumPy right-hand side, rtol {sim.rtol:g}, "
          f"atol {sim.atol:g}, same initial state")
    sol_s, tm_s = run_scipy(fun, y0, short, sim.rtol, sim.atol)
    acc_s = len(sol_s.t) - 1
    line(f"short run: {short:g} s simulated", f"{tm_s.wall:.2f} s wall (CPU {tm_s.cpu:.2f} s), status {sol_s.status}")
    line("short run: nfev, nfev/6, accepted steps",
         f"{sol_s.nfev}, {sol_s.nfev / 6:.0f}, {acc_s}  ({tm_s.wall / max(sol_s.nfev / 6, 1) * 1e6:.0f} us wall/step)")
    jax_short = int(np.sum(jax_step_times <= short)) if jax_step_times is not None else None
    if jax_short:
        line(f"JAX accepted steps over the same {short:g} s", f"{jax_short}")
        est = tm_s.wall * (jax_fig["steps"] / jax_short)
        how = (f"short-run wall x (JAX steps over {T:g} s / JAX steps over {short:g} s) = "
               f"{tm_s.wall:.2f} x {jax_fig['steps']}/{jax_short}")
    else:
        est = tm_s.wall * T / short
        how = f"short-run wall x {T:g}/{short:g} s"
    line(f"estimated full {T:g} s wall", f"{est:.1f} s  [{how}]")
    if est <= budget:
        sol, tm = run_scipy(fun, y0, T, sim.rtol, sim.atol)
        acc = len(sol.t) - 1
        line(f"full run: {T:g} s simulated (measured)",
             f"{tm.wall:.2f} s wall (CPU {tm.cpu:.2f} s), status {sol.status}")
        line("full run: nfev, nfev/6, accepted steps", f"{sol.nfev}, {sol.nfev / 6:.0f}, {acc}")
        wall, steps, measured, cpu = tm.wall, sol.nfev / 6, True, tm.cpu
        qd_t = fun.unpack(sol.y[:, -1])[1][2 * vf.n_lat:]
        bit_speed = float(vf.spin) + float(np.asarray(vf.model.tor_rows)[vf.bit_row] @ qd_t)
        line("final bit speed, SciPy", f"{bit_speed:.3f} rad/s")
        first_second = int(np.sum(sol.t[1:] <= min(1.0, T)))
    else:
        wall, steps, measured, cpu = est, sol_s.nfev / 6 * est / tm_s.wall, False, tm_s.cpu * est / tm_s.wall
        first_second = int(np.sum(sol_s.t[1:] <= min(1.0, short))) if short >= 1.0 else None
        line(f"full run NOT run (estimate > budget {budget:g} s)",
             f"EXTRAPOLATED: {wall:.1f} s wall, ~{steps:.0f} steps")
    if first_second is not None:
        line("SciPy accepted steps over the first second (cf. JAX dopri5 in (d))", f"{first_second}")
    tag = "measured" if measured else "EXTRAPOLATED"
    line(f"SciPy simulated seconds per wall second ({tag})", f"{T / wall:.4f} sim-s/wall-s")
    line(f"speed ratio JAX / SciPy, wall ({tag})", f"{wall / jax_fig['wall']:.2f}x")
    line(f"speed ratio JAX / SciPy, process CPU time ({tag})", f"{cpu / jax_fig['cpu']:.2f}x")
    return dict(wall=wall, steps=steps, measured=measured, first_second_accepted=first_second)


# --- (d) ----------------------------------------------------------------------------------------


def make_runner(T, save=True):
    """jit(case -> step statistics) of the same solve as `simulate` (outputs at the case's save rate)."""

    def run(case):
        vf = build_vector_field(case)
        sim = case.simulation
        ts = jnp.asarray(time_grid(case, T)) if save else jnp.asarray([T])
        sol = solve(vf, initial_state(vf, sim.start), 0.0, T, ts, rtol=sim.rtol, atol=sim.atol,
                    max_steps=sim.max_steps, solver=sim.solver)
        st = sol.stats
        return st["num_steps"], st["num_accepted_steps"], st["num_rejected_steps"], sol.result._value

    return jax.jit(run)


VARIATIONS = [
    ("baseline (da as loaded: 9 impactors, damper, Coulomb, tsit5)", []),
    ("impactors disabled", ["impactors.enabled=false"]),
    ("torsional damper disabled", ["torsional_damper.enabled=false"]),
    ("bit torque off (bit.model='none')", ["bit.model='none'"]),
    ("sliding_speed x2 (impactor friction tanh)", ["smoothing.sliding_speed=2e-2"]),
    ("angular_speed x2 (bit / damper tanh)", ["smoothing.angular_speed=2e-2"]),
    ("both smoothing widths x2", ["smoothing.sliding_speed=2e-2", "smoothing.angular_speed=2e-2"]),
    ("gap smoothing x2", ["smoothing.gap=2e-6"]),
    ("lateral_modes 12", ["simulation.lateral_modes=12"]),
    ("lateral_modes 24", ["simulation.lateral_modes=24"]),
    ("lateral_modes 36", ["simulation.lateral_modes=36"]),
    ("torsional_modes 4", ["simulation.torsional_modes=4"]),
    ("torsional_modes 12", ["simulation.torsional_modes=12"]),
    ("solver dopri5", ["simulation.solver='dopri5'"]),
    ("solver bosh3", ["simulation.solver='bosh3'"]),
    ("rtol x10 (1e-5)", ["simulation.rtol=1e-5"]),
    ("rtol /10 (1e-7)", ["simulation.rtol=1e-7"]),
]


def top_frequencies(vf):
    """Highest torsional and lateral natural frequency kept in the reduced model, Hz."""
    m = vf.model
    return (float(np.sqrt(np.max(np.asarray(m.lam_tor)))) / (2 * np.pi),
            float(np.sqrt(np.max(np.asarray(m.lam_lat)))) / (2 * np.pi))


LONG_VARIATIONS = [VARIATIONS[i] for i in (0, 1, 3, 11)]  # baseline, no impactors, no bit torque, 4 torsional modes


def bench_variations(T, rows):
    print(f"(d) what limits the step: {T:g} s from rest, one change at a time "
          "(steps include rejected ones; wall is the second, compiled call)")
    runner = make_runner(T)
    base = None
    for name, ov in rows:
        case = drilljax.load_case("da", ov)
        with Timer() as tc:
            jax.block_until_ready(runner(case))
        with Timer() as tm:
            n, acc, rej, res = (int(x) for x in jax.block_until_ready(runner(case)))
        base = base or n
        f_tor, f_lat = top_frequencies(build_vector_field(case))
        line(name, f"{n / T:6.0f} steps/sim-s (x{n / base:.2f}; {acc} acc, {rej} rej), "
             f"top modes {f_tor:.0f} Hz tor / {f_lat:.0f} Hz lat, {n / T / f_tor:.0f} steps per top-torsion period, "
             f"{tm.wall:.2f} s wall, {tm.wall / n * 1e6:.0f} us/step, 1st call {tc.wall:.1f} s"
             + ("" if res == 0 else f"  FAILED result {res}"))


def stability_limit(tableau, lams):
    """Largest step h with |R(h lam)| <= 1 for every eigenvalue (Re lam < 0) of one Jacobian,
    R the stability polynomial of the explicit Runge–Kutta `tableau`; and the binding index."""
    s = len(tableau.b_sol)
    A = np.zeros((s, s))
    for i, row in enumerate(tableau.a_lower):
        A[i + 1, : i + 1] = np.asarray(row)
    b = np.asarray(tableau.b_sol)
    coef, v = [1.0], np.ones(s)  # R(z) = 1 + sum_k z^k b^T A^(k-1) 1
    for _ in range(s):
        coef.append(float(b @ v))
        v = A @ v
    keep = np.flatnonzero((lams.real < -1e-6 * np.abs(lams)) & (np.abs(lams) > 0))
    if keep.size == 0:
        return np.inf, None
    d = lams[keep] / np.abs(lams[keep])
    rho = np.linspace(1e-3, 8.0, 4000)
    z = rho[None, :] * d[:, None]
    R = np.polyval(coef[::-1], z)
    bad = np.abs(R) > 1.0 + 1e-12
    first = np.where(bad.any(axis=1), np.argmax(bad, axis=1), rho.size - 1)
    h = rho[first] / np.abs(lams[keep])
    j = int(np.argmin(h))
    return float(h[j]), int(keep[j])


def block_names(vf):
    n, ni = 2 * vf.n_lat + vf.n_tor, vf.n_imp
    names = (["lateral mode"] * (2 * vf.n_lat) + ["torsional mode"] * vf.n_tor) * 2
    names += ["impactor lateral"] * (4 * ni) + ["impactor spin"] * ni + ["damper", "dissipated"]
    assert len(names) == 2 * n + 5 * ni + 2
    return np.array(names)


def stability_analysis(case, T, n_samples):
    """Step history and Jacobian eigenvalues along a `T` s run of the baseline case."""
    vf = build_vector_field(case)
    sim = case.simulation
    rhs, y0, unravel = flat_rhs(vf, sim.start)
    print(f"(d) stability analysis along the baseline run ({T:g} s, {n_samples} sampled states, {sim.solver})")

    @jax.jit
    def run(case):
        vf = build_vector_field(case)
        sol = diffrax.diffeqsolve(
            diffrax.ODETerm(vf), SOLVERS[sim.solver](), 0.0, T, dt0=None, y0=initial_state(vf, sim.start),
            saveat=diffrax.SaveAt(subs=[diffrax.SubSaveAt(steps=True, fn=lambda t, y, a: t),
                                        diffrax.SubSaveAt(ts=jnp.linspace(0.0, T, n_samples))]),
            stepsize_controller=diffrax.PIDController(rtol=sim.rtol, atol=sim.atol),
            max_steps=int(min(sim.max_steps, 40_000 * T + 10_000)), throw=False)
        return sol.ys, sol.stats["num_steps"], sol.result._value

    (t_steps, states), n_steps, res = jax.block_until_ready(run(case))
    t_steps = np.asarray(t_steps)
    t_steps = t_steps[np.isfinite(t_steps)]
    if int(res) != 0:
        line("diagnostic run FAILED", f"result {int(res)}")
    dt = np.diff(np.concatenate([[0.0], t_steps]))
    line("accepted steps; steps incl. rejected", f"{t_steps.size}; {int(n_steps)}")
    line("accepted step dt: min / median / mean / max",
         f"{dt.min() * 1e6:.2f} / {np.median(dt) * 1e6:.1f} / {dt.mean() * 1e6:.1f} / {dt.max() * 1e6:.0f} us")
    f_tor, f_lat = top_frequencies(vf)
    line("highest modes kept: torsional / lateral", f"{f_tor:.1f} Hz / {f_lat:.1f} Hz")
    line("median dt x omega of the top torsional mode",
         f"{np.median(dt) * 2 * np.pi * f_tor:.3f} rad ({1 / (np.median(dt) * f_tor):.0f} steps per period)")
    share = np.percentile(dt, [10, 50, 90])
    line("time share of steps shorter than 0.5 x median dt",
         f"{np.sum(dt[dt < 0.5 * share[1]]) / T * 100:.1f}% of simulated time, "
         f"{np.mean(dt < 0.5 * share[1]) * 100:.1f}% of steps")
    ts = np.linspace(0.0, T, n_samples)
    Y = np.asarray(jax.vmap(lambda s: ravel_pytree(s)[0])(states))
    jac = jax.jit(jax.vmap(jax.jacfwd(rhs, argnums=1)))
    J = np.concatenate([np.asarray(jac(jnp.asarray(ts[i:i + 100]), jnp.asarray(Y[i:i + 100])))
                        for i in range(0, n_samples, 100)])
    tableau = SOLVERS[sim.solver].tableau
    names = block_names(vf)
    nl = vf.n_lat
    tb = np.asarray(vf.model.tor_rows)[vf.bit_row]
    bit_speed = float(vf.spin) + Y[:, 2 * nl + vf.n_tor:][:, 2 * nl:2 * nl + vf.n_tor] @ tb
    imp_pos = Y[:, 2 * (2 * nl + vf.n_tor):][:, :2 * vf.n_imp].reshape(n_samples, -1, 2)
    L = np.asarray(vf.model.station_lat)[:vf.n_imp]
    st = np.stack([Y[:, :nl] @ L.T, Y[:, nl:2 * nl] @ L.T], -1)
    in_contact = np.linalg.norm(imp_pos - st, axis=-1) > np.asarray(vf.clearance)
    records = []
    for i in range(1, n_samples - 1):  # interior samples (the ends coincide with a step boundary)
        lams, vecs = np.linalg.eig(J[i])
        h, j = stability_limit(tableau, lams)
        k = min(np.searchsorted(t_steps, ts[i]), t_steps.size - 1)
        w = np.abs(vecs[:, j]) ** 2 if j is not None else np.zeros(len(names))
        part = {b: float(w[names == b].sum()) for b in dict.fromkeys(names)}
        blk = max(part, key=part.get)
        records.append((ts[i], dt[k], h, lams[j] if j is not None else np.nan, blk,
                        abs(bit_speed[i]) < 0.1, int(in_contact[i].sum()), float(np.max(np.abs(lams)))))
    dts = np.array([r[1] for r in records])
    hs = np.array([r[2] for r in records])
    ratio = dts / hs
    line("explicit-stability step h_stab (Jacobian eigenvalues): median",
         f"{np.median(hs) * 1e6:.1f} us (10-90%: {np.percentile(hs, 10) * 1e6:.1f}-{np.percentile(hs, 90) * 1e6:.1f})")
    line("taken step / h_stab: 10% / median / 90%",
         f"{np.percentile(ratio, 10):.2f} / {np.median(ratio):.2f} / {np.percentile(ratio, 90):.2f}")
    line("samples with taken step within 0.3-1.3 x h_stab", f"{np.mean((ratio > 0.3) & (ratio < 1.3)) * 100:.0f}%")
    blocks = [r[4] for r in records]
    for b in dict.fromkeys(blocks):
        sel = np.array([x == b for x in blocks])
        lam = np.array([r[3] for r in records])[sel]
        line(f"binding eigenvalue lives in '{b}'",
             f"{sel.mean() * 100:3.0f}% of samples, median lambda {np.median(lam.real):.3g}"
             f"{np.median(np.abs(lam.imag)):+.3g}i 1/s, median dt {np.median(dts[sel]) * 1e6:.1f} us, "
             f"h_stab {np.median(hs[sel]) * 1e6:.1f} us")
    stuck = np.array([r[5] for r in records])
    maxlam = np.array([r[7] for r in records])
    contact = np.array([r[6] for r in records])
    for label, sel in (("bit stuck (|speed| < 0.1 rad/s)", stuck), ("bit slipping", ~stuck),
                       ("some impactor in contact", contact > 0), ("no impactor in contact", contact == 0)):
        if sel.any():
            line(f"  {label}", f"{sel.mean() * 100:3.0f}% of samples, median dt {np.median(dts[sel]) * 1e6:.1f} us, "
                 f"h_stab {np.median(hs[sel]) * 1e6:.1f} us, max|lambda| {np.median(maxlam[sel]):.3g} 1/s")
    return t_steps


# --- (e) ----------------------------------------------------------------------------------------


def bench_rhs(case, jax_fig, n_loop):
    vf = build_vector_field(case)
    rhs, y0, _ = flat_rhs(vf, case.simulation.start)
    print("(e) cost of one right-hand-side evaluation and of one step")
    f = jax.jit(rhs)
    t = jnp.asarray(0.1)
    f(t, y0).block_until_ready()
    n = 2000
    with Timer() as tm:
        for _ in range(n):
            f(t, y0).block_until_ready()
    line("JAX RHS, one jitted call from Python (incl. dispatch)", f"{tm.wall / n * 1e6:.1f} us")

    @jax.jit
    def many(y):
        return jax.lax.fori_loop(0, n_loop, lambda i, y: y + 1e-12 * rhs(t, y), y)

    many(y0).block_until_ready()
    with Timer() as tm:
        many(y0).block_until_ready()
    per_eval = tm.wall / n_loop
    line("JAX RHS inside a compiled loop (compute only)", f"{per_eval * 1e6:.1f} us")
    fn = NumpyVectorField.from_vector_field(vf)
    yn = np.asarray(y0)
    with Timer() as tm:
        for _ in range(n):
            fn(0.1, yn)
    line("NumPy RHS, one call", f"{tm.wall / n * 1e6:.1f} us wall (CPU {tm.cpu / n * 1e6:.1f} us)")
    stages = STAGES_PER_STEP[case.simulation.solver]
    per_step = jax_fig["wall"] / jax_fig["steps"]
    line("JAX per-step wall cost (b: wall / steps)", f"{per_step * 1e6:.1f} us = "
         f"{per_step / per_eval:.1f} x one RHS; {stages} RHS per step would be {stages * per_eval * 1e6:.1f} us")
    T = min(1.0, jax_fig["T"])
    for save in (True, False):
        runner = make_runner(T, save=save)
        jax.block_until_ready(runner(case))
        with Timer() as tm:
            steps = int(jax.block_until_ready(runner(case))[0])
        line(f"{T:g} s solve, {'outputs at save_rate' if save else 'no outputs (t1 only)'}",
             f"{tm.wall:.3f} s wall, {steps} steps, {tm.wall / steps * 1e6:.1f} us/step")
    return per_eval


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="2 s instead of 10 s, fewer variations")
    ap.add_argument("--scipy-budget", type=float, default=300.0,
                    help="run SciPy over the full span only if its estimate is below this (s); else extrapolate")
    ap.add_argument("--scipy-short", type=float, default=0.5, help="span of the SciPy short run (s)")
    ap.add_argument("--skip", default="", help="comma list of parts to skip: scipy,variations,stability,rhs")
    ap.add_argument("--pin-core", type=int, default=None,
                    help="restrict this process to one CPU core before JAX starts its CPU client "
                         "(XLA then runs single-threaded; on a busy 2-core machine this is faster)")
    args = ap.parse_args(argv)
    skip = set(filter(None, args.skip.split(",")))
    if args.pin_core is not None:
        os.sched_setaffinity(0, {args.pin_core})  # before any JAX computation: XLA sizes its pools from this

    case = drilljax.load_case("da")
    print("drilljax simulation benchmark")
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    line("machine", f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, {cores} usable by this "
         f"process{'' if args.pin_core is None else f' (pinned to core {args.pin_core})'}, "
         f"Python {platform.python_version()}")
    import jaxlib

    line("OS", platform.platform())
    line("jax / jaxlib / diffrax / numpy", f"{jax.__version__} / {jaxlib.__version__} / {diffrax.__version__} / "
         f"{np.__version__}, "
         f"devices {[d.platform for d in jax.devices()]}, x64 {jax.config.jax_enable_x64}")
    line("case", f"da: {build_vector_field(case).n_imp} impactors, damper {case.torsional_damper.enabled}, "
         f"bit {case.bit.model}, {case.simulation.lateral_modes} lateral modes per plane and "
         f"{case.simulation.torsional_modes} torsional modes")
    line("at start", load())
    duration = 2.0 if args.quick else None
    jax_fig = bench_jax(case, duration)
    T = jax_fig["T"]
    line("after (b)", load())
    t_steps = None
    if "stability" not in skip:
        t_steps = stability_analysis(case, T, 200 if args.quick else 500)
    if "scipy" not in skip:
        scipy_fig = bench_scipy(case, T, jax_fig, t_steps, min(args.scipy_short, T), args.scipy_budget)
        line("after (c)", load())
        ratio_over_time(jax_fig, scipy_fig)
    if "variations" not in skip:
        if args.quick:
            bench_variations(0.5, [v for v in VARIATIONS if "rtol" not in v[0] and "gap" not in v[0]])
        else:
            bench_variations(1.0, VARIATIONS)
            bench_variations(T, LONG_VARIATIONS)
    if "rhs" not in skip:
        bench_rhs(case, jax_fig, 2000 if args.quick else 20000)
    line("at end", load())


if __name__ == "__main__":
    main()
