"""The independent re-simulation of an optimised design: fresh random starts, tolerances
divided by 10 and smoothing widths halved; every design runs from the *same* starts, and the
paired differences (best minus other) are reported with a 95 % Student-t confidence interval."""

from __future__ import annotations

import copy
import math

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


def verify(study, cfg, space, obj, zs: dict) -> dict:
    """Re-simulate the designs ``zs`` (name -> unconstrained point; ``"best"`` last) on fresh
    starts at the verification fidelity; per-design mean metrics and paired comparisons of
    ``best`` against every other design."""
    import sys

    import jax
    import jax.numpy as jnp
    import numpy as np
    from tqdm.auto import tqdm

    import drilljax
    from drilljax.design import objectives as objs
    from drilljax.model.build import build
    from drilljax.model.modal import RPM
    from drilljax.simulation.starts import ensemble_keys

    args, s = cfg.args, cfg.settings
    progress = not args.no_progress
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
    names = list(zs)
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
    return verification
