"""Everything the command line checks before it loads JAX or builds a model: the options, the
output paths, and the case with its overrides (`drilljax.io.casefile`, `drilljax.io.grid`). A
problem is a `UsageError` or a `CaseError` naming the option or key, reported in one line."""

from __future__ import annotations

import argparse
import math
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path

from drilljax.cli.parser import UsageError
from drilljax.errors import SweepError
from drilljax.io.casefile import check_duration, load_case_dict
from drilljax.io.grid import SweepInput, check_options, prepare


@dataclass(frozen=True)
class Job:
    """A checked command: its arguments, its resolved case dict (commands that take a case) and,
    for `sweep`, its checked grid."""

    args: argparse.Namespace
    resolved: dict | None = None
    sweep: SweepInput | None = None


def positive_range(lo: float, hi: float, flag: str) -> None:
    if not (lo >= 0 and hi > lo and math.isfinite(hi)):
        raise UsageError(f"{flag}: need 0 <= LO < HI, both finite, got {lo:g} {hi:g}")


def speed(rpm: float | None, flag: str) -> None:
    if rpm is not None and not (math.isfinite(rpm) and rpm >= 0):
        raise UsageError(f"{flag}: must be finite and not negative, got {rpm}")


def at_least(value: int, low: int, flag: str) -> None:
    if value < low:
        raise UsageError(f"{flag}: must be at least {low}, got {value}")


def writable(path, flag: str, *, folder: bool) -> None:
    """Fail before any work if `path` (a folder, or a file) cannot be written: a file where a
    folder is asked for or the reverse, or no writable folder to create it in."""
    p = Path(path)
    if p.exists() and p.is_dir() != folder:
        raise UsageError(f"{flag}: {p} exists and is {'not ' if folder else ''}a folder")
    anc = p if folder and p.exists() else p.parent  # where the first new entry is made
    while not anc.exists():
        anc = anc.parent
    if not anc.is_dir():
        raise UsageError(f"{flag}: {anc} is not a folder, so {p} cannot be created")
    if not os.access(anc, os.W_OK | os.X_OK):
        raise UsageError(f"{flag}: cannot write in {anc}")
    try:  # permissions do not tell everything (root, read-only or virtual file systems): try it
        os.rmdir(tempfile.mkdtemp(prefix=".drilljax-probe-", dir=anc))
    except OSError as e:
        raise UsageError(f"{flag}: cannot create {p} in {anc} ({e.strerror})") from None


def _modes(args) -> Job:
    positive_range(*args.rpm_range, "--rpm-range")
    speed(args.rpm, "--rpm")
    at_least(args.count, 1, "--count")
    if args.plot:
        writable(args.plot, "--plot", folder=False)
    return Job(args, load_case_dict(args.case, args.overrides))


def _campbell(args) -> Job:
    positive_range(*args.rpm_range, "--rpm-range")
    at_least(args.points, 2, "--points")
    at_least(args.count, 1, "--count")
    if args.plot:
        writable(args.plot, "--plot", folder=False)
    return Job(args, load_case_dict(args.case, args.overrides))


def _simulate(args) -> Job:
    if args.plot and not args.out:
        raise UsageError("--plot needs --out DIR")
    if args.random_start is not None and args.random_start < 0:
        raise UsageError(f"--random-start: must be a start index >= 0, got {args.random_start}")
    if args.seed is not None and args.random_start is None:
        raise UsageError("--seed: only with --random-start I")
    if args.out:
        writable(args.out, "--out", folder=True)
    resolved = load_case_dict(args.case, args.overrides)
    sim = resolved["simulation"]
    if args.duration is not None:
        sim["duration"] = check_duration(args.duration, sim["save_rate"], "--duration")
        sim["window"] = min(sim["window"], sim["duration"])
    imp = resolved["impactors"]
    if args.random_start is not None and not (imp["enabled"] and imp["masses"]):
        raise UsageError("--random-start: the case simulates no impactors (impactors.enabled = false "
                         "or no impactors.stations)")
    return Job(args, resolved)


def _sweep(args) -> Job:
    writable(args.out, "--out", folder=False)
    try:
        check_options(args.method, args.ensemble, args.chunk)
        job = prepare(args.case, args.overrides, args.grid, args.duration)
    except SweepError as e:
        raise UsageError(str(e)) from None
    return Job(args, job.resolved, job)


def _reproduce(args) -> Job:
    writable(args.out, "--out", folder=True)
    return Job(args)


def _case(args) -> Job:
    return Job(args, load_case_dict(args.case, args.overrides) if args.case_command == "show" else None)


CHECKS = {"case": _case, "modes": _modes, "campbell": _campbell, "simulate": _simulate, "sweep": _sweep,
          "reproduce": _reproduce}


def check(args: argparse.Namespace) -> Job:
    """The checked `Job` of parsed arguments; raises `UsageError` or `CaseError`."""
    return CHECKS[args.command](args)
