"""The `drilljax` command line's arguments: the parser and its one-line usage errors. Plain
Python, so that `--help`, `--version` and bad arguments answer before JAX is loaded."""

from __future__ import annotations

import argparse

from drilljax._version import __version__

# `drilljax simulate` shows a progress bar by default only for runs at least this long (s). The bar
# calls back into Python from the compiled run, and JAX does not cache such a program
# (`drilljax.simulation.cache`), so a short run skips it and loads its compiled program in later calls.
PROGRESS_MIN_DURATION = 20.0
CACHE_EPILOG = ("Compiled programs are cached on disk for later calls, in $DRILLJAX_CACHE_DIR or else "
                "$XDG_CACHE_HOME/drilljax/xla (~/.cache/drilljax/xla); DRILLJAX_CACHE_DIR=off turns the cache off.")


class UsageError(Exception):
    """Bad command-line input; reported in one line with exit code 2."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit 2
        raise UsageError(message)


def _case_args(p):
    p.add_argument("case", help="built-in case name (see `drilljax case list`) or path to a TOML file")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a case value, VALUE a TOML literal (repeatable)")


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="drilljax",
                description="Drillstring lateral-torsional vibration with impact and torsional dampers.",
                epilog=CACHE_EPILOG)
    p.add_argument("--version", action="version", version=f"drilljax {__version__}")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)

    c = sub.add_parser("case", help="list or print cases")
    csub = c.add_subparsers(dest="case_command", metavar="{list,show}", required=True, parser_class=_Parser)
    csub.add_parser("list", help="list the built-in cases")
    show = csub.add_parser("show", help="print a case, defaults filled in, as TOML")
    _case_args(show)

    m = sub.add_parser("modes", help="natural frequencies, mode shapes, stability and critical speeds")
    _case_args(m)
    m.add_argument("--rpm", type=float, help="spin speed (default: the case's operation.rpm)")
    m.add_argument("--rpm-range", type=float, nargs=2, default=(0.0, 300.0), metavar=("LO", "HI"),
                   help="range for critical speeds (default 0 300)")
    m.add_argument("--count", type=int, default=20, help="number of modes to report (default 20)")
    m.add_argument("--method", choices=("reduced", "full"), default="reduced",
                   help="eigenproblem on the reduced modal basis (default) or on the full FE model")
    m.add_argument("--attached-impactors", action="store_true",
                   help="fix each impactor to its collar station as a lumped mass, as when they "
                        "ride their walls (drilljax.attach_impactors)")
    m.add_argument("--json", action="store_true", help="print one JSON object")
    m.add_argument("--shapes", action="store_true", help="include mode shapes")
    m.add_argument("--plot", metavar="FILE", help="plot the critical-speed mode shape nearest --rpm")

    cb = sub.add_parser("campbell", help="Campbell diagram over a speed range")
    _case_args(cb)
    cb.add_argument("--rpm-range", type=float, nargs=2, required=True, metavar=("LO", "HI"),
                    help="speed range in rpm")
    cb.add_argument("--points", type=int, default=41, help="number of speeds (default 41)")
    cb.add_argument("--count", type=int, default=20, help="modes per speed (default 20)")
    cb.add_argument("--json", action="store_true", help="print one JSON object")
    cb.add_argument("--plot", metavar="FILE", help="write the Campbell diagram (PNG)")
    s = sub.add_parser("simulate", help="nonlinear time simulation (impactors, bit torque, torsional damper)",
                       epilog=CACHE_EPILOG)
    _case_args(s)
    s.add_argument("--duration", type=float, help="simulated time in s (default: simulation.duration)")
    s.add_argument("--out", metavar="DIR", help="write result.nc, summary.json and case.toml to DIR")
    s.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    s.add_argument("--plot", action="store_true", help="with --out: also write time-series figures")
    bar = s.add_mutually_exclusive_group()
    bar.add_argument("--progress", action="store_true",
                     help="a progress bar (default: on a terminal, for runs of "
                          f"{PROGRESS_MIN_DURATION:g} s or more; a program with a bar cannot be cached, "
                          "see DRILLJAX_CACHE_DIR below)")
    bar.add_argument("--no-progress", action="store_true", help="no progress bar")
    s.add_argument("--random-start", type=int, metavar="I",
                   help="start the impactors from random start I (from 0) of --seed instead of the case's "
                        "start: the I-th member of `drilljax sweep --ensemble N --seed S`; `drilljax reproduce` "
                        "uses seed 0")
    s.add_argument("--seed", type=int, help="seed of --random-start (default 0)")

    sw = sub.add_parser("sweep", help="run a grid of designs (x an ensemble of random starts) into one dataset")
    _case_args(sw)
    sw.add_argument("--grid", action="append", default=[], metavar="KEY=LO:HI:N", required=True,
                    help="a grid axis: N values of the case key KEY from LO to HI (N = 1: LO), or KEY=V1,V2,... "
                         "for those values; repeatable, the grid is their Cartesian product")
    sw.add_argument("--ensemble", type=int, metavar="N",
                    help="run each design from N random starts, the same for every design (default: the case's start)")
    sw.add_argument("--seed", type=int, default=0, help="seed of the ensemble's random starts (default 0)")
    sw.add_argument("--method", choices=("transient", "steady"), default="transient",
                    help="time simulation of each design (default) or its synchronous fixed point and stability")
    sw.add_argument("--duration", type=float, help="simulated time in s (default: simulation.duration)")
    sw.add_argument("--chunk", type=int, metavar="C",
                    help="most runs per vmapped batch (default: one per CPU device, where single runs are "
                         "faster; on an accelerator as many as memory allows, up to 4096 per device)")
    sw.add_argument("--out", metavar="FILE", required=True,
                    help="netCDF file to write; finished chunks are kept in FILE.partial/ until it is written, "
                         "and a rerun of the same sweep resumes from them")
    sw.add_argument("--quiet", action="store_true", help="no progress bar and no summary line")

    r = sub.add_parser("reproduce", help="run the paper's cases and write figures and a comparison table")
    r.add_argument("--out", metavar="DIR", default="drilljax-reproduce",
                   help="output folder (default drilljax-reproduce)")
    r.add_argument("--quick", action="store_true",
                   help="short runs (3 s, 2-4 random starts per ensemble) for a fast check of the whole pipeline")
    r.add_argument("--json", action="store_true", help="print the comparison table as JSON")
    r.add_argument("--no-progress", action="store_true", help="no progress bar")
    return p
