"""Layer 5: the closed loop, integrators, the log and the result object."""

from .closed_loop import DIVERGENCE_BOUND, ClosedLoop, CycleOutput, Diverged
from .cycle_log import CycleLog
from .integrators import INTEGRATORS, explicit_euler, get_integrator, rk4, semi_implicit_euler
from .plant import Plant
from .result import ARRAYS, JOINT_ARRAYS, STATUSES, ResultFileError, SimulationResult
from .runner import (
    DivergenceError,
    Progress,
    SimulationError,
    SimulationInterrupted,
    simulate,
)
from .sensors import SensorModel
from .tracking import LOST_TRACKING, lost_tracking

__all__ = [
    "ARRAYS",
    "DIVERGENCE_BOUND",
    "INTEGRATORS",
    "JOINT_ARRAYS",
    "LOST_TRACKING",
    "STATUSES",
    "ClosedLoop",
    "CycleLog",
    "CycleOutput",
    "Diverged",
    "DivergenceError",
    "Plant",
    "SensorModel",
    "Progress",
    "ResultFileError",
    "SimulationError",
    "SimulationInterrupted",
    "SimulationResult",
    "explicit_euler",
    "get_integrator",
    "lost_tracking",
    "rk4",
    "semi_implicit_euler",
    "simulate",
]
