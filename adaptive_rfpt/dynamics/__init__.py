"""Layer 2: the generic dynamics interface and parameter spaces.

The only layer that calls Pinocchio's dynamics algorithms.
"""

from .closed_form import PAPER_PARAMETER_NAMES, CartBeamHamperDynamics
from .interface import Dynamics, SingularInertiaError
from .parameter_spaces import (
    BASE_SAMPLES,
    BASE_TOLERANCE,
    SPACE_NAMES,
    BaseSpace,
    ClosedFormPaperSpace,
    FullSpace,
    LinearSpace,
    ParameterSpace,
    SplitGravitySpace,
    make_parameter_space,
    paper_space,
    random_states,
)
from .rigid_body import INERTIAL_PARAMETER_NAMES, RigidBodyDynamics

__all__ = [
    "BASE_SAMPLES",
    "BASE_TOLERANCE",
    "INERTIAL_PARAMETER_NAMES",
    "PAPER_PARAMETER_NAMES",
    "SPACE_NAMES",
    "BaseSpace",
    "CartBeamHamperDynamics",
    "ClosedFormPaperSpace",
    "Dynamics",
    "FullSpace",
    "LinearSpace",
    "ParameterSpace",
    "RigidBodyDynamics",
    "SingularInertiaError",
    "SplitGravitySpace",
    "make_parameter_space",
    "paper_space",
    "random_states",
]
