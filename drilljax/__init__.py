"""drilljax: differentiable simulation of drillstring lateral whirl and torsional stick-slip
with impact dampers and a torsional damper.

The public API is re-exported here; see the README for a tour. A function named like its
module (`simulate`, `design_gradient`) stands for the function here: ``drilljax.simulate(case)``
runs a case, ``from drilljax.simulate import time_grid`` reaches the module (but
``import drilljax.simulate as m`` binds the function: use ``from drilljax import simulate as m``
only for the function, ``importlib.import_module("drilljax.simulate")`` for the module). Sweeps
(`drilljax.sweep.sweep`) are not imported here, so that ``import drilljax`` does not load xarray.
"""

__version__ = "0.1.0"  # the package version of pyproject.toml (tests/test_cli.py checks they agree)

from . import _config  # noqa: F401  (enables float64)
from .assembly import assemble as assemble
from .assembly import axial_tension as axial_tension
from .assembly import node_depths as node_depths
from .attached import attach_impactors as attach_impactors
from .audit import dissipation_audit as dissipation_audit
from .cache import enable_compilation_cache as enable_compilation_cache
from .case import Case as Case
from .case import get as get
from .case import replace as replace
from .casefile import CaseError as CaseError
from .casefile import builtin_cases as builtin_cases
from .casefile import load_case as load_case
from .casefile import load_case_dict as load_case_dict
from .design import Design as Design
from .design import DesignSpace as DesignSpace
from .design_gradient import design_gradient as design_gradient
from .elements import element_matrices as element_matrices
from .gradients import GradientEstimate as GradientEstimate
from .gradients import ad_gradient as ad_gradient
from .gradients import spsa as spsa
from .metrics import summary as summary
from .modal import Modes as Modes
from .modal import campbell as campbell
from .modal import complex_modes as complex_modes
from .modal import critical_speeds_rad as critical_speeds_rad
from .modal import natural_frequencies as natural_frequencies
from .modal import synchronous_modes as synchronous_modes
from .objectives import objective as objective
from .periodic import orbit_gradient as orbit_gradient
from .periodic import shoot as shoot
from .reports import critical_speeds_report as critical_speeds_report
from .reports import modal_analysis as modal_analysis
from .simulate import Result as Result
from .simulate import SimulationError as SimulationError
from .simulate import check as check
from .simulate import simulate as simulate
from .steady import fixed_point as fixed_point
from .steady import steady_gradient as steady_gradient
from .steady import steady_metrics as steady_metrics

