"""Sweep grids: axes of case values (``KEY=LO:HI:N`` or ``KEY=V1,V2,...``), checked against the case schema and
at every corner of the grid box before anything runs. Every problem is a `SweepError`
whose message is one line naming the key."""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import jax
import jax.numpy as jnp
import numpy as np

from .case import Case, get


class SweepError(ValueError):
    """Bad sweep input or a checkpoint that does not match; the message is one line."""


@dataclass(frozen=True)
class Axis:
    """One grid axis: a case key and its values (SI)."""

    key: str
    values: tuple[float, ...]
    unit: str = ""

    @classmethod
    def range(cls, key: str, lo: float, hi: float, n: int) -> Axis:
        """``n`` values from `lo` to `hi` (``n = 1``: `lo`)."""
        return cls(key, tuple(float(v) for v in (np.linspace(lo, hi, n) if n > 1 else [lo])))

    @property
    def size(self) -> int:
        return len(self.values)


def _number(key: str, name: str, p: str) -> float:
    try:
        v = float(p)
    except ValueError:
        raise SweepError(f"--grid {key}: {name} {p.strip()!r} is not a number") from None
    if not math.isfinite(v):
        raise SweepError(f"--grid {key}: {name} must be finite, got {p.strip()}")
    return v


def parse_grid(text: str) -> Axis:
    """Parse ``KEY=LO:HI:N`` (LO < HI, N >= 1; N = 1 means LO) or ``KEY=V1,V2,...`` (those
    values, in that order, each once)."""
    form = "must read KEY=LO:HI:N or KEY=V1,V2,..."
    if "=" not in text:
        raise SweepError(f"--grid {text}: {form}")
    key, spec = (s.strip() for s in text.split("=", 1))
    if key and ":" not in spec:
        values = [_number(key, "value", p) for p in spec.split(",")]
        if len(set(values)) != len(values):
            raise SweepError(f"--grid {key}: values must differ, got {spec}")
        return Axis(key, tuple(values))
    parts = spec.split(":")
    if not key or len(parts) != 3:
        raise SweepError(f"--grid {text}: {form}")
    lo, hi = (_number(key, name, p) for name, p in zip(("LO", "HI"), parts[:2], strict=True))
    try:
        n = int(parts[2])
    except ValueError:
        raise SweepError(f"--grid {key}: N must be an integer, got {parts[2].strip()!r}") from None
    if n < 1:
        raise SweepError(f"--grid {key}: N must be at least 1, got {n}")
    if not lo < hi:
        raise SweepError(f"--grid {key}: LO must be smaller than HI, got {lo:g} >= {hi:g}")
    return Axis.range(key, lo, hi, n)


def _as_axes(grid) -> list[Axis]:
    if isinstance(grid, Mapping):
        axes = [Axis(k, tuple(float(v) for v in np.atleast_1d(np.asarray(vals, dtype=float))))
                for k, vals in grid.items()]
    else:
        axes = [parse_grid(a) if isinstance(a, str) else a for a in grid]
    if not axes:
        raise SweepError("--grid: give at least one axis KEY=LO:HI:N or KEY=V1,V2,...")
    seen = set()
    for a in axes:
        if a.key in seen:
            raise SweepError(f"--grid {a.key}: given more than once")
        seen.add(a.key)
        if a.size < 1:
            raise SweepError(f"--grid {a.key}: no values")
    return axes


def check_axis(case: Case, axis: Axis) -> Axis:
    """Check that `axis` names a float leaf of `case` and that its values are admissible
    (finite, within the key's bounds); returns it with its unit."""
    from .casefile import CaseError, _schema_at, _value
    from .schema import Key

    key = axis.key
    spec = _schema_at(key.split("."))
    if not isinstance(spec, Key):
        raise SweepError(f"--grid {key}: unknown key")
    if spec.kind == "floats":
        raise SweepError(f"--grid {key}: a list of numbers, which --grid cannot sweep; set it with --set "
                         "(one sweep per list)")
    if spec.kind != "float":
        raise SweepError(f"--grid {key}: not a number ({spec.kind}); only float values can be swept")
    try:
        leaf = get(case, key)
    except (AttributeError, KeyError, StopIteration, TypeError):
        raise SweepError(f"--grid {key}: the case has no such value") from None
    if not isinstance(leaf, jax.Array) or jnp.shape(leaf) != ():
        raise SweepError(f"--grid {key}: fixed when the case is built (it shapes the program), "
                         f"so it cannot be swept; set it with --set")
    for v in axis.values:
        try:
            _value(key, spec, v)
        except CaseError as e:
            raise SweepError(f"--grid {e}") from None
    return Axis(key, axis.values, spec.unit)


def check_corners(raw: dict, axes: Sequence[Axis]) -> None:
    """Validate the case at every corner of the grid box (e.g. an inner diameter swept past
    the outer one) with the case-file checks; `raw` is the case dict before validation."""
    from .casefile import CaseError, apply_override, resolve

    ends = [sorted({min(a.values), max(a.values)}) for a in axes]
    corners = itertools.product(*ends) if len(axes) <= 10 else (
        tuple(v if i == j else a.values[0] for j, a in enumerate(axes)) for i in range(len(axes)) for v in ends[i])
    for corner in corners:
        d = raw
        try:
            for a, v in zip(axes, corner, strict=True):
                d = apply_override(d, f"{a.key}={v!r}")
            resolve(d)
        except CaseError as e:
            at = ", ".join(f"{a.key}={v:g}" for a, v in zip(axes, corner, strict=True))
            raise SweepError(f"--grid: the design {at} is invalid: {e}") from None


def check_run_duration(duration, save_rate: float) -> float:
    """A sweep's ``--duration`` as a float, or a `SweepError` (`drilljax.casefile.check_duration`)."""
    from .casefile import CaseError, check_duration

    try:
        return check_duration(duration, save_rate, "--duration")
    except CaseError as e:
        raise SweepError(str(e)) from None


def prepare(source, overrides: Sequence[str], grid: Sequence[str], duration: float | None = None):
    """What the CLI needs from its arguments: ``(case, axes, case_toml)``. Reads the case with
    its ``KEY=VALUE`` overrides, sets ``simulation.duration`` (shortening the window to fit),
    parses the grid and checks it against the case; raises `CaseError` or `SweepError` (one
    line) before anything is computed or written."""
    from .casefile import apply_override, build, read_case_dict, resolve, to_toml

    axes = _as_axes(grid)  # syntax first: a malformed --grid is reported before the case is read
    raw = read_case_dict(source)
    for o in overrides:
        raw = apply_override(raw, o)
    if duration is not None:
        sim = resolve(raw)["simulation"]
        duration = check_run_duration(duration, sim["save_rate"])
        raw = {**raw, "simulation": {**raw.get("simulation", {}), "duration": duration,
                                     "window": min(sim["window"], duration)}}
    resolved = resolve(raw)
    case = build(resolved)
    axes = [check_axis(case, a) for a in axes]
    check_corners(raw, axes)
    return case, axes, to_toml(resolved)
