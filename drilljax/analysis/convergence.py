"""Convergence studies: how summary metrics move under tolerance, mesh, basis and smoothing refinement.

```python
from drilljax.analysis.convergence import study
rows = study("rob", ["simulation.duration=6.0"])   # one row per refinement, with relative changes
```
"""

from __future__ import annotations

import jax

from drilljax.io.casefile import load_case_dict
from drilljax.model.build import build
from drilljax.simulation.metrics import summary
from drilljax.simulation.simulate import check, simulate


def refinements(resolved: dict) -> dict[str, list[str]]:
    """Overrides that refine one numerical parameter each (halving widths, 10x tolerance, ...)."""
    sim, sm = resolved["simulation"], resolved["smoothing"]
    pipe = next(iter(resolved["sections"]))
    n_pipe = resolved["sections"][pipe]["elements"]
    out = {
        "rtol / 10": [f"simulation.rtol={sim['rtol'] / 10}", f"simulation.atol={sim['atol'] / 10}"],
        "pipe mesh x 2": [f"sections.{pipe}.elements={2 * n_pipe}"],
        # every section's: the impactor stations and the damper stay where they are (by depth)
        "mesh x 2": [f"sections.{name}.elements={2 * s['elements']}" for name, s in resolved["sections"].items()],
        "lateral modes x 1.5": [f"simulation.lateral_modes={int(1.5 * sim['lateral_modes'])}"],
        "torsional modes x 1.5": [f"simulation.torsional_modes={int(1.5 * sim['torsional_modes'])}"],
    }
    for k in sm:
        out[f"smoothing.{k} / 2"] = [f"smoothing.{k}={sm[k] / 2}"]
    return out


def metrics_of(resolved: dict) -> dict[str, float]:
    case = build(resolved)
    s = summary(case, check(jax.jit(simulate)(case)))
    m = {f"amplitude {p} (mm)": a for p, a in s["amplitude_mm"].items() if a > 0}
    m |= {f"rms {p} (mm)": a for p, a in s["rms_mm"].items() if a > 0}
    m |= {f"bit rpm {k}": v for k, v in s["bit_rpm"].items()}
    return m


def study(case: str, overrides=(), which=None) -> list[dict]:
    """Metrics of the base case and of each refinement, with the largest relative change.

    **Returns:** rows ``{"refinement", "metrics", "max_rel_change", "worst"}``.
    """
    base_dict = load_case_dict(case, overrides)
    base = metrics_of(base_dict)
    rows = [dict(refinement="base", metrics=base, max_rel_change=0.0, worst=None)]
    for label, extra in refinements(base_dict).items():
        if which is not None and label not in which:
            continue
        m = metrics_of(load_case_dict(case, list(overrides) + extra))
        rel = {k: abs(m[k] / base[k] - 1.0) for k in base if base[k] != 0}
        worst = max(rel, key=rel.get)
        rows.append(dict(refinement=label, metrics=m, max_rel_change=rel[worst], worst=worst))
    return rows


def format_rows(rows: list[dict]) -> str:
    keys = list(rows[0]["metrics"])
    head = f"{'refinement':24s}" + "".join(f"{k:>18s}" for k in keys) + f"{'max change':>12s}"
    lines = [head]
    for r in rows:
        lines.append(f"{r['refinement']:24s}" + "".join(f"{r['metrics'].get(k, float('nan')):18.4f}" for k in keys)
                     + f"{100 * r['max_rel_change']:11.3f}%")
    return "\n".join(lines)
