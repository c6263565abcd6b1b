"""Layer 2: the generic dynamics interface and parameter spaces.

The only layer that calls Pinocchio's dynamics algorithms.
"""

from .closed_form import PAPER_PARAMETER_NAMES, CartBeamHamperDynamics
from .column_maps import COULOMB_SCALE, EXTRA_KINDS, ColumnMap
from .interface import Dynamics, ForwardDynamicsPlan, SingularInertiaError
from .joint_columns import JOINT_COLUMN_KINDS, JointColumns, joint_column_name
from .parameter_spaces import (
    BASE_SAMPLES,
    BASE_TOLERANCE,
    AugmentedSpace,
    BaseSpace,
    ClosedFormPaperSpace,
    FullSpace,
    LinearSpace,
    ParameterSpace,
    SplitGravitySpace,
    has_physical_blocks,
    paper_space,
    random_states,
)
from .regressor_terms import DirectTerms, PinocchioTerms, RegressorTerms
from .rigid_body import INERTIAL_PARAMETER_NAMES, RigidBodyDynamics
from .space_factory import SPACE_NAMES, make_parameter_space, with_joint_columns

__all__ = [
    "BASE_SAMPLES",
    "BASE_TOLERANCE",
    "COULOMB_SCALE",
    "EXTRA_KINDS",
    "INERTIAL_PARAMETER_NAMES",
    "JOINT_COLUMN_KINDS",
    "PAPER_PARAMETER_NAMES",
    "SPACE_NAMES",
    "AugmentedSpace",
    "BaseSpace",
    "CartBeamHamperDynamics",
    "ClosedFormPaperSpace",
    "ColumnMap",
    "DirectTerms",
    "Dynamics",
    "ForwardDynamicsPlan",
    "FullSpace",
    "JointColumns",
    "LinearSpace",
    "ParameterSpace",
    "PinocchioTerms",
    "RegressorTerms",
    "RigidBodyDynamics",
    "SingularInertiaError",
    "SplitGravitySpace",
    "has_physical_blocks",
    "joint_column_name",
    "make_parameter_space",
    "paper_space",
    "random_states",
    "with_joint_columns",
]
