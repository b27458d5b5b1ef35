"""Running cases for the claims tier: a case under a `Variant`, its start, and the summary of a run
with the few extra readings the documents quote (the whirl and the bit over earlier windows)."""

from __future__ import annotations

import equinox as eqx
import numpy as np

from drilljax.io.casefile import load_case_dict
from drilljax.model.build import build
from drilljax.simulation.audit import dissipation_audit
from drilljax.simulation.dynamics import build_vector_field
from drilljax.simulation.metrics import RPM, point_rows, radius, summary
from drilljax.simulation.simulate import check, simulate
from drilljax.simulation.starts import case_start, initial_state, start_key
from drilljax.studies.tier.record import BASE, Variant

# Ends (s) of the 2 s windows over which `run_summary` also reads the whirl and the bit, where
# the run is that long: the settling of the ROB whirl and the decay of the 1.2 km string's swing.
WINDOW_ENDS = (2.0, 4.0, 6.0, 10.0, 20.0, 22.0, 30.0, 40.0, 42.0, 60.0, 72.0, 74.0, 100.0)
WINDOW = 2.0


def case_of(source: str, overrides=(), variant: Variant = BASE):
    """The `Case` of `source` with `overrides`, under `variant`."""
    return build(variant.apply(load_case_dict(source, tuple(overrides))))


def nudged(y, nudge: float):
    """`y` with every impactor moved `nudge` m along y (or, without impactors, the first lateral
    modal coordinate moved by `nudge`): a perturbation of round-off size."""
    if nudge == 0.0:
        return y
    if y.imp_pos.shape[0]:
        return eqx.tree_at(lambda s: s.imp_pos, y, y.imp_pos.at[:, 0].add(nudge))
    return eqx.tree_at(lambda s: s.q, y, y.q.at[0].add(nudge))


def start_of(case, variant: Variant, random_start: int | None = None, seed: int = 0):
    """The initial state of a run of `case`: the case's own start, or random start `random_start`
    of `seed` (`drilljax.simulation.starts.start_key`), nudged by the variant."""
    if random_start is None:
        y0 = initial_state(build_vector_field(case), case.simulation.start)
    else:
        y0 = case_start(case, start_key(seed, random_start))
    return nudged(y0, variant.nudge)


def windows(case, result) -> dict:
    """The whirl amplitude (mm) at the named points and the bit speed range (rpm) over the 2 s
    windows ending at each of `WINDOW_ENDS` that lie within the run, keyed by the end time (``"10"``)."""
    t = np.asarray(result.ts)
    rows = point_rows(case, result)
    r = {p: np.asarray(radius(result, row)) for p, row in rows.items()}
    bit = np.asarray(result.outputs["bit_speed"]) / RPM
    out = {}
    for end in WINDOW_ENDS:
        if end > t[-1] + 1e-9 or end - WINDOW < t[0] - 1e-9:  # the window must lie within the run
            continue
        m = (t >= end - WINDOW - 1e-9) & (t <= end + 1e-9)
        out[f"{end:g}"] = dict(amplitude_mm={p: 1e3 * float(x[m].max()) for p, x in r.items()},
                               bit_rpm=dict(min=float(bit[m].min()), max=float(bit[m].max())))
    return out


def run_summary(case, y0=None, duration: float | None = None, *, t0: float = 0.0, with_result: bool = False):
    """`drilljax.summary` of a checked run of `case` from `y0` at `t0`, with its `windows` (and,
    with `with_result`, ``(summary, result)``)."""
    result = check(simulate(case, duration, y0=y0, t0=t0))
    s = summary(case, result) | dict(windows=windows(case, result))
    return (s, result) if with_result else s


def to_host(tree):
    """A nested dict of JAX or NumPy numbers as Python floats, ints and bools."""
    if isinstance(tree, dict):
        return {k: to_host(v) for k, v in tree.items()}
    if isinstance(tree, (list, tuple)):
        return [to_host(v) for v in tree]
    a = np.asarray(tree)
    if a.shape:
        return a.tolist()
    if a.dtype == bool:
        return bool(a)
    return int(a) if np.issubdtype(a.dtype, np.integer) else float(a)


def audit(case, duration: float, result) -> dict:
    """`drilljax.dissipation_audit` of `duration` s more after `result`, the clock carried on:
    the mean powers (W) and the change of mechanical energy (J) as host floats."""
    a = dissipation_audit(case, duration, y0=result.final, t0=result.ts[-1])
    return {k: float(a[k]) for k in ("mud", "contact", "damper", "total", "energy_change")}
