"""Findings of the convergence studies (topic "validation"): how far the metrics move under
tolerance, mesh, basis and smoothing refinement (`drilljax.analysis.convergence.study`)."""

from __future__ import annotations

import math

from drilljax.analysis.convergence import study
from drilljax.studies.tier.findings.common import claims, measure_command
from drilljax.studies.tier.record import CROSS_BUILD, Measurement, Variant

IMPACTS = ("rtol / 10", "smoothing.gap / 2", "smoothing.sliding_speed / 2")
TORSION = ("rtol / 10", "pipe mesh x 2", "lateral modes x 1.5", "torsional modes x 1.5", "smoothing.angular_speed / 2",
           "smoothing.coulomb_decay / 2")
SIX = ("simulation.duration=6.0", "simulation.window=2.0")
TORSION_CASE = ("impactors.enabled=false", *SIX)


def _largest(rows) -> dict:
    return dict(max=100 * max(r["max_rel_change"] for r in rows[1:]),
                each={r["refinement"]: 100 * r["max_rel_change"] for r in rows[1:]})


def _convergence(v: Variant) -> dict:
    del v  # the study is itself a set of refinements
    return dict(impacts=_largest(study("rob", SIX, which=IMPACTS)),
                spun_up=_largest(study("da", (*TORSION_CASE, "operation.spin_up=1.0"), which=TORSION)),
                sudden=_largest(study("da", TORSION_CASE, which=("pipe mesh x 2",))))


MEASUREMENTS = [
    Measurement("validation.convergence", _convergence, "linear", "ci", "validation",
                measure_command("validation.convergence"),
                "largest change of the metrics under refinement: rob with impactors, da's torsion spun up and "
                "from the sudden start (6 s runs, last 2 s)",
                # a change 100 (m1 - m0) / m0 % of two metrics, each CROSS_BUILD off on another CPU
                floor=100.0 * math.sqrt(2.0) * CROSS_BUILD),
]

CLAIMS = claims("validation.convergence", "convergence", {
    "impacts": ("impacts.max", "%", "rob with impactors, 6 s: largest change of a metric under rtol / 10 and the "
                "contact onset and sliding widths halved"),
    "spun-up": ("spun_up.max", "%", "da, impactors off, top drive spun up over 1 s, 6 s: largest change under "
                "tolerance, mesh, modes and the bit's smoothing widths"),
    "sudden-mesh": ("sudden.max", "%", "da, impactors off, sudden start, 6 s: change of the bit speed extremes "
                    "under the pipe mesh doubled"),
})
