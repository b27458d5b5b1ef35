"""`drilljax reproduce`: the paper's simulations, its figures and a paper-versus-drilljax table.

Runs are simulated one after the other through one compiled function, which
XLA compiles once per case structure (static switches and counts) and reuses.
They are not `vmap`ped: adaptive steps differ widely between runs (a stuck bit,
a locked damper), and a batch advances at the pace of its slowest member. The
ensembles (one design axis from many random impactor starts, whose runs take
similar steps) are batched through `drilljax.design.sweep.sweep`.

A trend over an ensemble is judged on the per-start difference the paper says is
positive, by a two-sided Student t interval of `CONFIDENCE` on its mean: the trend
*holds* if the interval lies above zero, *fails* if it lies below, and is *not
resolved* if it contains zero. Each claim is judged on its own (no correction for
judging several), and the few, short starts of ``--quick`` rarely resolve one.
"""

from __future__ import annotations

import json
import shlex
import sys
from pathlib import Path

import jax
import numpy as np
from scipy.stats import t as student_t
from tqdm import tqdm

import drilljax as dj
from drilljax.studies.paper.claims import CLAIMS, RESOLUTION
from drilljax.studies.paper.figures import figures
from drilljax.studies.paper.runs import (
    ENSEMBLE_SEED,
    ENSEMBLES,
    MODAL_RUNS,
    RUNS,
    STEADY_RUNS,
    Ensemble,
    ModalRun,
    Run,
    SteadyRun,
)

QUICK_DURATION = 3.0
QUICK_NOTE = (f"`--quick`: every run lasts {QUICK_DURATION:g} s and every ensemble has 2-4 starts, so this table "
              "checks that the pipeline works, not the physics: runs the paper shows settled after 10-100 s (the ROB "
              "whirl, the 1.2 km string, its spin-up) are read before they settle. The verdicts below are judged "
              "as a full run's are, on these short runs; the ones that count come from `drilljax reproduce` "
              "without `--quick`.")
CONFIDENCE = 0.95


def _duration(run: Run | Ensemble, quick: bool) -> float:
    return QUICK_DURATION if quick else run.duration


def run_overrides(run: Run | Ensemble, quick: bool) -> tuple[str, ...]:
    """The run's overrides plus its duration and window (``--quick``: 3 s)."""
    d = dj.load_case_dict(run.case, run.overrides)
    duration = _duration(run, quick)
    window = min(d["simulation"]["window"], duration * 2 / 5)
    return (*run.overrides, f"simulation.duration={float(duration)!r}", f"simulation.window={float(window)!r}")


def _case(run: Run | Ensemble, quick: bool):
    return dj.build_case(dj.load_case_dict(run.case, run_overrides(run, quick)))


def command(run: Run | Ensemble | SteadyRun | ModalRun, quick: bool = False) -> str:
    """The command line that reruns one run (`drilljax simulate`, from the same random start
    where the run has one), one ensemble (`drilljax sweep`), one steady run (`drilljax sweep
    --method steady` at the case's own clearance) or one modal run (`drilljax modes`) of
    `reproduce` on its own."""
    if isinstance(run, ModalRun):
        rpm = [] if run.rpm is None else [f"--rpm={float(run.rpm)!r}"]
        return shlex.join(["drilljax", "modes", run.case, *(f"--set={o}" for o in run.overrides), *rpm, "--json"])
    if isinstance(run, SteadyRun):
        clearance = dj.load_case_dict(run.case, run.overrides)["impactors"]["clearance"]
        argv = ["sweep", run.case, *(f"--set={o}" for o in run.overrides),
                f"--grid=impactors.clearance={float(clearance)!r}", "--method=steady", f"--out={run.key}.nc"]
        return shlex.join(["drilljax", *argv])
    sets = [f"--set={o}" for o in run_overrides(run, quick)
            if not (isinstance(run, Ensemble) and o.split("=", 1)[0].strip() == run.axis)]  # the grid sets it
    if isinstance(run, Ensemble):
        values = ",".join(repr(float(v)) for v in run.values)
        argv = ["sweep", run.case, *sets, f"--grid={run.axis}={values}", f"--ensemble={n_members(run, quick)}",
                f"--seed={ENSEMBLE_SEED}", f"--out={run.key}.nc"]
    else:
        start = [] if run.ensemble is None else ["--random-start=0", f"--seed={ENSEMBLE_SEED}"]
        argv = ["simulate", run.case, *sets, *start, f"--out={run.key}"]
    return shlex.join(["drilljax", *argv])


def commands_markdown(runs, ensembles, quick: bool, steady_runs=(), modal_runs=()) -> str:
    lines = ["## Rerun one", "", "Each run and ensemble above on its own (`--out` writes its results file):", ""]
    lines += [f"- `{r.key}` ({r.label}): `{command(r, quick)}`"
              for r in (*runs, *ensembles, *steady_runs, *modal_runs)]
    return "\n".join(lines) + "\n"


def n_members(ensemble: Ensemble, quick: bool) -> int:
    return ensemble.quick_members if quick else ensemble.members


def first_start_key(ensemble: Ensemble, quick: bool):
    """The PRNG key of the first random start of `ensemble` (the start of a `Run` that names it):
    `start_key` 0 of `ENSEMBLE_SEED`, so ``drilljax simulate --random-start 0`` reruns it."""
    return dj.ensemble_keys(ENSEMBLE_SEED, n_members(ensemble, quick))[0]


def simulated_seconds(runs, ensembles, quick: bool) -> float:
    """The simulated time of every run and ensemble member (s): what `reproduce`'s bar counts."""
    return (sum(_duration(r, quick) for r in runs)
            + sum(_duration(e, quick) * n_members(e, quick) * len(e.values) for e in ensembles))


def plan_line(runs, ensembles, steady_runs, modal_runs, quick: bool) -> str:
    """What `reproduce` will do, in one line: how many runs of each kind and how much time they simulate."""
    members = sum(n_members(e, quick) * len(e.values) for e in ensembles)
    return (f"reproduce: {len(modal_runs)} linear models, {len(runs)} runs, {len(ensembles)} ensembles of "
            f"{members} runs in all, {len(steady_runs)} fixed points; "
            f"{simulated_seconds(runs, ensembles, quick):g} s to simulate" + (" (--quick)" if quick else ""))


def _bar(total: float, progress: bool):
    return tqdm(total=total, disable=not progress, unit="s", unit_scale=False, desc="reproduce", file=sys.stderr,
                bar_format="{desc}: {percentage:3.0f}%|{bar}| {n:.0f}/{total:.0f} s simulated "
                           "[{elapsed}<{remaining}] {postfix}")


def run_all(runs=RUNS, quick: bool = False, bar=None, ensembles=ENSEMBLES) -> dict:
    """Simulate every run (a run that names an ensemble from that ensemble's first start),
    advancing `bar` (a tqdm bar counting simulated seconds, or None); returns ``{key: (case, result)}``."""
    by_key = {e.key: e for e in ensembles}
    run = jax.jit(dj.simulate)
    out = {}
    for r in runs:
        if bar is not None:
            bar.set_postfix_str(r.key)
        case = _case(r, quick)
        key = None if r.ensemble is None else first_start_key(by_key[r.ensemble], quick)
        out[r.key] = (case, dj.check(run(case, y0=dj.case_start(case, key))))
        if bar is not None:
            bar.update(_duration(r, quick))
    return out


def ensemble_summary(ds) -> dict:
    """JSON-ready summary of an ensemble dataset: the axis values, the members' metrics
    per value (amplitudes and RMS in mm, bit speed min / max / mean in rpm as ``bit_rpm_*``,
    impact rate in 1/s, contact fraction, impact speed in m/s, and the stick-slip flag of
    `drilljax.simulation.metrics.stick_slip_flag` as ``stick_slip``, True for a failed member), their means and
    standard errors (not of the flag)."""
    axis = next(k for k in ds.coords if k != "ensemble")
    lengths = [v for v in ds.data_vars if v.startswith(("amplitude_", "rms_")) and not v.endswith(("_mean", "_stderr"))]
    # summary name -> (dataset variable, scale): m -> mm, rad/s -> rpm
    fields = {n: (n, 1e3) for n in lengths} | {n: (n, 1.0) for n in ("impact_rate", "contact_fraction", "impact_speed")}
    fields |= {f"bit_rpm_{s}": (f"bit_speed_{s}", 60.0 / (2.0 * np.pi)) for s in ("min", "max", "mean")}

    def listed(suffix):
        return {n: (np.asarray(ds[v + suffix].values, dtype=float) * scale).tolist()
                for n, (v, scale) in fields.items()}

    members, mean, stderr = listed(""), listed("_mean"), listed("_stderr")
    if "stick_slip_flag" in ds:  # a failed member (NaN) counts as stick-slip: nothing shows it is free of it
        flag = np.asarray(ds["stick_slip_flag"].values, dtype=float)
        members["stick_slip"] = (np.isnan(flag) | (flag > 0.5)).tolist()
    return dict(axis=axis, values=np.asarray(ds[axis].values, dtype=float).tolist(),
                starts=int(ds.sizes["ensemble"]), n_ok=np.asarray(ds["n_ok"].values).tolist(),
                members=members, mean=mean, stderr=stderr)


def run_ensembles(ensembles=ENSEMBLES, quick: bool = False, bar=None) -> dict:
    """Run every ensemble with `drilljax.sweep`, advancing `bar` chunk by chunk; returns
    ``{key: ensemble_summary}``."""
    out = {}
    for e in ensembles:
        members = n_members(e, quick)
        work = _duration(e, quick) * members * len(e.values)
        if bar is not None:
            bar.set_postfix_str(f"{e.key} ({members} starts x {len(e.values)} values)")
        step = (lambda i, n, w=work: bar.update(w / n)) if bar is not None else None
        ds = dj.sweep(_case(e, quick), {e.axis: list(e.values)}, ensemble=members, seed=ENSEMBLE_SEED,
                      on_chunk=step)
        out[e.key] = ensemble_summary(ds)
    return out


def steady_summary(m: dict) -> dict:
    """JSON-ready summary of a fixed point (`drilljax.analysis.steady.steady_metrics`): amplitudes (mm)
    at the named points, whether Newton converged and whether the fixed point is stable."""
    points = [p for p in ("B", "C", "D") if f"amplitude_{p}" in m]
    return dict(amplitude_mm={p: 1e3 * float(m[f"amplitude_{p}"]) for p in points},
                ok=bool(m["ok"]), stable=bool(m["stable"]), max_real_eig=float(m["max_real_eig"]),
                contact_fraction=float(m["contact_fraction"]))


def run_steady(steady_runs=STEADY_RUNS, bar=None) -> dict:
    """The fixed point of every steady run; returns ``{key: steady_summary}``."""
    f = jax.jit(dj.steady_metrics)
    out = {}
    for r in steady_runs:
        if bar is not None:
            bar.set_postfix_str(f"{r.key} (fixed point)")
        out[r.key] = steady_summary(f(dj.build_case(dj.load_case_dict(r.case, r.overrides))))
    return out


def modal_summary(case, rpm=None) -> dict:
    """JSON-ready summary of a case's linear model (`drilljax.modal_analysis`): the forward and
    torsional critical speeds in 0-300 rpm, for each forward one the distance (m) below the
    collar's top A of the largest peak of its lateral shape strictly inside the collar (NaN if
    none), and the least stable root at `rpm` as ``[real, imaginary]`` (1/s, rad/s)."""
    m = dj.modal_analysis(case, rpm, shapes=True)
    top, bottom = case.node("A"), case.node("B")
    forward, peaks = [], []
    for e in m["critical_speeds"]:
        if e["kind"] != "lateral" or e["whirl"] != "forward":
            continue
        depth, amp = np.asarray(e["shape"]["depth_m"]), np.abs(np.asarray(e["shape"]["lateral"]))
        inner = [i for i in range(top + 1, bottom) if amp[i] >= amp[i - 1] and amp[i] >= amp[i + 1]]
        forward.append(e["rpm"])
        peaks.append(float(depth[max(inner, key=lambda i: amp[i])] - depth[top]) if inner else float("nan"))
    return dict(forward_rpm=forward, forward_collar_peak_m=peaks,
                torsional_rpm=[e["rpm"] for e in m["critical_speeds"] if e["kind"] == "torsional"],
                least_stable=list(m["least_stable"]["eigenvalue"]), rpm=m["rpm"])


def run_modal(modal_runs=MODAL_RUNS, bar=None) -> dict:
    """The linear model of every modal run; returns ``{key: modal_summary}``."""
    out = {}
    for r in modal_runs:
        if bar is not None:
            bar.set_postfix_str(f"{r.key} (modes)")
        out[r.key] = modal_summary(dj.build_case(dj.load_case_dict(r.case, r.overrides)), r.rpm)
    return out


def verdict(mean: float, stderr: float, starts: int) -> str:
    """``"holds"``, ``"fails"`` or ``"unresolved"`` for a difference the paper says is positive:
    where the `CONFIDENCE` t interval ``mean +- t(starts - 1) stderr`` lies."""
    if starts < 2 or not (np.isfinite(mean) and np.isfinite(stderr)):
        return "unresolved"
    half = student_t.ppf(0.5 + CONFIDENCE / 2, starts - 1) * stderr
    if mean - half > 0:
        return "holds"
    return "fails" if mean + half < 0 else "unresolved"


def exceeds_verdict(rel: float) -> str:
    """``"holds"``, ``"fails"`` or ``"tie"`` for ``a / b - 1`` where the paper says ``a > b``:
    apart by less than `RESOLUTION` the two runs are a tie; ``"no value"`` if `rel` is not finite."""
    if not np.isfinite(rel):
        return "no value"
    return "holds" if rel > RESOLUTION else "fails" if rel < -RESOLUTION else "tie"


def json_ready(x):
    """`x` (nested dicts, lists, numbers) with every non-finite float replaced by None (JSON null)."""
    if isinstance(x, dict):
        return {k: json_ready(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [json_ready(v) for v in x]
    if isinstance(x, float) and not np.isfinite(x):
        return None
    return x


def _sig(x: float, digits: int = 4):
    """`x` to `digits` significant figures; None (JSON null) if not finite."""
    return float(f"{x:.{digits}g}") if np.isfinite(x) else None


class _MissingRun(KeyError):
    """A claim's run, ensemble, steady or modal run is not among the summaries: its row is left out."""


class _Summaries(dict):
    def __missing__(self, key):
        raise _MissingRun(key)


def comparison_row(c, value) -> dict:
    """The comparison table's row of claim `c` (`drilljax.studies.paper.claims.Claim`) given what its
    ``measure`` returned (see `Claim.kind`)."""
    if c.kind == "trend":  # None: the runs give no value (e.g. every start of an ensemble failed)
        row = dict(claim=c.text, paper=c.paper, drilljax=None if value is None else "yes" if value else "no",
                   agrees=bool(value))
    elif c.kind == "exceeds":
        a, b = (np.nan if x is None else float(x) for x in value)
        with np.errstate(divide="ignore", invalid="ignore"):
            rel = float(np.float64(a) / np.float64(b) - 1.0)
        v = exceeds_verdict(rel)
        row = dict(claim=c.text, paper=c.paper, drilljax=_sig(a, 5), versus=_sig(b, 5), unit=c.unit,
                   deviation=_sig(rel), verdict=v, agrees=v == "holds")
    elif c.kind == "paired":
        mean, se, n = value
        v = verdict(mean, se, n)
        row = dict(claim=c.text, paper=c.paper, difference=_sig(mean), stderr=_sig(se),
                   starts=n, unit=c.unit, verdict=v, agrees=v == "holds")
    else:
        extra = {}
        if c.kind == "mean":
            value, se, n = value
            extra = dict(stderr=_sig(se), starts=n)
        if np.isfinite(value):
            rel = float(value) / float(c.paper) - 1.0
            row = dict(claim=c.text, paper=c.paper, drilljax=round(float(value), 3), unit=c.unit,
                       deviation=round(rel, 3), within_25_percent=bool(abs(rel) <= 0.25), **extra)
        else:  # e.g. an ensemble none of whose starts succeeded
            row = dict(claim=c.text, paper=c.paper, drilljax=None, unit=c.unit, deviation=None,
                       within_25_percent=False, **extra)
    row["kind"] = c.kind  # the claim's kind (`claims.Claim`), which says what the row's fields mean
    return row


def compare(summaries: dict) -> list[dict]:
    """The comparison table's rows for the claims whose runs are in `summaries`. A claim whose run is
    missing is left out (a partial reproduce); one whose run is there but lacks the metric it reads
    raises the KeyError, so that a renamed metric cannot silently drop a row."""
    rows = []
    summaries = _Summaries(summaries)
    for c in CLAIMS:
        try:
            value = c.measure(summaries)
        except _MissingRun:
            continue
        rows.append(comparison_row(c, value))
    return rows


def _three_figures(x: float) -> str:
    """`x` to 3 significant figures, trailing zeros kept below 100 (5.00, 18.0, 119, 5.17e+03)."""
    s = f"{x:.3g}"
    return f"{x:#.3g}".rstrip(".") if abs(x) < 100 and "e" not in s else s


def _with_unit(value, unit: str) -> str:
    return f"{value} {unit}" if unit else f"{value}"


def markdown_table(rows: list[dict]) -> str:
    lines = ["| claim | paper | drilljax | agreement |", "|---|---|---|---|"]
    words = {"holds": "trend holds", "fails": "trend FAILS", "no value": "no value",
             "unresolved": f"not resolved (the {100 * CONFIDENCE:g} % interval contains 0)",
             "tie": f"not resolved (a tie: apart by less than {100 * RESOLUTION:g} %)"}
    for r in rows:
        if "versus" in r:
            versus = _with_unit(format(r["versus"], ".5g"), r["unit"]) if r["deviation"] is not None else ""
            value = (f"{r['drilljax']:.5g} against {versus} "
                     f"({100 * r['deviation']:+.2f} %)"
                     if r["deviation"] is not None else "no value")
            lines.append(f"| {r['claim']} | {r['paper']} | {value} | {words[r['verdict']]} |")
        elif "verdict" in r:
            unit = f" {r['unit']}" if r["unit"] else ""
            value = (f"{r['difference']:+.3g} ± {r['stderr']:.2g}{unit} ({r['starts']} starts)"
                     if r["stderr"] is not None else f"({r['starts']} starts)")
            lines.append(f"| {r['claim']} | {r['paper']} | {value} | {words[r['verdict']]} |")
        elif "agrees" in r:
            agree = words["holds" if r["agrees"] else "fails" if r["drilljax"] else "no value"]
            lines.append(f"| {r['claim']} | {r['paper']} | {r['drilljax'] or 'no value'} | {agree} |")
        elif r["drilljax"] is None:
            n = f" ({r['starts']} starts)" if "starts" in r else ""
            lines.append(f"| {r['claim']} | {_with_unit(r['paper'], r['unit'])} | no value{n} | not finite |")
        else:
            pct = 100 * r["deviation"]
            dev = (f"{pct:+.1f} %" if abs(pct) < 1 else f"{pct:+.0f} %") + ("" if r["within_25_percent"]
                                                                         else " (outside 25 %)")
            se = f" ± {r['stderr']:.2g}" if r.get("stderr") is not None else ""
            n = f" ({r['starts']} starts)" if "starts" in r else ""
            value = _with_unit(f"{_three_figures(r['drilljax'])}{se}", r["unit"]) + n
            lines.append(f"| {r['claim']} | {_with_unit(r['paper'], r['unit'])} | {value} | {dev} |")
    return "\n".join(lines) + "\n"


def reproduce(out: str | Path, quick: bool = False, progress: bool = True, runs=RUNS,
              ensembles=ENSEMBLES, steady_runs=STEADY_RUNS, modal_runs=MODAL_RUNS) -> list[dict]:
    """Run the paper's cases, ensembles, fixed points and linear models, write figures,
    ``summaries.json`` (with the command that reruns each on its own), ``comparison.md`` and
    ``comparison.json`` to `out`, and return the comparison table's rows. `progress`: say at
    start what will run and show one bar on stderr over the simulated time of all runs."""
    out = Path(out)
    items = (*runs, *ensembles, *steady_runs, *modal_runs)
    keys = [item.key for item in items]
    clash = {k for k in keys if keys.count(k) > 1}
    if clash:
        raise ValueError(f"run, ensemble, steady-run and modal-run keys must differ: {sorted(clash)}")
    if progress:
        print(plan_line(runs, ensembles, steady_runs, modal_runs, quick), file=sys.stderr)
    with _bar(simulated_seconds(runs, ensembles, quick), progress) as bar:
        summaries = run_modal(modal_runs, bar)
        results = run_all(runs, quick, bar, ensembles)
        summaries.update({k: dj.summary(c, r) for k, (c, r) in results.items()})
        summaries.update(run_ensembles(ensembles, quick, bar))
        summaries.update(run_steady(steady_runs, bar))
    for item in items:
        summaries[item.key]["command"] = command(item, quick)
    rows = compare(summaries)
    _, skipped = figures(results, out, QUICK_DURATION if quick else None)
    dj.write_atomic(out / "summaries.json",
                 lambda p: Path(p).write_text(json.dumps(json_ready(summaries), indent=2, allow_nan=False)))
    dj.write_atomic(out / "comparison.json", lambda p: Path(p).write_text(json.dumps(rows, indent=2)))
    md = markdown_table(rows) + "\n" + commands_markdown(runs, ensembles, quick, steady_runs, modal_runs)
    if quick:
        md = QUICK_NOTE + "\n\n" + md
    if skipped:
        md += ("\nFigures left out: their runs must last longer than these to show what the paper's "
               "figures show: " + "; ".join(f"`{g.stem}` ({g.settles:g} s)" for g in skipped) + ".\n")
    dj.write_atomic(out / "comparison.md", lambda p: Path(p).write_text(md))
    return rows
