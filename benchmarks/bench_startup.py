r"""Start-up latency: how long a command takes in a fresh process, with and without the cache.

On the CPU compilation takes most of a short run. Each command below runs ``--repeats``
times in a fresh process (as a user runs it), and the script prints the median wall time
of each way:

- ``off``: no persistent cache (``DRILLJAX_CACHE_DIR=off``): every process compiles;
- ``cold``: the first call into an empty cache folder (compiles and stores);
- ``warm``: later calls with that folder filled (loads instead of compiling).

Then, in fresh processes without the cache, one `simulate` of the same case called as
drilljax does (`simulate` is one compiled program, `equinox.filter_jit`) and called eagerly
(``simulate.__wrapped__``: the model assembly and reduction then compile operation by
operation), each timed from the call to its result.

    python benchmarks/bench_startup.py --pin-core 1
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

IN_PROCESS = r"""
import sys, time
import jax, drilljax
from drilljax.simulate import simulate
case = drilljax.load_case("da", ["simulation.duration=2.0"])
f = simulate if sys.argv[1] == "program" else simulate.__wrapped__
t = time.perf_counter()
jax.block_until_ready(f(case).outputs)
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
    ap.add_argument("--commands", nargs="+", choices=tuple(COMMANDS), default=list(COMMANDS))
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
    print("simulate da, 2 s, in a fresh process without the cache, from the call to its result:")
    for way in ("program", "eager"):
        times = [float(wall(["-c", IN_PROCESS, way], env, taskset)[1]) for _ in range(args.repeats)]
        print(f"  {way:<8s} {statistics.median(times):6.2f} s  (median of {args.repeats})")


if __name__ == "__main__":
    main()
