"""quadform: cooperative multi-quadrotor control after Du, Pu and Yi.

The compiled core (``quadform._core``, a header-only C++17 Eigen library bound with pybind11) holds the
controllers, the plant and the closed-loop simulations; this package adds scenarios, metrics, figures and
the command line. ``quadform.reference`` is an independent NumPy implementation used for cross-checks.
"""

from ._core import __version__, fal, fhan
from .api import FormationResult, RunError, TrackingResult, grid_formation, run_batch, run_formation, run_tracking
from .metrics import (
    FormationAxes,
    FormationAxisMetrics,
    FormationMetrics,
    IntervalMetrics,
    PairMetrics,
    TrackingAxes,
    TrackingAxisMetrics,
    TrackingMetrics,
)
from .scenarios import ScenarioError

__all__ = [
    "__version__", "fal", "fhan", "run_tracking", "run_formation", "run_batch", "grid_formation", "TrackingResult",
    "FormationResult", "ScenarioError", "RunError",
    # the schemas of TrackingResult.metrics and FormationResult.metrics (quadform.metrics)
    "TrackingMetrics", "TrackingAxes", "TrackingAxisMetrics", "FormationMetrics", "PairMetrics", "IntervalMetrics",
    "FormationAxes", "FormationAxisMetrics",
]
