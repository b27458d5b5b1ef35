r"""Start-up latency of the command line: each command in a fresh process, as a user runs it.

For every command it prints the median wall time of ``--repeats`` calls and, for the commands
that compile, how many XLA programs a call compiles (``JAX_LOG_COMPILES``), in three ways:

- ``off``: no persistent cache (``DRILLJAX_CACHE_DIR=off``): every process compiles;
- ``cold``: the first call into an empty cache folder (compiles and stores);
- ``warm``: later calls with that folder filled (loads instead of compiling).

The instant commands (``case list``, ``--help``, a misspelt case, an unknown key) are timed once
per repeat. With ``--before REV`` every figure is also measured for the drilljax of git revision
REV (checked out into a temporary worktree and run from it), in the same run, so that the two
columns come from the same machine under the same load. ``--reproduce`` adds
``drilljax reproduce --quick`` with an empty cache (the first run on a fresh clone), once, for
the current drilljax; ``--reproduce-before`` for REV too (it took 7-18 min at 1744c33).

    python benchmarks/bench_startup.py --before 1744c33
    python benchmarks/bench_startup.py --before 1744c33 --reproduce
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
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
INSTANT = {
    "case list": ["case", "list"],
    "--help": ["--help"],
    "misspelt case": ["modes", "rbo"],
    "unknown key": ["simulate", "rob", "--set", "impactors.clearence=0.02"],
}
COMPILING = {
    "modes rob --json": ["modes", "rob", "--json"],
    "simulate da 2 s": ["simulate", "da", "--duration", "2", "--json", "--no-progress"],
}


def call(argv, root: Path, env: dict, cwd: str):
    """Wall time (s) and the number of XLA programs compiled of ``python -m drilljax.cli ARGV``
    run from the drilljax at `root`."""
    env = dict(env, PYTHONPATH=str(root), JAX_LOG_COMPILES="1")
    t = time.perf_counter()
    p = subprocess.run([sys.executable, "-m", "drilljax.cli", *argv], env=env, capture_output=True, text=True,
                       stdin=subprocess.DEVNULL, cwd=cwd)
    dt = time.perf_counter() - t
    if p.returncode not in (0, 2):
        sys.exit(f"{' '.join(argv)} failed ({p.returncode}):\n{p.stderr[-2000:]}")
    return dt, p.stderr.count("Finished XLA compilation")


def measure(root: Path, repeats: int, reproduce: bool, tmp: str) -> dict:
    """``{row: (seconds, programs)}`` for the drilljax at `root`."""
    out = {}
    base = dict(os.environ)
    imports = []
    for _ in range(repeats):  # what every computing command pays first (the same environment for every root)
        t = time.perf_counter()
        subprocess.run([sys.executable, "-c", "import jax.numpy"], check=True, stdin=subprocess.DEVNULL, cwd=tmp)
        imports.append(time.perf_counter() - t)
    out["python -c 'import jax'"] = (statistics.median(imports), None)
    for name, argv in INSTANT.items():
        out[name] = (statistics.median(call(argv, root, base, tmp)[0] for _ in range(repeats)), None)
    for name, argv in COMPILING.items():
        cache = tempfile.mkdtemp(dir=tmp)
        off = [call(argv, root, dict(base, DRILLJAX_CACHE_DIR="off"), tmp) for _ in range(repeats)]
        cold = call(argv, root, dict(base, DRILLJAX_CACHE_DIR=cache), tmp)
        warm = [call(argv, root, dict(base, DRILLJAX_CACHE_DIR=cache), tmp) for _ in range(repeats)]
        out[f"{name}, off"] = (statistics.median(t for t, _ in off), off[0][1])
        out[f"{name}, cold"] = cold
        out[f"{name}, warm"] = (statistics.median(t for t, _ in warm), warm[0][1])
    if reproduce:
        cache = tempfile.mkdtemp(dir=tmp)
        folder = tempfile.mkdtemp(dir=tmp)
        out["reproduce --quick, cold"] = call(["reproduce", "--quick", "--json", "--out", folder], root,
                                              dict(base, DRILLJAX_CACHE_DIR=cache), tmp)
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=3, help="calls per way and command (default 3)")
    ap.add_argument("--before", metavar="REV", help="also measure the drilljax of this git revision")
    ap.add_argument("--reproduce", action="store_true", help="also time `drilljax reproduce --quick`, cold")
    ap.add_argument("--reproduce-before", action="store_true", help="the same for --before REV too")
    args = ap.parse_args()
    print(f"{platform.system()} {platform.release()} {platform.machine()}, {os.cpu_count()} CPUs, "
          f"load {os.getloadavg()[0]:.2f}; python {platform.python_version()}, jax {version('jax')}, "
          f"jaxlib {version('jaxlib')}, ml_dtypes {version('ml_dtypes')}; CPU device")
    with tempfile.TemporaryDirectory() as tmp:
        roots = {"now": ROOT}
        if args.before:
            worktree = Path(tmp) / "before"
            subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", str(worktree), args.before],
                           check=True, capture_output=True)
            roots = {args.before: worktree, "now": ROOT}
        try:
            results = {k: measure(r, args.repeats, args.reproduce and (k == "now" or args.reproduce_before), tmp)
                       for k, r in roots.items()}
        finally:
            if args.before:
                subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(worktree)],
                               capture_output=True)
    heads = list(results)
    print(f"{'':28s}" + "".join(f"{h:>24s}" for h in heads))
    for row in results["now"]:
        cells = []
        for h in heads:
            if row not in results[h]:
                cells.append("not measured")
                continue
            t, n = results[h][row]
            cells.append(f"{t:8.2f} s" + (f" ({n:3d} programs)" if n is not None else " " * 15))
        print(f"{row:28s}" + "".join(f"{c:>24s}" for c in cells))


if __name__ == "__main__":
    main()
