r"""Sweep throughput: designs x simulated seconds per wall second, batch by batch.

Runs the batch function `drilljax.design.sweep.sweep` runs per chunk (`batch_function`:
`jax.vmap` over designs, split over every JAX device) on batches of ``--batches``
designs of the ``--case`` (default ``da``: 9 impactors, torsional damper, Coulomb bit),
each simulated for ``--duration`` s with metrics over the last ``--window`` s,
the designs spread over ``--key`` from ``--lo`` to ``--hi`` (default the clearance,
8-12 mm). For each batch size it prints, one figure a line:

- compile time: tracing, lowering and XLA compilation (``jit(...).lower(...).compile()``),
  apart from the run;
- run time of the compiled batch (inputs placed on the devices, outputs back on the
  host, as `sweep` does per chunk), steps per run (mean and max: a vmapped batch steps
  until its slowest member is done) and the wall time per batch step;
- throughput: designs x simulated s per wall s, its ratio to batch 1, and designs of
  ``--duration`` simulated seconds per minute.

``--saving-batch B`` (default 8; 0: skip) then compares, at batch B, what saving costs under
`jax.vmap`: outputs saved over the final window only (what sweeps use, ``window_only=True``),
over the whole run (``window_only=False``), and at the final time only (a floor: no
metrics). Saving the whole run's time series under vmap was what made batched runs slow in
a prototype (a batched save writes into the whole output buffer each step).

    taskset -c 1 python benchmarks/bench_sweep.py                       # CPU: batches 1, 8, 64, 2 s
    python benchmarks/bench_sweep.py --duration 5 --batches 256 1024 4096 --saving-batch 0 --budget 420   # GPU

``--budget S`` skips a batch size whose estimated compile + run would end past S seconds
after the start (estimated from the last size: its compile time plus its run time times
the batch ratio to the power ``--scaling``, 1 by default).
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time

import jax
import jax.numpy as jnp
import numpy as np
from jax.sharding import Mesh, NamedSharding
from jax.sharding import PartitionSpec as P

import drilljax
from drilljax.design.objectives import metric_arrays
from drilljax.design.sweep import batch_function, run_chunk, transient
from drilljax.simulation.dynamics import build_vector_field
from drilljax.simulation.simulate import simulate, solve
from drilljax.simulation.starts import initial_state


def line(label: str, value: str):
    print(f"  {label:<56s} {value}", flush=True)


def machine() -> str:
    import jaxlib

    aff = sorted(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else "?"
    a, b, c = os.getloadavg()
    return (f"machine: {platform.system()} {platform.machine()} {platform.processor()}, {os.cpu_count()} CPUs "
            f"(affinity {aff}), load {a:.2f} {b:.2f} {c:.2f}; Python {platform.python_version()}, jax "
            f"{jax.__version__}, jaxlib {jaxlib.__version__}; devices {jax.devices()}")


def full_saving(case, key=None):
    """Metrics from a run that saves its whole time series (``window_only=False``)."""
    return metric_arrays(case, simulate(case))


def final_only(case, key=None):
    """A run that saves only its final time: the cost of the solve without output saving."""
    vf = build_vector_field(case)
    sim = case.simulation
    sol = solve(vf, initial_state(vf, sim.start), 0.0, sim.duration, jnp.asarray([sim.duration]), rtol=sim.rtol,
                atol=sim.atol, max_steps=sim.max_steps, solver=sim.solver)
    outputs, _ = sol.ys
    return dict(steps=sol.stats["num_steps"], result=sol.result._value, bit_speed_end=outputs["bit_speed"][-1])


def measure(case, fn, key, values, devices, repeats=1):
    """Compile and run one batch (`repeats` times, the fastest kept); returns a dict of figures."""
    nd = len(devices)
    B = len(values)
    padded = -(-B // nd) * nd
    mesh = Mesh(np.array(devices), ("batch",))
    rep, bat = NamedSharding(mesh, P()), NamedSharding(mesh, P("batch"))
    dcase = jax.device_put(case, rep)
    params = np.asarray(values, dtype=float)[:, None]
    keys = np.zeros((B, 2), np.uint32)
    f = batch_function(fn, (key,), False, tuple(devices))
    t = time.perf_counter()
    idx = np.minimum(np.arange(padded), B - 1)
    compiled = f.lower(dcase, jax.device_put(params[idx], bat), jax.device_put(keys[idx], bat)).compile()
    t_compile = time.perf_counter() - t
    runs = []
    for _ in range(repeats):
        t, c = time.perf_counter(), time.process_time()
        out = run_chunk(compiled, dcase, params, keys, 0, B, padded, bat)
        runs.append((time.perf_counter() - t, time.process_time() - c))
    t_run, t_cpu = min(runs)
    steps = out["steps"].astype(float)
    return dict(B=B, compile=t_compile, run=t_run, cpu=t_cpu, steps_mean=steps.mean(), steps_max=steps.max(),
                failed=int((out["result"] != 0).sum()), repeats=repeats)


def report(fig, T, per_design_1=None):
    B = fig["B"]
    thr = B * T / fig["run"]
    print(f"batch {B}:", flush=True)
    line("compile (trace + lower + XLA compile)", f"{fig['compile']:.1f} s")
    line("run of the compiled batch (incl. host transfer)", f"{fig['run']:.2f} s wall, {fig['cpu']:.2f} s CPU"
         + (f" (fastest of {fig['repeats']})" if fig["repeats"] > 1 else ""))
    line("steps per run: mean / max", f"{fig['steps_mean']:.0f} / {fig['steps_max']:.0f}"
         + (f"  ({fig['failed']} failed)" if fig["failed"] else ""))
    line("wall per batch step", f"{fig['run'] / fig['steps_max'] * 1e6:.0f} us")
    line("throughput", f"{thr:.3f} designs x sim-s / wall-s"
         + (f"  ({thr / per_design_1:.2f} x batch 1)" if per_design_1 else "")
         + f"; {B * T / fig['cpu']:.3f} per CPU-s")
    line(f"designs of {T:g} simulated s per minute", f"{60 * B / fig['run']:.1f}")
    return thr


def saving(case, args, devices, t_start, last):
    """What saving outputs costs per batch step under vmap, at batch ``--saving-batch``."""
    B, T, sim = args.saving_batch, args.duration, case.simulation
    values = np.linspace(args.lo, args.hi, B)
    clock = "cpu" if devices[0].platform == "cpu" else "run"  # the host's CPU time means nothing on a GPU
    print(f"output saving under vmap, batch {B} (per batch step = run / max steps; ratios of "
          f"{'CPU' if clock == 'cpu' else 'wall'} times to the final-time-only run):", flush=True)
    n_window = int(round(sim.window * sim.save_rate)) + 1
    n_full = int(round(T * sim.save_rate)) + 1
    per = {}
    for name, label, fn in (("window", f"final window only ({n_window} samples; what sweeps save)", transient),
                            ("none", "final time only (1 sample: no saving)", final_only),
                            ("full", f"whole run ({n_full} samples)", full_saving)):
        if args.budget is not None and last is not None:
            est = ((last["compile"] if name != "window" or last["B"] != B else 0)
                   + args.saving_repeats * last["run"] * max(1.0, B / last["B"]) ** args.scaling)
            if time.perf_counter() - t_start + est > args.budget:
                line(label, f"skipped (estimated {est:.0f} s would pass the {args.budget:g} s budget)")
                continue
        try:
            fig = measure(case, fn, args.key, values, devices, args.saving_repeats)
        except Exception as e:  # noqa: BLE001  (e.g. out of device memory for the whole run's outputs)
            line(label, f"failed: {type(e).__name__}: {str(e).splitlines()[0][:120]}")
            continue
        last = fig
        per[name] = fig[clock] / fig["steps_max"] * 1e6
        cached = " (cached)" if fig["compile"] < 1 else ""
        line(label, f"{fig['run'] / fig['steps_max'] * 1e6:.0f} us wall, {fig['cpu'] / fig['steps_max'] * 1e6:.0f} "
                    f"us CPU per batch step; run {fig['run']:.2f} s, compile {fig['compile']:.1f} s{cached}")
    if "none" in per:
        for name in ("window", "full"):
            if name in per:
                line(f"{name} saving / no saving, per step", f"{per[name] / per['none']:.3f}")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--case", default="da")
    ap.add_argument("--duration", type=float, default=2.0)
    ap.add_argument("--window", type=float, default=0.5)
    ap.add_argument("--batches", type=int, nargs="+", default=[1, 8, 64])
    ap.add_argument("--key", default="impactors.clearance")
    ap.add_argument("--lo", type=float, default=0.008)
    ap.add_argument("--hi", type=float, default=0.012)
    ap.add_argument("--saving-batch", type=int, default=8, help="batch of the output-saving comparison (0: skip)")
    ap.add_argument("--saving-repeats", type=int, default=2, help="runs of each saving variant; the fastest is kept")
    ap.add_argument("--repeats", type=int, default=1, help="runs of each compiled batch; the fastest is kept")
    ap.add_argument("--budget", type=float, default=None, help="seconds; skip batch sizes that would end later")
    ap.add_argument("--scaling", type=float, default=1.0,
                    help="budget estimate: run time grows as (batch ratio) ** scaling (1 on a CPU; less on a GPU)")
    ap.add_argument("--set", dest="overrides", action="append", default=[])
    args = ap.parse_args(argv)
    t_start = time.perf_counter()
    print(machine(), flush=True)
    T = args.duration
    case = drilljax.load_case(args.case, [f"simulation.duration={T}", f"simulation.window={min(args.window, T)}",
                                          *args.overrides])
    devices = jax.devices()
    sim = case.simulation
    print(f"case {args.case}: {T:g} s simulated, metrics over the last {sim.window:g} s at {sim.save_rate:g} Hz, "
          f"{sim.lateral_modes} lateral / {sim.torsional_modes} torsional modes, {sim.solver}, rtol {sim.rtol:g}; "
          f"designs: {args.key} {args.lo:g}-{args.hi:g}; {len(devices)} device(s)", flush=True)
    thr1, last = None, None
    for B in args.batches:
        if args.budget is not None and last is not None:
            est = last["compile"] + last["run"] * max(1.0, B / last["B"]) ** args.scaling
            if time.perf_counter() - t_start + est > args.budget:
                print(f"batch {B}: skipped (estimated {est:.0f} s would pass the {args.budget:g} s budget)", flush=True)
                continue
        values = np.linspace(args.lo, args.hi, B) if B > 1 else np.array([0.5 * (args.lo + args.hi)])
        fig = measure(case, transient, args.key, values, devices, args.repeats)
        thr = report(fig, T, thr1)
        if B == 1:
            thr1 = thr
        last = fig
    if args.saving_batch:
        saving(case, args, devices, t_start, last)
    print(f"total {time.perf_counter() - t_start:.0f} s", flush=True)


if __name__ == "__main__":
    sys.exit(main())
