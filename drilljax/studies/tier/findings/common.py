"""Shared pieces of the findings: claims read from one measurement, and the paper's designs."""

from __future__ import annotations

import numpy as np

from drilljax.studies.paper.runs import EVEN, HALF, MODE
from drilljax.studies.tier.record import Claim, Estimate, at

__all__ = ["EVEN", "HALF", "MODE", "claims", "mean_estimate", "measure_command"]


def mean_estimate(values) -> Estimate:
    """The mean of per-start `values` with its standard error (``std / sqrt(n)``, n - 1 degrees)."""
    x = np.asarray(values, dtype=float)
    return Estimate(float(x.mean()), float(x.std(ddof=1) / np.sqrt(x.size)))


def measure_command(name: str) -> str:
    """The command that records measurement `name` (`drilljax.studies.tier.catalogue`)."""
    return f"python -m drilljax.studies.tier measure {name}"


def claims(measurement: str, prefix: str, items: dict[str, tuple], ci: dict[str, str] | None = None) -> list[Claim]:
    """Claims ``prefix.NAME`` read from one measurement: ``NAME -> (path, unit, text[, scale])``;
    `ci` maps a NAME to the claim that CI measures in its place."""
    out = []
    for name, spec in items.items():
        path, unit, text, *scale = spec
        out.append(Claim(f"{prefix}.{name}", text, unit, (measurement,), at(measurement, path, *scale),
                         (ci or {}).get(name)))
    return out
