"""Layer 4: controllers (they consume the dynamics interface, never Pinocchio)."""

from .acceleration_estimate import DEFAULT_CUTOFF, AccelerationEstimator
from .adaptive import (
    CONTROLLERS,
    ControllerArrays,
    ControlOutput,
    RobotController,
    composite_slotine_li,
    composite_slotine_li_rfpt,
    computed_torque,
    fixed_model_rfpt,
    make_controller,
    modified_slotine_li,
    modified_slotine_li_rfpt,
    natural_slotine_li,
    natural_slotine_li_rfpt,
    slotine_li,
)
from .error_metric import ErrorMetric, ErrorSignals
from .gains import GainError
from .parametrization import Parametrization
from .rfpt import RFPTDeformation, sigmoid
from .safeguard import InertiaSafeguard
from .tuning import (
    CompositeTuning,
    GeometricTuning,
    LyapunovTuning,
    NaturalTuning,
    TuningLaw,
    gram_schmidt_step,
)

__all__ = [
    "CONTROLLERS",
    "DEFAULT_CUTOFF",
    "CompositeTuning",
    "AccelerationEstimator",
    "ControlOutput",
    "ControllerArrays",
    "ErrorMetric",
    "ErrorSignals",
    "GainError",
    "GeometricTuning",
    "InertiaSafeguard",
    "LyapunovTuning",
    "NaturalTuning",
    "Parametrization",
    "RFPTDeformation",
    "RobotController",
    "TuningLaw",
    "composite_slotine_li",
    "composite_slotine_li_rfpt",
    "computed_torque",
    "fixed_model_rfpt",
    "gram_schmidt_step",
    "make_controller",
    "modified_slotine_li",
    "modified_slotine_li_rfpt",
    "natural_slotine_li",
    "natural_slotine_li_rfpt",
    "sigmoid",
    "slotine_li",
]
