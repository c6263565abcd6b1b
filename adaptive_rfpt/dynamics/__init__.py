"""Layer 2: the generic dynamics interface and parameter spaces.

The only layer that calls Pinocchio's dynamics algorithms.
"""

from .closed_form import PAPER_PARAMETER_NAMES, CartBeamHamperDynamics
from .column_maps import EXTRA_KINDS, ColumnMap
from .interface import Dynamics, ForwardDynamicsPlan, SingularInertiaError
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
from .regressor_terms import DirectTerms, PinocchioTerms, RegressorTerms
from .rigid_body import INERTIAL_PARAMETER_NAMES, RigidBodyDynamics

__all__ = [
    "BASE_SAMPLES",
    "BASE_TOLERANCE",
    "EXTRA_KINDS",
    "INERTIAL_PARAMETER_NAMES",
    "PAPER_PARAMETER_NAMES",
    "SPACE_NAMES",
    "BaseSpace",
    "CartBeamHamperDynamics",
    "ClosedFormPaperSpace",
    "ColumnMap",
    "DirectTerms",
    "Dynamics",
    "ForwardDynamicsPlan",
    "FullSpace",
    "LinearSpace",
    "ParameterSpace",
    "PinocchioTerms",
    "RegressorTerms",
    "RigidBodyDynamics",
    "SingularInertiaError",
    "SplitGravitySpace",
    "make_parameter_space",
    "paper_space",
    "random_states",
]
