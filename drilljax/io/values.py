"""Checking single values and tables of a case file against their schema entries (plain Python).

Every error is a `CaseError` whose one-line message names the dotted key and the problem.
"""

from __future__ import annotations

import copy
import difflib
import math

from drilljax.errors import CaseError
from drilljax.io.schema import Key


def suggest(word: str, choices) -> str:
    """``"; did you mean X?"`` for the closest of `choices` to `word`, or ``""`` if none is close."""
    close = difflib.get_close_matches(word, list(choices), n=1, cutoff=0.6)
    return f"; did you mean {close[0]}?" if close else ""


def check_value(key: str, spec: Key, value):
    """Check one value of `key` against its schema entry `spec`; return it normalised (a `CaseError`
    naming the key if it does not fit)."""
    kind = spec.kind
    if kind in ("float", "int"):
        ok = isinstance(value, (int, float)) and not isinstance(value, bool)
        if kind == "int":
            ok = isinstance(value, int) and not isinstance(value, bool)
        if not ok:
            raise CaseError(f"{key}: must be {'an integer' if kind == 'int' else 'a number'}, got {value!r}")
        if not math.isfinite(value):
            raise CaseError(f"{key}: must be finite, got {value}")
        _bound(key, spec.check, value)
        return float(value) if kind == "float" else int(value)
    if kind == "floats":
        if not isinstance(value, list):
            raise CaseError(f"{key}: must be a list of numbers, got {value!r}")
        return [check_value(f"{key}[{i}]", Key("float", spec.unit, "", check="positive"), v)
                for i, v in enumerate(value)]
    if kind == "strs":
        if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
            raise CaseError(f"{key}: must be a list of point names, got {value!r}")
        return list(value)
    if kind == "bool":
        if not isinstance(value, bool):
            raise CaseError(f"{key}: must be true or false, got {value!r}")
        return value
    if not isinstance(value, str):
        raise CaseError(f"{key}: must be a string, got {value!r}")
    if kind == "choice" and value not in spec.choices:
        raise CaseError(f"{key}: must be one of {', '.join(spec.choices)}, got {value!r}")
    return value


def _bound(key, check, v):
    if check == "positive" and not v > 0:
        raise CaseError(f"{key}: must be positive, got {v}")
    if check == "nonnegative" and not v >= 0:
        raise CaseError(f"{key}: must not be negative, got {v}")
    if check == "tolerance" and not 0 < v < 1:
        raise CaseError(f"{key}: must lie in (0, 1), got {v}")
    if check == "fraction" and not 0 <= v <= 1:
        raise CaseError(f"{key}: must lie in [0, 1], got {v}")
    if check == "poisson" and not 0 <= v < 0.5:
        raise CaseError(f"{key}: must lie in [0, 0.5), got {v}")


def check_table(prefix: str, spec: dict, raw: dict, required: bool = False) -> dict:
    """The table `raw` checked against `spec` (a dict of `Key`s), defaults filled in; a `CaseError`
    names the first unknown, missing or bad key (``PREFIX.KEY``)."""
    if not isinstance(raw, dict):
        raise CaseError(f"{prefix}: must be a table")
    for k in raw:
        if k not in spec:
            raise CaseError(f"{prefix}.{k}: unknown key{suggest(k, spec)}")
    out = {}
    for k, s in spec.items():
        key = f"{prefix}.{k}"
        if k in raw:
            out[k] = check_value(key, s, raw[k])
        elif s.default is None and required:
            raise CaseError(f"{key}: missing")
        else:
            out[k] = copy.deepcopy(s.default)
    return out
