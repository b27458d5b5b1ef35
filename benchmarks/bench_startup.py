r"""Start-up latency: how long a command takes in a fresh process, with and without the cache.

On the CPU compilation takes most of a short run. Each command below runs ``--repeats``
times in a fresh process (as a user runs it), and the script prints the median wall time
of each way:

- ``off``: no persistent cache (``DRILLJAX_CACHE_DIR=off``): every process compiles;
- ``cold``: the first call into an empty cache folder (compiles and stores);
- ``warm``: later calls with that folder filled (loads instead of compiling).

Then, in fresh processes without the cache, three library calls as drilljax makes them (each
one compiled program, `equinox.filter_jit`) and eagerly (the Python function under the
``filter_jit``, ``__wrapped__``: the model's
assembly and modal reduction, and Newton's solve, then compile operation by operation), each
timed from the call to its result: `simulate` of `da` for 2 s, `steady_metrics` of `da` at a
3 mm clearance, and `dissipation_audit` of `da` over 1 s.

    python benchmarks/bench_startup.py --pin-core 1
    python benchmarks/bench_startup.py --pin-core 1 --commands      # the library calls only
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from importlib.metadata import version

COMMANDS = {
    "simulate": ["simulate", "da", "--duration", "2", "--json"],
    "modes": ["modes", "da", "--json"],
    "sweep": ["sweep", "da", "--grid", "impactors.clearance=0.01,0.02", "--duration", "2", "--quiet"],
}

FUNCTIONS = ("simulate", "steady_metrics", "dissipation_audit")
IN_PROCESS = r"""
import sys, time
import jax, drilljax
from drilljax.audit import dissipation_audit
from drilljax.simulate import simulate
from drilljax.steady import steady_metrics
name, way = sys.argv[1:]
f = {"simulate": simulate, "steady_metrics": steady_metrics, "dissipation_audit": dissipation_audit}[name]
if way == "eager":  # the compiled cores' Python functions (simulate and the audit wrap theirs)
    from drilljax.audit import _dissipation_audit
    from drilljax.simulate import _simulate
    f = {"simulate": _simulate, "steady_metrics": steady_metrics,
         "dissipation_audit": _dissipation_audit}[name].__wrapped__
if name == "simulate":
    case = drilljax.load_case("da", ["simulation.duration=2.0"])
    call = lambda c: f(c, 2.0, y0=None, t0=0.0, progress=False, adjoint=None, window_only=False).outputs
elif name == "steady_metrics":
    case, call = drilljax.load_case("da", ["impactors.clearance=0.003"]), f
else:
    case, call = drilljax.load_case("da"), lambda c: f(c, 1.0, y0=None, t0=0.0)
t = time.perf_counter()
jax.block_until_ready(call(case))
print(time.perf_counter() - t)
"""


def wall(argv, env, taskset):
    t = time.perf_counter()
    p = subprocess.run([*taskset, sys.executable, *argv], env=env, capture_output=True, text=True,
                       stdin=subprocess.DEVNULL)
    dt = time.perf_counter() - t
    if p.returncode != 0:
        sys.exit(f"{' '.join(argv)} failed ({p.returncode}):\n{p.stderr[-2000:]}")
    return dt, p.stdout


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=3, help="calls per way and command (default 3)")
    ap.add_argument("--pin-core", type=int, help="run every process on this CPU core (taskset)")
    ap.add_argument("--commands", nargs="*", choices=tuple(COMMANDS), default=list(COMMANDS),
                    help="the commands to time (default all; none: the library calls only)")
    ap.add_argument("--functions", nargs="*", choices=FUNCTIONS, default=list(FUNCTIONS),
                    help="the library calls to time (default all)")
    args = ap.parse_args()
    taskset = [] if args.pin_core is None else ["taskset", "-c", str(args.pin_core)]
    print(f"{platform.system()} {platform.release()} {platform.machine()}, {os.cpu_count()} CPUs, "
          f"core {args.pin_core if args.pin_core is not None else 'any'}; python {platform.python_version()}, "
          f"jax {version('jax')}, jaxlib {version('jaxlib')}, equinox {version('equinox')}, "
          f"EQX_ON_ERROR={os.environ.get('EQX_ON_ERROR', '(drilljax: nan)')}; CPU device")
    with tempfile.TemporaryDirectory() as tmp:
        calls = iter(range(10**6))

        def argv(name):  # a sweep writes a new file each call (an existing one would be resumed)
            out = ["--out", os.path.join(tmp, f"sweep-{next(calls)}.nc")] if name == "sweep" else []
            return ["-m", "drilljax.cli", *COMMANDS[name], *out]

        for name in args.commands:
            cache = os.path.join(tmp, f"cache-{name}")
            off_env, on = dict(os.environ, DRILLJAX_CACHE_DIR="off"), dict(os.environ, DRILLJAX_CACHE_DIR=cache)
            off = [wall(argv(name), off_env, taskset)[0] for _ in range(args.repeats)]
            cold, _ = wall(argv(name), on, taskset)
            warm = [wall(argv(name), on, taskset)[0] for _ in range(args.repeats)]
            size = sum(os.path.getsize(os.path.join(cache, f)) for f in os.listdir(cache))
            print(f"drilljax {' '.join(COMMANDS[name])}")
            print(f"  off  {statistics.median(off):6.2f} s  (median of {args.repeats})")
            print(f"  cold {cold:6.2f} s")
            print(f"  warm {statistics.median(warm):6.2f} s  (median of {args.repeats}); "
                  f"cache {len(os.listdir(cache))} files, {size / 1e6:.2f} MB")
    env = dict(os.environ, DRILLJAX_CACHE_DIR="off")
    for name in args.functions:
        print(f"{name} in a fresh process without the cache, from the call to its result:")
        for way in ("program", "eager"):
            times = [float(wall(["-c", IN_PROCESS, name, way], env, taskset)[1]) for _ in range(args.repeats)]
            print(f"  {way:<8s} {statistics.median(times):6.2f} s  (median of {args.repeats})")


if __name__ == "__main__":
    main()
