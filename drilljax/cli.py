"""The `drilljax` command line: a thin layer over the library API."""

from __future__ import annotations

import argparse
import json
import math
import os
import sys

from . import _config  # noqa: F401  (float64)

# `drilljax simulate` shows a progress bar by default only for runs at least this long (s). The bar
# calls back into Python from the compiled run, and JAX does not cache such a program
# (`drilljax.cache`), so a short run skips it and loads its compiled program in later calls.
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


def _positive_range(lo, hi, flag):
    if not (lo >= 0 and hi > lo and math.isfinite(hi)):
        raise UsageError(f"{flag}: need 0 <= LO < HI, both finite, got {lo} {hi}")


def _speed(rpm, flag):
    if rpm is not None and not (math.isfinite(rpm) and rpm >= 0):
        raise UsageError(f"{flag}: must be finite and not negative, got {rpm}")


def _check_output(path, flag, *, folder: bool):
    """Fail before any work if `path` (a folder, or a file) cannot be written: a file where a
    folder is asked for or the reverse, or no writable folder to create it in."""
    from pathlib import Path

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
    import tempfile

    try:  # permissions do not tell everything (root, read-only or virtual file systems): try it
        os.rmdir(tempfile.mkdtemp(prefix=".drilljax-probe-", dir=anc))
    except OSError as e:
        raise UsageError(f"{flag}: cannot create {p} in {anc} ({e.strerror})") from None


def _progress(args, duration: float) -> bool:
    """Whether `drilljax simulate` shows a progress bar: ``--progress``, or by default on a
    terminal for runs of `PROGRESS_MIN_DURATION` or more; never with ``--no-progress`` or ``--json``."""
    if args.no_progress or args.json:
        return False
    return args.progress or (sys.stderr.isatty() and duration >= PROGRESS_MIN_DURATION)


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="drilljax",
                description="Drillstring lateral-torsional vibration with impact and torsional dampers.",
                epilog=CACHE_EPILOG)
    from . import __version__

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
    return p


def _load(args):
    from .casefile import load_case

    return load_case(args.case, args.overrides)


def cmd_case(args):
    from .casefile import build, builtin_cases, load_case_dict, read_case_dict, to_toml

    if args.case_command == "list":
        for name in builtin_cases():
            print(f"{name:10s} {read_case_dict(name).get('description', '')}")
    else:
        resolved = load_case_dict(args.case, args.overrides)
        build(resolved)  # every check a run makes, before anything is printed
        sys.stdout.write(to_toml(resolved))


def _point_depths(case):
    import numpy as np

    from .assembly import node_depths

    z = np.asarray(node_depths(case))
    return {name: float(z[i]) for name, i in case.points}


def cmd_modes(args):
    from .attached import attach_impactors
    from .plots import mode_shapes
    from .reports import modal_analysis

    _positive_range(*args.rpm_range, "--rpm-range")
    _speed(args.rpm, "--rpm")
    if args.plot:
        _check_output(args.plot, "--plot", folder=False)
    if args.count < 1:
        raise UsageError(f"--count: must be at least 1, got {args.count}")
    loaded = _load(args)
    case = attach_impactors(loaded) if args.attached_impactors else loaded
    attached = case is not loaded  # false for a case with no impactors to attach
    res = modal_analysis(case, args.rpm, args.count, shapes=args.shapes or bool(args.plot),
                         rpm_range=tuple(args.rpm_range), method=args.method)
    if args.plot:
        lateral = [c for c in res["critical_speeds"] if c["whirl"] == "forward"]
        if lateral:
            near = min(lateral, key=lambda c: abs(c["rpm"] - res["rpm"]))
            mode_shapes([near], _point_depths(case),
                        f"{case.name}: mode shape at the critical speed {near['rpm']:.1f} rpm", args.plot)
    if not args.shapes:
        for e in res["critical_speeds"]:
            e.pop("shape", None)
    res["attached_impactors"] = attached
    if args.json:
        print(json.dumps(res))
        return
    print(f"case {res['case']} at {res['rpm']:g} rpm" + (", impactors attached" if attached else ""))
    print(f"{'#':>3} {'f (Hz)':>10} {'re (1/s)':>10} {'im (rad/s)':>11} {'zeta':>8}  kind")
    for i, e in enumerate(res["modes"]):
        kind = e["kind"] + (f" {e['whirl']}" if e["whirl"] else "")
        print(f"{i:3d} {e['frequency_hz']:10.4f} {e['eigenvalue'][0]:10.4f} {e['eigenvalue'][1]:11.4f} "
              f"{e['damping_ratio']:8.4f}  {kind}" + ("  UNSTABLE" if e["unstable"] else ""))
    ls = res["least_stable"]
    print(f"least stable root: re {ls['eigenvalue'][0]:+.4f} 1/s, im {ls['eigenvalue'][1]:.4f} rad/s"
          + ("" if ls["oscillatory"] else " (not oscillatory: a divergence if re > 0)")
          + (" (undamped: re is round-off, e.g. a mode no damping reaches)" if ls["undamped"] else "")
          + (": stable" if ls["stable"] else ": UNSTABLE"))
    so = res["slowest_overdamped"]
    if so is not None:
        print(f"slowest overdamped root: re {so['real_part']:+.4f} 1/s (time constant {so['time_constant_s']:.3g} s;"
              " a transient that does not oscillate, not listed above)")
    print(f"critical speeds in {args.rpm_range[0]:g}-{args.rpm_range[1]:g} rpm:")
    for e in res["critical_speeds"]:
        print(f"  {e['rpm']:9.2f} rpm  {e['kind']}" + (f" {e['whirl']}" if e["whirl"] else ""))


def cmd_campbell(args):
    import numpy as np

    from .modal import KINDS, campbell
    from .plots import campbell as plot_campbell
    from .reports import critical_speeds_report

    _positive_range(*args.rpm_range, "--rpm-range")
    if args.plot:
        _check_output(args.plot, "--plot", folder=False)
    if args.points < 2 or args.count < 1:
        raise UsageError("--points must be at least 2 and --count at least 1")
    case = _load(args)
    rpms = np.linspace(*args.rpm_range, args.points)
    modes = campbell(case, rpms)
    lam, valid = np.asarray(modes.eigenvalues), np.asarray(modes.valid)
    kind, fwd = np.asarray(modes.kind_index), np.asarray(modes.forward)
    n = args.count
    freq = np.where(valid, lam.imag / (2 * np.pi), np.nan)[:, :n]
    zeta = np.where(valid, -lam.real / np.abs(lam), np.nan)[:, :n]
    whirl = np.where(kind == 0, np.where(fwd >= 0.5, 1, -1), 0)[:, :n]
    crit = critical_speeds_report(case, *args.rpm_range)
    if args.plot:
        plot_campbell(rpms, freq, whirl, kind[:, :n], crit, args.plot, f"{case.name}: Campbell diagram")
    if args.json:
        nan_none = lambda a: [[None if np.isnan(x) else float(x) for x in row] for row in a]  # noqa: E731
        print(json.dumps(dict(
            case=case.name, rpm=rpms.tolist(), frequency_hz=nan_none(freq), damping_ratio=nan_none(zeta),
            kind=[[KINDS[k] for k in row] for row in kind[:, :n]],
            whirl=[[{1: "forward", -1: "backward", 0: None}[int(w)] for w in row] for row in whirl],
            critical_speeds=crit,
        )))
        return
    lo, hi = args.rpm_range
    print(f"{case.name}: critical speeds in {lo:g}-{hi:g} rpm, where the Campbell diagram's frequencies cross the "
          "spin" + ("" if args.plot else " (--plot FILE draws the diagram)") + ":")
    for e in crit:
        print(f"{e['rpm']:9.2f} rpm  {e['kind']}" + (f" {e['whirl']}" if e["whirl"] else ""))
    if not crit:
        print("  none")


def cmd_simulate(args):
    from pathlib import Path

    from .casefile import build, check_duration, load_case_dict, to_toml
    from .metrics import summary
    from .simulate import check, simulate

    if args.plot and not args.out:
        raise UsageError("--plot needs --out DIR")
    if args.out:
        _check_output(args.out, "--out", folder=True)
    if args.random_start is not None and args.random_start < 0:
        raise UsageError(f"--random-start: must be a start index >= 0, got {args.random_start}")
    if args.seed is not None and args.random_start is None:
        raise UsageError("--seed: only with --random-start I")
    resolved = load_case_dict(args.case, args.overrides)
    if args.duration is not None:
        resolved["simulation"]["duration"] = check_duration(args.duration, resolved["simulation"]["save_rate"],
                                                            "--duration")
        resolved["simulation"]["window"] = min(resolved["simulation"]["window"], args.duration)
    case = build(resolved)
    y0, start = None, {"impactors": "case"}
    if args.random_start is not None:
        from .ensemble import DEFAULT_SPREAD, case_start, start_key

        if not case.impactors.enabled or case.impactors.masses.shape[0] == 0:
            raise UsageError("--random-start: the case simulates no impactors (impactors.enabled = false "
                             "or impactors.masses = [])")
        seed = 0 if args.seed is None else args.seed
        y0 = case_start(case, start_key(seed, args.random_start))
        start = {"impactors": "random", "index": args.random_start, "seed": seed, "spread": DEFAULT_SPREAD}
    result = check(simulate(case, y0=y0, progress=_progress(args, float(case.simulation.duration))))
    summ = summary(case, result) | {"start": start}
    if summ["buckled"]:
        print(f"drilljax: warning: the string is buckled under operation.wob = {float(case.operation.wob):g} N "
              f"(lowest non-rotating lateral eigenvalue {summ['lowest_lateral_eigenvalue']:.3g} rad^2/s^2 < 0): "
              "its lateral motion diverges, and drilljax models no borehole wall to stop it; "
              "`drilljax modes` reports the divergence rate", file=sys.stderr)
    window_start = float(case.simulation.duration - case.simulation.window)
    if window_start < case.operation.spin_up:
        print(f"drilljax: warning: the metrics' window ({window_start:g}-{float(case.simulation.duration):g} s) "
              f"starts before the top drive's spin-up ends (operation.spin_up = {case.operation.spin_up:g} s), "
              "so they read the spin-up, not the drilling: run longer (--duration)", file=sys.stderr)
    if args.out:
        from .plots import simulation_overview
        from .results import save_dataset, to_dataset, write_atomic

        out = Path(args.out)
        toml_text = to_toml(resolved)
        save_dataset(to_dataset(case, result, toml_text, summ), out / "result.nc")
        write_atomic(out / "summary.json", lambda p: Path(p).write_text(json.dumps(summ, indent=2)))
        write_atomic(out / "case.toml", lambda p: Path(p).write_text(toml_text))
        if args.plot:
            simulation_overview(case, result, out / "overview.png")
    if args.json:
        print(json.dumps(summ))
        return
    amp = ", ".join(f"{p} {a:.2f} mm" for p, a in summ["amplitude_mm"].items())
    b = summ["bit_rpm"]
    print(f"{case.name}: whirl amplitude {amp}; bit {b['min']:.1f} to {b['max']:.1f} rpm (mean {b['mean']:.1f}); "
          f"stick-slip {'yes' if summ['stick_slip'] else 'no'}; {summ['impacts']} impacts; {summ['steps']} steps")


def cmd_sweep(args):
    import shlex

    from .sweep import SweepError, checkpoint_dir, prepare, summary_line, sweep

    _check_output(args.out, "--out", folder=False)
    flags = [f"--{k}={v}" for k, v in (("ensemble", args.ensemble), ("seed", args.ensemble and args.seed),
                                        ("duration", args.duration), ("chunk", args.chunk)) if v]
    command = shlex.join(["drilljax", "sweep", args.case, *(f"--set={o}" for o in args.overrides),
                          *(f"--grid={g}" for g in args.grid), f"--method={args.method}", *flags, f"--out={args.out}"])
    try:
        case, axes, toml_text = prepare(args.case, args.overrides, args.grid, args.duration)
        ds = sweep(case, axes, ensemble=args.ensemble, seed=args.seed, method=args.method, chunk=args.chunk,
                   out=args.out, progress=not args.quiet and sys.stderr.isatty(), case_toml=toml_text,
                   command=command)
    except SweepError as e:
        raise UsageError(str(e)) from None
    except KeyboardInterrupt:
        print(f"drilljax: interrupted; finished chunks are in {checkpoint_dir(args.out)}; "
              "rerun the same command to resume", file=sys.stderr)
        raise SystemExit(130) from None
    if not args.quiet:
        print(summary_line(ds, args.out))


def cmd_reproduce(args):
    from .reproduce import reproduce

    _check_output(args.out, "--out", folder=True)
    table = reproduce(args.out, quick=args.quick, progress=not args.json)
    if args.json:
        print(json.dumps(table))


COMMANDS = {"case": cmd_case, "modes": cmd_modes, "campbell": cmd_campbell, "simulate": cmd_simulate,
            "reproduce": cmd_reproduce, "sweep": cmd_sweep}


def main(argv=None) -> int:
    from .casefile import CaseError
    from .simulate import SimulationError

    try:
        args = build_parser().parse_args(argv)
        if args.command != "case":  # everything else compiles
            from .cache import enable_compilation_cache

            enable_compilation_cache()
        COMMANDS[args.command](args)
        sys.stdout.flush()  # a closed pipe shows here, not in the flush at exit
    except (CaseError, UsageError) as e:
        print(f"drilljax: error: {e}", file=sys.stderr)
        return 2
    except SimulationError as e:
        print(f"drilljax: simulation failed: {e}", file=sys.stderr)
        return 1
    except BrokenPipeError:  # the reader of stdout stopped early (e.g. `| head`): no traceback
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())  # so that the exit flush is quiet
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
