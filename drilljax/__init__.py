"""drilljax: differentiable simulation of drillstring lateral whirl and torsional stick-slip with
impact dampers and a torsional damper.

The public API is `__all__`: the names below, each defined in one module of the layered
sub-packages (`docs/architecture.md`). They are loaded when first used (PEP 562), so that
``import drilljax`` is quick and pulls in neither JAX nor xarray until something needs them; the
command line checks a case file before it loads the model. ``from drilljax import simulate`` and
``drilljax.simulate(case)`` work as usual.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

from drilljax._version import __version__

importlib.import_module("drilljax._env")  # the JAX settings, before JAX is imported (binds no name here)

# public name -> (module, name there)
_API = {
    # case files and the case pytree
    "load_case": ("drilljax.model.build", "load_case"),
    "build_case": ("drilljax.model.build", "build"),
    "load_case_dict": ("drilljax.io.casefile", "load_case_dict"),
    "builtin_cases": ("drilljax.io.casefile", "builtin_cases"),
    "to_toml": ("drilljax.io.casefile", "to_toml"),
    "CaseError": ("drilljax.errors", "CaseError"),
    "write_atomic": ("drilljax.io.files", "write_atomic"),
    "Case": ("drilljax.model.case", "Case"),
    "get": ("drilljax.model.case", "get"),
    "replace": ("drilljax.model.case", "replace"),
    # the linear model
    "assemble": ("drilljax.model.assembly", "assemble"),
    "axial_tension": ("drilljax.model.assembly", "axial_tension"),
    "node_depths": ("drilljax.model.assembly", "node_depths"),
    "element_matrices": ("drilljax.model.elements", "element_matrices"),
    "natural_frequencies": ("drilljax.model.modal", "natural_frequencies"),
    "complex_modes": ("drilljax.model.modal", "complex_modes"),
    "campbell": ("drilljax.model.modal", "campbell"),
    "critical_speeds_rad": ("drilljax.model.modal", "critical_speeds_rad"),
    "synchronous_modes": ("drilljax.model.modal", "synchronous_modes"),
    "Modes": ("drilljax.model.modal", "Modes"),
    "modal_analysis": ("drilljax.model.reports", "modal_analysis"),
    "critical_speeds_report": ("drilljax.model.reports", "critical_speeds_report"),
    "attach_impactors": ("drilljax.model.attached", "attach_impactors"),
    # simulation
    "simulate": ("drilljax.simulation.simulate", "simulate"),
    "check": ("drilljax.simulation.simulate", "check"),
    "Result": ("drilljax.simulation.simulate", "Result"),
    "SimulationError": ("drilljax.errors", "SimulationError"),
    "initial_state": ("drilljax.simulation.starts", "case_initial_state"),
    "case_start": ("drilljax.simulation.starts", "case_start"),
    "start_key": ("drilljax.simulation.starts", "start_key"),
    "ensemble_keys": ("drilljax.simulation.starts", "ensemble_keys"),
    "summary": ("drilljax.simulation.metrics", "summary"),
    "point_rows": ("drilljax.simulation.metrics", "point_rows"),
    "impactor_stations": ("drilljax.simulation.metrics", "impactor_stations"),
    "window_mask": ("drilljax.simulation.metrics", "window_mask"),
    "dissipation_audit": ("drilljax.simulation.audit", "dissipation_audit"),
    "enable_compilation_cache": ("drilljax.simulation.cache", "enable_compilation_cache"),
    # steady states
    "fixed_point": ("drilljax.analysis.steady", "fixed_point"),
    "steady_metrics": ("drilljax.analysis.steady", "steady_metrics"),
    "steady_gradient": ("drilljax.design.gradient", "steady_gradient"),
    "shoot": ("drilljax.analysis.periodic", "shoot"),
    "orbit_gradient": ("drilljax.analysis.periodic", "orbit_gradient"),
    "convergence_study": ("drilljax.analysis.convergence", "study"),
    # design
    "Design": ("drilljax.design.space", "Design"),
    "DesignSpace": ("drilljax.design.space", "DesignSpace"),
    "objective": ("drilljax.design.objectives", "objective"),
    "GradientEstimate": ("drilljax.design.estimate", "GradientEstimate"),
    "spsa": ("drilljax.design.spsa", "spsa"),
    "ad_gradient": ("drilljax.design.autodiff", "ad_gradient"),
    "design_gradient": ("drilljax.design.gradient", "design_gradient"),
    "sweep": ("drilljax.design.sweep", "sweep"),
    # figures
    "save_figure": ("drilljax.plots", "save"),
}
__all__ = ["__version__", *_API]


def __getattr__(name: str):
    try:
        module, attr = _API[name]
    except KeyError:
        raise AttributeError(f"module 'drilljax' has no attribute {name!r}") from None
    value = getattr(importlib.import_module(module), attr)
    globals()[name] = value  # the next access is a plain attribute
    return value


def __dir__():
    return sorted(set(globals()) | set(__all__))


if TYPE_CHECKING:  # for type checkers and editors: the same names, imported eagerly
    from drilljax.analysis.convergence import study as convergence_study  # noqa: F401
    from drilljax.analysis.periodic import orbit_gradient, shoot  # noqa: F401
    from drilljax.analysis.steady import fixed_point, steady_metrics  # noqa: F401
    from drilljax.design.autodiff import ad_gradient  # noqa: F401
    from drilljax.design.estimate import GradientEstimate  # noqa: F401
    from drilljax.design.gradient import design_gradient, steady_gradient  # noqa: F401
    from drilljax.design.objectives import objective  # noqa: F401
    from drilljax.design.space import Design, DesignSpace  # noqa: F401
    from drilljax.design.spsa import spsa  # noqa: F401
    from drilljax.design.sweep import sweep  # noqa: F401
    from drilljax.errors import CaseError, SimulationError  # noqa: F401
    from drilljax.io.casefile import builtin_cases, load_case_dict, to_toml  # noqa: F401
    from drilljax.io.files import write_atomic  # noqa: F401
    from drilljax.model.assembly import assemble, axial_tension, node_depths  # noqa: F401
    from drilljax.model.attached import attach_impactors  # noqa: F401
    from drilljax.model.build import build as build_case  # noqa: F401
    from drilljax.model.build import load_case  # noqa: F401
    from drilljax.model.case import Case, get, replace  # noqa: F401
    from drilljax.model.elements import element_matrices  # noqa: F401
    from drilljax.model.modal import (  # noqa: F401
        Modes,
        campbell,
        complex_modes,
        critical_speeds_rad,
        natural_frequencies,
        synchronous_modes,
    )
    from drilljax.model.reports import critical_speeds_report, modal_analysis  # noqa: F401
    from drilljax.plots import save as save_figure  # noqa: F401
    from drilljax.simulation.audit import dissipation_audit  # noqa: F401
    from drilljax.simulation.cache import enable_compilation_cache  # noqa: F401
    from drilljax.simulation.metrics import impactor_stations, point_rows, summary, window_mask  # noqa: F401
    from drilljax.simulation.simulate import Result, check, simulate  # noqa: F401
    from drilljax.simulation.starts import case_initial_state as initial_state  # noqa: F401
    from drilljax.simulation.starts import case_start, ensemble_keys, start_key  # noqa: F401
