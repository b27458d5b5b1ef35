"""Shared machinery of the optimisation scripts in ``optimize/``.

Each script describes one `Study` (which design fields are free, the baseline
case, the reference designs to beat, the default objective and settings) and
calls `main`. `main` then:

1. parses and checks the command line **before anything is written** (a bad
   value is one line on stderr naming the option or case key, exit code 2);
2. optimises the free design fields in the unconstrained space of
   `drilljax.design.DesignSpace` with ``optax.adam``, one gradient estimate per
   step: `drilljax.gradients.spsa` on the transient objective (antithetic pairs
   from common random starts), or, with ``--method steady|auto``, the implicit
   gradient of the synchronous-whirl fixed point (`drilljax.steady`) where that
   fixed point is converged *and stable* (``auto`` falls back to spsa wherever
   it is not; ``steady`` skips the step). A flagged estimate is never applied:
   the step is skipped and its reason recorded;
   The learning rate is constant, or with ``--schedule cosine`` decays to a tenth of
   ``--lr`` over the steps (the default of (c), whose optimum lies inside the range and
   was overshot at a constant rate);
3. re-evaluates the ``--candidates`` iterates with the lowest training estimates at
   their centre (an spsa value is the objective smoothed over +/- sigma) on the
   training starts, keeps the lowest as the best design and writes it as a TOML case
   (``best.toml``, runnable by ``drilljax simulate``);
4. verifies the best design by an **independent re-simulation**: fresh random
   starts (another seed), tolerances ``rtol`` and ``atol`` divided by 10 and the
   smoothing widths ``gap``, ``sliding_speed`` and ``angular_speed`` halved;
   the start design, every reference and the best design run from the *same*
   fresh starts, and the paired differences (best minus other) are reported as a
   mean with a 95 % Student-t confidence interval;
5. saves a convergence plot (``convergence.png``) and a JSON summary
   (``summary.json``).

Training estimates use one fixed set of random starts for every step (common
random numbers across iterations, so that the values of successive iterates are
comparable and the convergence curve is not swamped by start-to-start noise);
``--resample`` draws fresh starts every step instead. Either way the choice of
the best iterate is biased towards the training starts, which is what the
verification on fresh starts is for.
"""

from __future__ import annotations

import argparse
import copy
import json
import math
import os
import platform
import shlex
import sys
import time
from dataclasses import dataclass
from pathlib import Path

STUDY_FIELDS = ("masses", "clearance", "damper_inertia", "damper_friction", "damper_damping")


class UsageError(Exception):
    """Bad command-line input: reported in one line on stderr, exit code 2, nothing written."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit 2 (main catches it)
        raise UsageError(message)


@dataclass(frozen=True)
class Settings:
    """Optimisation and fidelity settings (a full run and the tiny ``--quick`` one)."""

    steps: int = 20
    pairs: int = 8
    sigma: float = 0.3
    lr: float = 0.1
    duration: float = 4.0
    window: float = 1.5
    lateral_modes: int = 12
    torsional_modes: int = 4
    verify_starts: int = 16
    verify_duration: float | None = None  # None: the training duration
    verify_window: float | None = None  # None: the training window
    candidates: int = 3  # iterates re-evaluated at their centre on the training starts to pick the best
    schedule: str = "constant"  # learning rate: "constant" or "cosine" (decays to lr / 10 over the steps)


QUICK = Settings(steps=1, pairs=2, duration=0.4, window=0.2, lateral_modes=4, torsional_modes=2, verify_starts=2,
                 verify_duration=0.4, verify_window=0.2, candidates=1)


@dataclass(frozen=True)
class Study:
    """One optimisation study.

    - `overrides`: ``KEY=VALUE`` applied to ``--case`` to make the baseline (the start design);
    - `free`: the design fields the optimiser moves (``--free`` may change them if `free_choices`);
    - `references`: name -> overrides (design fields only) of designs to compare against;
    - `robust`: ``(case key, values)`` for a robust objective (`drilljax.objectives.robust`);
    - `methods`: the gradient methods ``--method`` accepts (the first is the default).
    """

    name: str
    title: str
    overrides: tuple[str, ...]
    free: tuple[str, ...]
    objective: str
    settings: Settings
    quick: Settings = QUICK
    references: tuple[tuple[str, tuple[str, ...]], ...] = ()
    objectives: tuple[str, ...] = ()
    free_choices: tuple[str, ...] = ()
    robust: tuple[str, tuple[float, ...]] | None = None
    methods: tuple[str, ...] = ("spsa",)
    notes: str = ""
    requirement: str = ""
    show: tuple[str, ...] = ("objective", "amplitude")  # verification metrics in the plot and the report
    must_beat: tuple[tuple[str, str], ...] = (("start", "objective"),)  # (design, metric): the requirement
    bounds: tuple[tuple[str, float, float], ...] = ()  # the study's own defaults (before --bounds)


# --- command line ---------------------------------------------------------------------------------


def build_parser(study: Study) -> argparse.ArgumentParser:
    s = study.settings
    p = _Parser(prog=f"optimize/{study.name}.py", description=study.title,
                epilog="Defaults are the full run; --quick is a tiny configuration for tests. "
                       "Outputs: best.toml, convergence.png and summary.json in --out.")
    p.add_argument("--case", default="da", help="built-in case name or path to a TOML file (default da)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a case value of the baseline (after the study's own overrides; repeatable)")
    p.add_argument("--objective", default=study.objective,
                   help=f"objective to minimise (default {study.objective}); see drilljax.objectives")
    p.add_argument("--point", default="D", help="named point of the whirl objectives (default D)")
    p.add_argument("--steps", type=int, help=f"optimiser steps (default {s.steps})")
    p.add_argument("--pairs", type=int, help=f"antithetic pairs per spsa estimate (default {s.pairs})")
    p.add_argument("--sigma", type=float, help=f"spsa perturbation, unconstrained units (default {s.sigma})")
    p.add_argument("--lr", type=float, help=f"adam learning rate, unconstrained units per step (default {s.lr})")
    p.add_argument("--schedule", help=f"learning-rate schedule: constant | cosine (to lr / 10) "
                                      f"(default {s.schedule})")
    p.add_argument("--candidates", type=int, help=f"best iterates (by training estimate) re-evaluated at their "
                                                  f"centre to choose the best design (default {s.candidates})")
    p.add_argument("--duration", type=float, help=f"simulated time per run in s (default {s.duration})")
    p.add_argument("--window", type=float, help=f"final window of the objective in s (default {s.window})")
    p.add_argument("--lateral-modes", type=int, help=f"bending modes per plane (default {s.lateral_modes})")
    p.add_argument("--torsional-modes", type=int, help=f"torsional modes (default {s.torsional_modes})")
    p.add_argument("--verify-starts", type=int,
                   help=f"fresh random starts of the verification (default {s.verify_starts})")
    p.add_argument("--verify-duration", type=float,
                   help=f"simulated time of the verification in s (default {s.verify_duration or 'as --duration'})")
    p.add_argument("--verify-window", type=float,
                   help=f"final window of the verification in s (default {s.verify_window or 'as --window'})")
    p.add_argument("--verify-modes", type=int, nargs=2, metavar=("LATERAL", "TORSIONAL"),
                   help="modes of the verification (default: the case's own, e.g. 32 8 for da, without "
                        "--quick; the training modes with --quick)")
    p.add_argument("--bounds", action="append", default=[], metavar="FIELD=LO:HI",
                   help="bounds of a scalar design field (clearance, damper_inertia, damper_friction, "
                        "damper_damping; SI units); repeatable")
    if study.free_choices:
        p.add_argument("--free", default=",".join(study.free),
                       help=f"comma-separated free fields out of {', '.join(study.free_choices)} "
                            f"(default {','.join(study.free)})")
    if len(study.methods) > 1:
        p.add_argument("--method", default=study.methods[0], choices=None,
                       help=f"gradient method: {' | '.join(study.methods)} (default {study.methods[0]}); "
                            "steady: implicit gradient of the synchronous-whirl fixed point where it is "
                            "stable (a step is skipped where it is not); auto: steady where stable, else spsa")
    if study.robust is not None:
        key, values = study.robust
        p.add_argument("--values", default=",".join(f"{v:g}" for v in values),
                       help=f"comma-separated values of {key} (default {','.join(f'{v:g}' for v in values)})")
        p.add_argument("--reduce", default="mean", help="mean | max (worst case) over the values (default mean)")
    p.add_argument("--resample", action="store_true", help="fresh random starts at every step (default: one set)")
    p.add_argument("--quick", action="store_true", help="a tiny configuration (seconds of simulation), for tests")
    p.add_argument("--out", default=None, metavar="DIR", help=f"output folder (default optimize-out/{study.name})")
    p.add_argument("--seed", type=int, default=0, help="seed of the training starts and perturbations (default 0); "
                                                       "the verification uses seed + 1000003")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    return p


@dataclass
class Config:
    """Everything a run needs, checked."""

    args: argparse.Namespace
    settings: Settings
    free: tuple[str, ...]
    bounds: dict
    method: str
    values: tuple[float, ...] | None
    reduce: str
    out: Path
    base_dict: dict
    reference_dicts: dict
    verify_modes: tuple[int, int]
    dropped_references: dict  # reference name -> why it is not compared


def _positive(name, v, integer=False):
    if v is None or not (math.isfinite(v) and v > 0) or (integer and v < 1):
        raise UsageError(f"{name}: must be {'at least 1' if integer else 'a positive number'}, got {v}")


def _parse_bounds(items, free):
    from drilljax.design import SCALARS

    out = {}
    for item in items:
        name, sep, rng = item.partition("=")
        name = name.strip()
        if not sep:
            raise UsageError(f"--bounds: {item!r} must read FIELD=LO:HI")
        if name not in SCALARS:
            raise UsageError(f"--bounds {name}: unknown design field; choose from {', '.join(SCALARS)}")
        if name not in free:
            raise UsageError(f"--bounds {name}: not a free field of this study ({', '.join(free)})")
        lo_s, sep, hi_s = rng.partition(":")
        try:
            lo, hi = float(lo_s), float(hi_s)
        except ValueError:
            raise UsageError(f"--bounds {name}: {rng!r} must read LO:HI with two numbers") from None
        if not sep or not (math.isfinite(lo) and math.isfinite(hi)):
            raise UsageError(f"--bounds {name}: {rng!r} must read LO:HI with two finite numbers")
        if not lo < hi:
            raise UsageError(f"--bounds {name}: need LO < HI, got {lo:g} >= {hi:g}")
        if not lo > 0:
            raise UsageError(f"--bounds {name}: LO must be positive, got {lo:g}")
        out[name] = (lo, hi)
    return out


def configure(study: Study, argv) -> Config:
    """Parse and check the command line and the cases; raises `UsageError` (nothing is written)."""
    from drilljax import objectives as objs
    from drilljax.casefile import CaseError, build, load_case_dict

    args = build_parser(study).parse_args(argv)
    base = study.quick if args.quick else study.settings
    s = Settings(**{k: (getattr(args, k) if getattr(args, k, None) is not None else getattr(base, k))
                    for k in Settings.__dataclass_fields__})
    if s.schedule not in ("cosine", "constant"):
        raise UsageError(f"--schedule: must be cosine or constant, got {s.schedule!r}")
    for name in ("steps", "pairs", "lateral_modes", "torsional_modes", "verify_starts", "candidates"):
        _positive(f"--{name.replace('_', '-')}", getattr(s, name), integer=True)
    if s.pairs < 2:
        raise UsageError(f"--pairs: must be at least 2 (a standard error needs two pairs), got {s.pairs}")
    if s.verify_starts < 2:
        raise UsageError(f"--verify-starts: must be at least 2 (a confidence interval needs two), "
                         f"got {s.verify_starts}")
    for name in ("sigma", "lr", "duration", "window"):
        _positive(f"--{name}", getattr(s, name))
    if s.window > s.duration:
        raise UsageError(f"--window: {s.window:g} s is longer than --duration {s.duration:g} s")
    vd = s.verify_duration if s.verify_duration is not None else s.duration
    vw = s.verify_window if s.verify_window is not None else min(s.window, vd)
    _positive("--verify-duration", vd)
    _positive("--verify-window", vw)
    if vw > vd:
        raise UsageError(f"--verify-window: {vw:g} s is longer than --verify-duration {vd:g} s")
    s = Settings(**{**s.__dict__, "verify_duration": vd, "verify_window": vw})
    names = study.objectives or objs.NAMES
    if args.objective not in names:
        raise UsageError(f"--objective: unknown objective {args.objective!r}; choose from {', '.join(names)}")
    free = study.free
    if study.free_choices:
        free = tuple(f.strip() for f in args.free.split(",") if f.strip())
        if not free:
            raise UsageError("--free: give at least one field")
        for f in free:
            if f not in study.free_choices:
                raise UsageError(f"--free: unknown field {f!r}; choose from {', '.join(study.free_choices)}")
        if len(set(free)) != len(free):
            raise UsageError(f"--free: a field is repeated in {args.free!r}")
    method = getattr(args, "method", study.methods[0])
    if method not in study.methods:
        raise UsageError(f"--method: unknown method {method!r}; choose from {', '.join(study.methods)}")
    if method != "spsa" and args.objective not in objs.POINT_OBJECTIVES:
        raise UsageError(f"--method {method}: the steady state gives only the whirl objectives "
                         f"({', '.join(objs.POINT_OBJECTIVES)}), not {args.objective!r}")
    values, reduce = None, "mean"
    if study.robust is not None:
        key = study.robust[0]
        try:
            values = tuple(float(v) for v in args.values.split(","))
        except ValueError:
            raise UsageError(f"--values: {args.values!r} must be comma-separated numbers") from None
        if not values or not all(math.isfinite(v) and v > 0 for v in values):
            raise UsageError(f"--values: every value of {key} must be a positive number, got {args.values!r}")
        reduce = args.reduce
        if reduce not in ("mean", "max"):
            raise UsageError(f"--reduce: must be mean or max, got {reduce!r}")
    bounds = {n: (lo, hi) for n, lo, hi in study.bounds if n in free}
    bounds.update(_parse_bounds(args.bounds, free))

    fidelity = [f"simulation.duration={s.duration!r}", f"simulation.window={s.window!r}",
                f"simulation.lateral_modes={s.lateral_modes}", f"simulation.torsional_modes={s.torsional_modes}"]
    try:
        base_dict = load_case_dict(args.case, [*study.overrides, *fidelity, *args.overrides])
        refs = {name: load_case_dict(args.case, [*study.overrides, *fidelity, *args.overrides, *ov])
                for name, ov in study.references}
        native = load_case_dict(args.case, [*study.overrides, *args.overrides])["simulation"]
    except CaseError as e:
        raise UsageError(str(e)) from None
    if args.verify_modes is not None:
        for v, what in zip(args.verify_modes, ("lateral", "torsional"), strict=True):
            _positive(f"--verify-modes ({what})", v, integer=True)
        verify_modes = tuple(args.verify_modes)
    elif args.quick:
        verify_modes = (base_dict["simulation"]["lateral_modes"], base_dict["simulation"]["torsional_modes"])
    else:
        verify_modes = (native["lateral_modes"], native["torsional_modes"])
    sim = base_dict["simulation"]
    if sim["window"] > sim["duration"]:
        raise UsageError(f"simulation.window: {sim['window']} s is longer than simulation.duration {sim['duration']} s")
    case = build(base_dict)
    if args.objective in objs.POINT_OBJECTIVES and args.point not in dict(case.points):
        raise UsageError(f"--point: the case has no point {args.point!r} (points: {', '.join(dict(case.points))})")
    if "masses" in free and len(base_dict["impactors"]["masses"]) < 2:
        raise UsageError("impactors.masses: the mass distribution needs at least two impactors")
    space = _space(free, bounds, base_dict)
    dropped = {n: "changes a field that is not free" for n, d in refs.items()
               if not _expressible(d, base_dict, free)}  # e.g. the paper's masses with --free clearance
    if "masses" in free:
        total = sum(base_dict["impactors"]["masses"])
        for n, d in refs.items():
            if not math.isclose(sum(d["impactors"]["masses"]), total, rel_tol=1e-9):
                dropped.setdefault(n, f"its total mass {sum(d['impactors']['masses']):g} kg is not the start's "
                                      f"{total:g} kg")
    for name, lo, hi in space.bounds:
        if name in free:
            v = _case_value(base_dict, name)
            if not lo < v < hi:
                raise UsageError(f"--bounds {name}: the start design's value {v:g} lies outside ({lo:g}, {hi:g})")
            for n, d in refs.items():
                if not lo < _case_value(d, name) < hi:
                    dropped.setdefault(n, f"{name} = {_case_value(d, name):g} lies outside the bounds")
    refs = {n: d for n, d in refs.items() if n not in dropped}
    out = Path(args.out) if args.out else Path("optimize-out") / study.name
    if out.exists() and not out.is_dir():
        raise UsageError(f"--out: {out} exists and is not a folder")
    return Config(args, s, free, bounds, method, values, reduce, out, base_dict, refs, verify_modes, dropped)


def _expressible(ref: dict, base: dict, free) -> bool:
    """Whether a reference design differs from the baseline only in the study's free fields."""
    from drilljax.design import SCALARS

    a, b = copy.deepcopy(ref), copy.deepcopy(base)
    for d in (a, b):
        if "masses" in free:
            d["impactors"]["masses"] = None
        for f in free:
            if f in SCALARS:
                section, key = SCALARS[f].split(".")
                d[section][key] = None
    return a == b


def _case_value(d: dict, name: str) -> float:
    from drilljax.design import SCALARS

    section, key = SCALARS[name].split(".")
    return float(d[section][key])


def _space(free, bounds, base_dict):
    from drilljax.design import DesignSpace

    default = {n: (lo, hi) for n, lo, hi in DesignSpace(free=()).bounds}
    default.update(bounds)
    masses = base_dict["impactors"]["masses"]
    kwargs = dict(free=tuple(free), bounds=tuple((n, lo, hi) for n, (lo, hi) in default.items()))
    if masses:
        kwargs["total_mass"] = float(sum(masses))
        kwargs["mass_floor"] = min(1.0, 0.1 * float(sum(masses)) / len(masses))
    try:
        return DesignSpace(**kwargs)
    except ValueError as e:
        raise UsageError(str(e)) from None


# --- numbers ----------------------------------------------------------------------------------------


MAXIMISED = ("bit_rpm_min",)  # verification metrics for which larger is better; all others are minimised


def paired(best, other, maximise: bool = False) -> dict:
    """Paired comparison of two equal-length samples over the same starts: mean of
    ``best - other`` with a 95 % Student-t confidence interval (NaN-free pairs only).
    ``improved``: the interval lies wholly on the better side of zero (below, or above for a
    metric to `maximise`); ``relative``: the mean over ``|mean of other|``."""
    import numpy as np
    from scipy import stats

    b, o = np.asarray(best, dtype=float), np.asarray(other, dtype=float)
    m = np.isfinite(b) & np.isfinite(o)
    d = b[m] - o[m]
    n = int(d.size)
    if n < 2:
        return dict(n=n, mean=float(d.mean()) if n else math.nan, ci95=[math.nan, math.nan], stderr=math.nan,
                    relative=math.nan, excludes_zero=False, improved=False, better="higher" if maximise else "lower")
    se = float(d.std(ddof=1) / math.sqrt(n))
    t = float(stats.t.ppf(0.975, n - 1))
    mean = float(d.mean())
    lo, hi = mean - t * se, mean + t * se
    ref = float(o[m].mean())
    return dict(n=n, mean=mean, ci95=[lo, hi], stderr=se, relative=mean / abs(ref) if ref else math.nan,
                excludes_zero=bool(lo > 0 or hi < 0), improved=bool(lo > 0 if maximise else hi < 0),
                better="higher" if maximise else "lower")


def _f(x):
    return float(x)


def _design_dict(design, free) -> dict:
    import numpy as np

    out = {}
    for f in STUDY_FIELDS:
        v = np.asarray(getattr(design, f), dtype=float)
        out[f] = v.tolist() if v.ndim else float(v)
    out["free"] = list(free)
    return out


def machine() -> dict:
    import jax

    try:
        cpus = sorted(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover
        cpus = list(range(os.cpu_count() or 1))
    return dict(host=platform.node(), processor=platform.processor() or platform.machine(),
                cpu_count=os.cpu_count(), affinity=cpus, jax=jax.__version__,
                devices=[str(d) for d in jax.devices()], python=platform.python_version())


def _write(path: Path, text: str):
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text)
    tmp.replace(path)


# --- the run ----------------------------------------------------------------------------------------


def verification_dict(base_dict: dict, modes: tuple[int, int] | None = None) -> dict:
    """The case dict of the independent re-simulation: tolerances / 10, smoothing widths / 2
    and, if given, ``modes = (lateral, torsional)`` modes."""
    d = copy.deepcopy(base_dict)
    if modes is not None:
        d["simulation"]["lateral_modes"], d["simulation"]["torsional_modes"] = modes
    d["simulation"]["rtol"] /= 10
    d["simulation"]["atol"] /= 10
    for k in ("gap", "sliding_speed", "angular_speed"):
        d["smoothing"][k] /= 2
    return d


def run(study: Study, cfg: Config) -> dict:
    import jax
    import jax.numpy as jnp
    import numpy as np
    import optax
    from tqdm.auto import tqdm

    import drilljax
    from drilljax import objectives as objs
    from drilljax.casefile import build, load_case_dict, resolve, to_toml
    from drilljax.design import Design, design_overrides
    from drilljax.ensemble import ensemble_keys
    from drilljax.gradients import objective_fn, spsa
    from drilljax.modal import RPM

    args, s = cfg.args, cfg.settings
    t_start = time.time()
    space = _space(cfg.free, cfg.bounds, cfg.base_dict)
    case = build(cfg.base_dict)
    obj = objs.objective(args.objective, args.point)
    if cfg.values is not None:
        scored = objs.robust(obj, study.robust[0], cfg.values, cfg.reduce)
        label = f"{cfg.reduce} of {obj.name} over {study.robust[0]} in {{{', '.join(f'{v:g}' for v in cfg.values)}}}"
    else:
        scored = obj
        label = obj.name
    f = objective_fn(case, space, scored)
    start_design = Design.of(case)
    z0 = space.to_unconstrained(start_design)
    refs_z = {name: space.to_unconstrained(Design.of(build(d))) for name, d in cfg.reference_dicts.items()}
    train_keys = ensemble_keys(args.seed, s.pairs)
    root = jax.random.PRNGKey(args.seed + 7919)
    progress = not args.no_progress

    steady_vg = None
    if cfg.method in ("steady", "auto"):
        from drilljax.steady import steady_metrics

        col = f"rms_{args.point}"

        def steady_value(z):
            m = steady_metrics(space.apply_unconstrained(case, z))
            return m[col], (m["ok"], m["stable"], m["max_real_eig"])

        steady_vg = jax.jit(jax.value_and_grad(steady_value, has_aux=True))

    def spsa_estimate(z, t, keys):
        e = spsa(f, z, jax.random.fold_in(root, t), sigma=s.sigma, pairs=s.pairs, max_pairs=s.pairs, keys=keys)
        return dict(method="spsa", value=_f(e.value), value_stderr=_f(e.value_stderr), grad=e.grad,
                    stderr=e.stderr, runs=e.runs, pairs=e.pairs, flagged=bool(e.flagged), reason=e.reason)

    def estimate(z, t, keys):
        if steady_vg is None:
            return spsa_estimate(z, t, keys)
        (v, (ok, stable, eig)), g = steady_vg(z)
        flat = np.concatenate([np.ravel(np.asarray(x)) for x in jax.tree.leaves(g)])
        good = bool(ok) and bool(stable) and np.all(np.isfinite(flat)) and math.isfinite(float(v))
        reason = "" if good else ("fixed point not converged" if not bool(ok) else
                                  f"fixed point unstable (max Re eig {float(eig):.3g} 1/s)"
                                  if not bool(stable) else "non-finite steady gradient")
        if good:
            return dict(method="steady", value=_f(v), value_stderr=0.0, grad=g,
                        stderr=jax.tree.map(jnp.zeros_like, g), runs=1, pairs=0, flagged=False, reason="")
        if cfg.method == "auto":
            e = spsa_estimate(z, t, keys)
            e["reason"] = "; ".join(r for r in (f"steady: {reason}, used spsa", e["reason"]) if r)
            return e
        return dict(method="steady", value=_f(v), value_stderr=0.0, grad=g, stderr=jax.tree.map(jnp.zeros_like, g),
                    runs=1, pairs=0, flagged=True, reason=reason)

    # reference values on the training starts (for the plot): spsa with a negligible sigma is the
    # plain mean over those starts, and reuses the compiled batch of the optimisation
    def train_value(z):
        e = spsa(f, z, jax.random.PRNGKey(0), sigma=1e-9, pairs=s.pairs, max_pairs=s.pairs, keys=train_keys)
        return _f(e.value), _f(e.value_stderr), bool(e.flagged)

    lr = optax.cosine_decay_schedule(s.lr, s.steps, alpha=0.1) if s.schedule == "cosine" else s.lr
    opt = optax.adam(lr)
    z = z0
    state = opt.init(z)
    history, designs = [], []
    skipped = 0
    bar = tqdm(range(s.steps + 1), desc=study.name, disable=not progress, file=sys.stderr)
    for t in bar:
        keys = train_keys if not args.resample else ensemble_keys(args.seed + 1 + t, s.pairs)
        t0 = time.time()
        e = estimate(z, t, keys)
        design = space.to_design(z, start_design)
        gflat = np.concatenate([np.ravel(np.asarray(x)) for x in jax.tree.leaves(e["grad"])])
        sflat = np.concatenate([np.ravel(np.asarray(x)) for x in jax.tree.leaves(e["stderr"])])
        gn = float(np.linalg.norm(gflat))
        rec = dict(step=t, method=e["method"], value=e["value"], value_stderr=e["value_stderr"],
                   grad_norm=gn, relative_stderr=float(np.linalg.norm(sflat) / gn) if gn > 0 else math.inf,
                   runs=e["runs"], pairs=e["pairs"], flagged=e["flagged"], reason=e["reason"],
                   seconds=time.time() - t0, design=_design_dict(design, cfg.free), applied=False)
        history.append(rec)
        designs.append(z)
        bar.set_postfix(value=f"{e['value']:.4g}", method=e["method"], flagged=e["flagged"])
        if t == s.steps:
            break
        if e["flagged"] or not np.all(np.isfinite(gflat)):
            skipped += 1  # never step on a gradient that should not be trusted
            continue
        g = e["grad"]
        if "masses" in g:  # softmax is invariant to a common shift: drop that (pure-noise) component
            g = dict(g, masses=g["masses"] - jnp.mean(g["masses"]))
        updates, state = opt.update(g, state, z)
        z = optax.apply_updates(z, updates)
        rec["applied"] = True
    bar.close()
    t_opt = time.time() - t_start

    usable = [i for i, h in enumerate(history) if not h["flagged"] and math.isfinite(h["value"])]
    if not usable:
        raise RuntimeError("every gradient estimate was flagged: " + "; ".join(h["reason"] for h in history))
    # the training estimate of an spsa step is the objective smoothed over +/- sigma; re-evaluate the
    # few best iterates at their centre on the training starts and keep the lowest
    ranked = sorted(usable, key=lambda i: history[i]["value"])[:s.candidates]
    selection = []
    for i in tqdm(ranked, desc="select", disable=not progress or len(ranked) < 2, file=sys.stderr):
        v, se, fl = train_value(designs[i])
        selection.append(dict(step=i, training_estimate=history[i]["value"], centre_value=v, centre_stderr=se,
                              flagged=fl))
    good = [c for c in selection if not c["flagged"] and math.isfinite(c["centre_value"])] or selection
    chosen = min(good, key=lambda c: c["centre_value"])
    i_best = chosen["step"]
    z_best = designs[i_best]
    best_design = space.to_design(z_best, start_design)

    ref_train = {"start": train_value(z0), **{n: train_value(zr) for n, zr in refs_z.items()},
                 "best": (chosen["centre_value"], chosen["centre_stderr"], chosen["flagged"])}

    # --- independent verification ------------------------------------------------------------------
    t1 = time.time()
    vdict = verification_dict(cfg.base_dict, cfg.verify_modes)
    vdict["simulation"]["duration"], vdict["simulation"]["window"] = s.verify_duration, s.verify_window
    vcase = build(vdict)
    vkeys = ensemble_keys(args.seed + 1000003, s.verify_starts)
    point = args.point

    def metrics(c, r):
        m = objs.metric_arrays(c, r)
        out = {"objective": obj(c, r), "ok": r.ok, "steps": m["steps"]}
        for k in (f"amplitude_{point}", f"rms_{point}", "stick_slip", "contact_force_peak"):
            if k in m:
                out[k] = m[k]
        out["bit_speed_range"] = (m["bit_speed_max"] - m["bit_speed_min"]) / c.spin
        out["bit_rpm_min"], out["bit_rpm_max"] = m["bit_speed_min"] / RPM, m["bit_speed_max"] / RPM
        return out

    def verify_one(z, key):
        c = space.apply_unconstrained(vcase, z)
        if cfg.values is None:
            return metrics(c, objs.run(c, key))
        per = jax.vmap(lambda v: metrics(drilljax.replace(c, study.robust[0], v),
                                         objs.run(drilljax.replace(c, study.robust[0], v), key)))(
            jnp.asarray(cfg.values))
        out = {k: v for k, v in per.items()}
        out["per_value_objective"] = per["objective"]
        out["objective"] = jnp.mean(per["objective"]) if cfg.reduce == "mean" else jnp.max(per["objective"])
        out["ok"] = jnp.all(per["ok"])
        for k in list(out):
            if k not in ("objective", "ok", "per_value_objective") and k in per:
                out[k] = {"steps": jnp.max, "bit_rpm_min": jnp.min, "bit_rpm_max": jnp.max}.get(k, jnp.mean)(per[k])
        return out

    vbatch = jax.jit(jax.vmap(verify_one, in_axes=(None, 0)))
    names = ["start", *refs_z, "best"]
    zs = {"start": z0, **refs_z, "best": z_best}
    raw = {}
    for n in tqdm(names, desc="verify", disable=not progress, file=sys.stderr):
        raw[n] = jax.device_get(vbatch(zs[n], vkeys))
    ok_all = np.all([np.asarray(raw[n]["ok"]) for n in names], axis=0)
    keys_metrics = [k for k in raw["best"] if k not in ("ok", "per_value_objective", "steps")]
    verification = dict(seed=args.seed + 1000003, starts=s.verify_starts, ok_starts=int(ok_all.sum()),
                        rtol=vdict["simulation"]["rtol"], atol=vdict["simulation"]["atol"],
                        smoothing={k: vdict["smoothing"][k] for k in ("gap", "sliding_speed", "angular_speed")},
                        duration=vdict["simulation"]["duration"], window=vdict["simulation"]["window"],
                        lateral_modes=cfg.verify_modes[0], torsional_modes=cfg.verify_modes[1],
                        designs={}, paired={})
    for n in names:
        r = raw[n]
        entry = {k: float(np.mean(np.asarray(r[k], dtype=float)[ok_all])) if ok_all.any() else math.nan
                 for k in keys_metrics}
        entry["objective_values"] = np.asarray(r["objective"], dtype=float).tolist()
        entry["failed_starts"] = int((~np.asarray(r["ok"])).sum())
        if "per_value_objective" in r:
            entry["per_value_objective"] = np.mean(np.asarray(r["per_value_objective"])[ok_all], 0).tolist()
        verification["designs"][n] = entry
    for n in names[:-1]:
        verification["paired"][f"best-{n}"] = {
            k: paired(np.where(ok_all, np.asarray(raw["best"][k], dtype=float), np.nan),
                      np.where(ok_all, np.asarray(raw[n][k], dtype=float), np.nan), maximise=k in MAXIMISED)
            for k in keys_metrics}
    t_verify = time.time() - t1

    # --- outputs -----------------------------------------------------------------------------------
    overrides = [*study.overrides, *_fidelity_overrides(cfg.base_dict), *args.overrides, *design_overrides(best_design)]
    best_dict = load_case_dict(args.case, overrides)
    best_dict["name"] = f"{cfg.base_dict['name']}-{study.name}-best"
    best_dict["description"] = (f"optimize/{study.name}.py best design ({label}, step {i_best} of {s.steps}); "
                                f"simulation settings as optimised: {s.lateral_modes}/{s.torsional_modes} modes, "
                                f"{s.duration:g} s with a {s.window:g} s window")
    toml_text = to_toml(best_dict)
    back = Design.of(build(resolve(__import__("tomllib").loads(toml_text))))
    check = np.allclose(np.asarray(back.masses), np.asarray(best_design.masses), rtol=1e-5) and all(
        math.isclose(float(getattr(back, k)), float(getattr(best_design, k)), rel_tol=1e-7)
        for k in STUDY_FIELDS[1:])
    if not check:  # pragma: no cover
        raise RuntimeError("best.toml does not read back as the best design")

    summary = dict(
        study=study.name, title=study.title, requirement=study.requirement,
        command=shlex.join([sys.executable, f"optimize/{study.name}.py", *(cfg_argv(args))]),
        case=args.case, study_overrides=list(study.overrides), user_overrides=list(args.overrides),
        objective=dict(name=obj.name, unit=obj.unit, doc=obj.doc, label=label,
                       robust=None if cfg.values is None else dict(key=study.robust[0], values=list(cfg.values),
                                                                   reduce=cfg.reduce)),
        method=cfg.method, free=list(cfg.free),
        bounds={n: [lo, hi] for n, lo, hi in space.bounds if n in cfg.free},
        total_mass=space.total_mass if "masses" in cfg.free else None,
        mass_floor=space.mass_floor if "masses" in cfg.free else None,
        settings=dict(s.__dict__, seed=args.seed, resample=args.resample, optimiser="optax.adam",
                      pairs_per_step=s.pairs, runs_per_spsa_step=2 * s.pairs * (len(cfg.values) if cfg.values else 1)),
        start=_design_dict(start_design, cfg.free),
        references={n: _design_dict(Design.of(build(d)), cfg.free) for n, d in cfg.reference_dicts.items()},
        best=dict(_design_dict(best_design, cfg.free), step=i_best, training_value=history[i_best]["value"],
                  overrides=design_overrides(best_design)),
        selection=selection,
        dropped_references=cfg.dropped_references,
        training_values_on_training_starts={n: dict(value=v, stderr=se, flagged=fl)
                                            for n, (v, se, fl) in ref_train.items()},
        history=history, skipped_steps=skipped,
        verification=verification,
        show=[_metric(k, point) for k in study.show],
        requirement_met=(all(verification["paired"][f"best-{d}"][_metric(m, point)]["improved"]
                             for d, m in study.must_beat)
                         if all(f"best-{d}" in verification["paired"] for d, _ in study.must_beat) else None),
        requirement_checks=[f"best-{d} {_metric(m, point)}" for d, m in study.must_beat],
        timing=dict(optimisation_s=t_opt, verification_s=t_verify, total_s=time.time() - t_start),
        machine=machine(),
        files=dict(case="best.toml", plot="convergence.png", summary="summary.json"),
        notes=study.notes,
    )
    cfg.out.mkdir(parents=True, exist_ok=True)
    _write(cfg.out / "best.toml", toml_text)
    _write(cfg.out / "summary.json", json.dumps(summary, indent=2, default=_json_default))
    plot(summary, cfg.out / "convergence.png")
    return summary


def _metric(name: str, point: str) -> str:
    return f"amplitude_{point}" if name == "amplitude" else name


def _json_default(x):
    import numpy as np

    if isinstance(x, (np.floating, np.integer, np.bool_)):
        return x.item()
    if hasattr(x, "tolist"):
        return x.tolist()
    raise TypeError(f"not JSON-serialisable: {type(x)}")


def _fidelity_overrides(d: dict) -> list[str]:
    sim = d["simulation"]
    return [f"simulation.{k}={sim[k]!r}" for k in ("duration", "window", "lateral_modes", "torsional_modes")]


def cfg_argv(args) -> list[str]:
    return list(getattr(args, "_argv", []))


def _scaled(metric: str, unit: str | None = None):
    """(factor, unit) for displaying a verification metric."""
    if metric.startswith(("amplitude_", "rms_")) or unit == "m":
        return 1e3, "mm"
    if metric.startswith("bit_rpm"):
        return 1.0, "rpm"
    if metric == "contact_force_peak" or unit == "N":
        return 1.0, "N"
    return 1.0, ""


def plot(summary: dict, path: Path):
    """Convergence plot: the training objective per step (with the reference designs on the
    training starts), the free design fields, and the verification's paired differences."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    h = summary["history"]
    steps = np.array([r["step"] for r in h])
    val = np.array([r["value"] for r in h])
    se = np.array([r["value_stderr"] for r in h])
    flagged = np.array([r["flagged"] for r in h])
    steady = np.array([r["method"] == "steady" for r in h])
    free = summary["free"]
    scalars = [f for f in free if f != "masses"]
    n = 2 + ("masses" in free) + len(scalars)
    fig, axes = plt.subplots(n, 1, figsize=(7.5, 2.7 * n), constrained_layout=True)
    ax = axes[0]
    scale, u = _scaled("objective", summary["objective"]["unit"])
    ax.errorbar(steps, scale * val, yerr=scale * 1.96 * se, marker="o", ms=3, capsize=2,
                label="training estimate (95 %)")
    if steady.any():
        ax.plot(steps[steady], scale * val[steady], "s", mfc="none", label="steady-state gradient")
    if flagged.any():
        ax.plot(steps[flagged], scale * val[flagged], "rx", label="flagged (not applied)")
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"][1:]
    for (name, r), c in zip(summary["training_values_on_training_starts"].items(), colors, strict=False):
        ax.axhline(scale * r["value"], ls="--", lw=1, color=c, label=f"{name}: {scale * r['value']:.4g} {u}".strip())
    b = summary["best"]["step"]
    ax.plot([steps[b]], [scale * val[b]], "k*", ms=10, label=f"best (step {b})")
    ax.set_xlabel("step")
    ax.set_ylabel(f"{summary['objective']['name']} ({u or '-'})")
    ax.set_title(f"{summary['title']}\n{summary['objective']['label']}; "
                 f"{summary['settings']['pairs']} pairs per step, training starts", fontsize=9)
    ax.legend(fontsize=7)
    k = 1
    if "masses" in free:
        m = np.array([r["design"]["masses"] for r in h])
        for i in range(m.shape[1]):
            axes[k].plot(steps, m[:, i], label=str(i + 1))
        axes[k].set_ylabel("impactor mass (kg)")
        axes[k].set_xlabel("step")
        axes[k].set_title(f"masses (total {summary['total_mass']:g} kg), impactor 1 at the top", fontsize=9)
        axes[k].legend(fontsize=6, ncol=m.shape[1], loc="upper left")
        k += 1
    units = {"clearance": ("mm", 1e3), "damper_inertia": ("kg m^2", 1.0), "damper_friction": ("-", 1.0),
             "damper_damping": ("N m s/rad", 1.0)}
    for f in scalars:
        uu, sc = units[f]
        axes[k].plot(steps, sc * np.array([r["design"][f] for r in h]), marker=".")
        axes[k].set_ylabel(f"{f} ({uu})")
        axes[k].set_xlabel("step")
        k += 1
    ax = axes[k]
    v = summary["verification"]
    labels, means, los, his = [], [], [], []
    for name, d in v["paired"].items():
        other = name.split("-", 1)[1]
        for metric in summary["show"]:
            st = d[metric]
            ref = v["designs"][other][metric]
            labels.append(f"vs {other}\n{metric}")
            f = 100 / abs(ref) if ref else np.nan
            means.append(f * st["mean"])
            los.append(f * st["ci95"][0])
            his.append(f * st["ci95"][1])
    x = np.arange(len(labels))
    means, los, his = np.array(means), np.array(los), np.array(his)
    ax.errorbar(x, means, yerr=[np.abs(means - los), np.abs(his - means)], fmt="o", capsize=4)
    ax.axhline(0, color="k", lw=0.8)
    ax.set_xticks(x, labels, fontsize=7, rotation=25, ha="right")
    ax.set_ylabel("best - other (% of |other|)")
    ax.set_title(f"independent re-simulation: {v['ok_starts']} fresh starts, {v['duration']:g} s, {v['lateral_modes']}/"
                 f"{v['torsional_modes']} modes, rtol {v['rtol']:.0e}, smoothing / 2; paired mean, 95 % CI",
                 fontsize=8)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def report(summary: dict) -> str:
    """A few lines for the terminal."""
    v = summary["verification"]
    unit = summary["objective"]["unit"]
    lines = [f"{summary['study']}: {summary['objective']['label']}; best design at step "
             f"{summary['best']['step']} of {summary['settings']['steps']}",
             f"verification ({v['ok_starts']} of {v['starts']} fresh starts, {v['lateral_modes']}/"
             f"{v['torsional_modes']} modes, rtol {v['rtol']:.0e}, smoothing / 2):"]
    for name, d in v["designs"].items():
        parts = []
        for k in summary["show"]:
            sc, u = _scaled(k, unit if k == "objective" else None)
            parts.append(f"{k} {sc * d[k]:.4g}{' ' + u if u else ''}")
        lines.append(f"  {name:>14s}: " + ", ".join(parts))
    for name, d in v["paired"].items():
        for k in summary["show"]:
            st = d[k]
            sc, u = _scaled(k, unit if k == "objective" else None)
            lines.append(f"  {name} {k}: {sc * st['mean']:+.4g}{' ' + u if u else ''} "
                         f"[{sc * st['ci95'][0]:+.4g}, {sc * st['ci95'][1]:+.4g}] "
                         f"({100 * st['relative']:+.1f} %), n = {st['n']}"
                         + (", improvement confirmed" if st["improved"] else ""))
    for name, why in summary.get("dropped_references", {}).items():
        lines.append(f"  reference {name} not compared: {why}")
    met = summary["requirement_met"]
    lines.append(f"requirement ({summary['requirement']}): "
                 f"{'not checked (a reference was dropped)' if met is None else 'met' if met else 'NOT met'} "
                 f"({', '.join(summary['requirement_checks'])})")
    return "\n".join(lines)


def main(study: Study, argv=None) -> int:
    """Run a study from the command line; returns the exit code (2: bad input, nothing written)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    prog = f"optimize/{study.name}.py"
    try:
        from drilljax import _config  # noqa: F401  (float64)

        cfg = configure(study, argv)
    except UsageError as e:
        print(f"{prog}: error: {e}", file=sys.stderr)
        return 2
    cfg.args._argv = argv
    summary = run(study, cfg)
    print(report(summary))
    print(f"wrote {cfg.out / 'best.toml'}, {cfg.out / 'convergence.png'}, {cfg.out / 'summary.json'}")
    return 0
