"""Shared pieces of the findings: claims read from one measurement, and the paper's designs."""

from __future__ import annotations

from drilljax.studies.paper.runs import EVEN, HALF, MODE
from drilljax.studies.tier.record import Claim, at

__all__ = ["EVEN", "HALF", "MODE", "claims", "measure_command"]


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
