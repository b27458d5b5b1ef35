"""Modal-analysis timings: CLI cold start, repeated in-process analysis, a vmapped batch of variants.

    python benchmarks/bench_modes.py                  # everything, on the default JAX device
    python benchmarks/bench_modes.py --skip-cli       # in-process figures only
    python benchmarks/bench_modes.py --pin-one-cpu    # everything on one CPU (steadier on jaxlib 0.10.2)
    JAX_PLATFORMS=cpu python benchmarks/bench_modes.py --batch 256

Prints one line per figure, with units, after a line describing the machine. What each
figure measures is in benchmarks/README.md. Aims: a repeated modal analysis of `rob`
under 50 ms, a cold `drilljax modes rob` under 10 s.

The vmapped batch runs in a child process with a time limit: with jaxlib 0.10.2 on CPU, a
batch that varies the mass matrix (here the collar diameter) runs batched LAPACK Cholesky
factorisations concurrently on XLA's intra-op thread pool and can deadlock there (seen on a
2-CPU machine). If the child does not finish, the script says so and measures the batch again
pinned to one CPU, where the pool has a single thread and the batch runs.
"""

from __future__ import annotations

import argparse
import os
import platform
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path

if "--pin-one-cpu" in sys.argv[1:]:  # before JAX creates its thread pools, which it sizes from the affinity
    os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})

import equinox as eqx  # noqa: E402
import jax  # noqa: E402
import jax.numpy as jnp  # noqa: E402
import jaxlib  # noqa: E402

import drilljax  # noqa: E402

AIM_REPEATED_S = 0.050
AIM_CLI_S = 10.0
OD_KEY = "sections.drill_collar.outer_diameter"


def machine() -> str:
    cpus = os.cpu_count()
    usable = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else cpus
    dev = jax.devices()[0]
    return (f"machine: {platform.system()} {platform.machine()}, {cpus} CPUs ({usable} usable), "
            f"Python {platform.python_version()}, jax {jax.__version__}, jaxlib {jaxlib.__version__}, "
            f"device {dev.platform} ({getattr(dev, 'device_kind', dev)}), x64 {jax.config.jax_enable_x64}")


def cli_command(case: str) -> list[str]:
    """`drilljax modes CASE` from the environment that runs this script."""
    exe = Path(sys.executable).parent / "drilljax"
    if exe.exists():
        return [str(exe), "modes", case]
    found = shutil.which("drilljax")
    return [found, "modes", case] if found else [sys.executable, "-m", "drilljax.cli.main", "modes", case]


def time_cli(cmd: list[str]) -> float:
    t0 = time.perf_counter()
    r = subprocess.run(cmd, stdin=subprocess.DEVNULL, capture_output=True, text=True)
    dt = time.perf_counter() - t0
    if r.returncode != 0:
        sys.exit(f"bench_modes: `{' '.join(cmd)}` failed with exit code {r.returncode}:\n{r.stderr}")
    return dt


def first_and_repeated(f, repeats: int) -> tuple[float, list[float]]:
    """Wall time (s) of the first call (trace + compile + run) and of `repeats` further calls."""
    t0 = time.perf_counter()
    jax.block_until_ready(f())
    first = time.perf_counter() - t0
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        jax.block_until_ready(f())
        times.append(time.perf_counter() - t0)
    return first, times


def ms(s: float) -> str:
    return f"{s * 1e3:.2f} ms"


def aim(value: float, limit: float) -> str:
    shown = f"{limit * 1e3:g} ms" if limit < 1 else f"{limit:g} s"
    return f"aim < {shown}: {'met' if value < limit else 'NOT met'}"


def batch_figures(case, name: str, size: int, repeats: int, single: float | None) -> None:
    """(c) complex_modes vmapped over `size` collar outer diameters 0.14-0.16 m.

    The case is an argument of the compiled function (not a closed-over constant), so XLA
    does not constant-fold the model at compile time.
    """
    ods = jnp.linspace(0.14, 0.16, size)
    batched = eqx.filter_jit(jax.vmap(
        lambda d, c: drilljax.complex_modes(drilljax.replace(c, OD_KEY, d)).eigenvalues, in_axes=(0, None)))
    first, times = first_and_repeated(lambda: batched(ods, case), repeats)
    med = statistics.median(times)
    what = f"vmap complex_modes over {size} collar outer diameters 0.14-0.16 m ({name})"
    print(f"{what}: first call {first:.2f} s, of which compilation ~ {first - med:.2f} s", flush=True)
    print(f"{what}: median {med:.3f} s per batch over {len(times)} runs = {ms(med / size)} per variant"
          + (f" (single analysis {ms(single)}: {single * size / med:.1f}x throughput)" if single else ""),
          flush=True)


def run_batch_child(args, single: float | None, pin: bool) -> bool:
    """Run the batch figures in a child process within `args.batch_timeout`; True if it finished."""
    cmd = [sys.executable, __file__, "--case", args.case, "--batch", str(args.batch),
           "--batch-repeats", str(args.batch_repeats), "--batch-child"]
    if single is not None:
        cmd += ["--single-s", repr(single)]
    if pin or args.pin_one_cpu:
        cmd.append("--pin-one-cpu")
    try:
        r = subprocess.run(cmd, stdin=subprocess.DEVNULL, capture_output=True, text=True,
                           timeout=args.batch_timeout)
    except subprocess.TimeoutExpired as e:
        out = e.stdout.decode() if isinstance(e.stdout, bytes) else (e.stdout or "")
        sys.stdout.write(out)
        print(f"vmap batch{' (pinned to one CPU)' if pin else ''}: did not finish within {args.batch_timeout:g} s "
              "(killed; on CPU with jaxlib 0.10.2 this is the batched-LAPACK thread-pool deadlock, "
              "see benchmarks/README.md)", flush=True)
        return False
    sys.stdout.write(r.stdout)
    if r.returncode != 0:
        print(f"vmap batch child failed (exit code {r.returncode}):\n{r.stderr}", flush=True)
        return False
    return True


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--case", default="rob", help="built-in case or TOML path (default rob)")
    p.add_argument("--repeats", type=int, default=20, help="timed calls after compilation (default 20)")
    p.add_argument("--batch", type=int, default=64, help="variants in the vmapped batch (default 64)")
    p.add_argument("--batch-repeats", type=int, default=5, help="timed batch calls (default 5)")
    p.add_argument("--batch-timeout", type=float, default=240.0,
                   help="seconds allowed to the vmapped batch, compilation included (default 240)")
    p.add_argument("--skip-cli", action="store_true", help="skip the CLI cold-start figures")
    p.add_argument("--batch-child", action="store_true", help=argparse.SUPPRESS)
    p.add_argument("--pin-one-cpu", action="store_true",
                   help="run on one CPU (this process and the CLI runs it starts; see benchmarks/README.md)")
    p.add_argument("--single-s", type=float, default=None, help=argparse.SUPPRESS)
    args = p.parse_args(argv)

    if args.batch_child:
        if args.pin_one_cpu:
            print(f"(batch child pinned to CPU {min(os.sched_getaffinity(0))}; "
                  f"{len(os.sched_getaffinity(0))} usable)", flush=True)
        batch_figures(drilljax.load_case(args.case), args.case, args.batch, args.batch_repeats, args.single_s)
        return 0

    print(machine(), flush=True)
    name = args.case

    # (a) CLI cold start: a new Python process each time, imports and JIT compilation included.
    if not args.skip_cli:
        cmd = cli_command(name)
        shown = f"`drilljax modes {name}`"
        t1 = time_cli(cmd)
        print(f"CLI cold start {shown}, first run:  {t1:.2f} s wall ({aim(t1, AIM_CLI_S)})", flush=True)
        t2 = time_cli(cmd)
        print(f"CLI cold start {shown}, second run: {t2:.2f} s wall ({aim(t2, AIM_CLI_S)})", flush=True)

    # (b) Repeated analysis of one case in this process, after compilation.
    t0 = time.perf_counter()
    case = drilljax.load_case(name)
    print(f"load_case({name!r}): {ms(time.perf_counter() - t0)}", flush=True)
    single = None
    for label, f in (
        (f"complex_modes({name})", lambda: drilljax.complex_modes(case).eigenvalues),
        (f"natural_frequencies({name})", lambda: drilljax.natural_frequencies(case)),
        (f"critical_speeds_rad({name})", lambda: drilljax.critical_speeds_rad(case)),
        (f"modal_analysis({name}) (the CLI's computation and report)", lambda: drilljax.modal_analysis(case)),
    ):
        first, times = first_and_repeated(f, args.repeats)
        med = statistics.median(times)
        line = (f"{label}: first call {first:.2f} s (trace + compile), then median {ms(med)}, "
                f"min {ms(min(times))} over {len(times)} runs")
        if label.startswith("complex_modes"):
            single = med
            line += f" ({aim(med, AIM_REPEATED_S)})"
        print(line, flush=True)

    # (c) A vmapped batch of variants, in a child process with a time limit (see the module docstring).
    if not run_batch_child(args, single, pin=False) and hasattr(os, "sched_setaffinity"):
        run_batch_child(args, single, pin=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
