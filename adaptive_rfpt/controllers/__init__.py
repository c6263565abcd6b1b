"""Layer 4: controllers (they consume the dynamics interface, never Pinocchio)."""

from .adaptive import (
    CONTROLLERS,
    ControlOutput,
    RobotController,
    computed_torque,
    fixed_model_rfpt,
    make_controller,
    modified_slotine_li,
    modified_slotine_li_rfpt,
    slotine_li,
)
from .error_metric import ErrorMetric, ErrorSignals
from .gains import GainError
from .rfpt import RFPTDeformation, sigmoid
from .safeguard import InertiaSafeguard
from .tuning import GeometricTuning, LyapunovTuning, TuningLaw, gram_schmidt_step

__all__ = [
    "CONTROLLERS",
    "ControlOutput",
    "ErrorMetric",
    "ErrorSignals",
    "GainError",
    "GeometricTuning",
    "InertiaSafeguard",
    "LyapunovTuning",
    "RFPTDeformation",
    "RobotController",
    "TuningLaw",
    "computed_torque",
    "fixed_model_rfpt",
    "gram_schmidt_step",
    "make_controller",
    "modified_slotine_li",
    "modified_slotine_li_rfpt",
    "sigmoid",
    "slotine_li",
]
