"""Layer 1: load robots (URDF) into Pinocchio models with visual geometry."""

from .cart_beam_hamper import (
    JOINT_NAMES,
    MODEL_FROM_PAPER,
    PAPER_APPROXIMATE,
    PAPER_FROM_MODEL,
    PAPER_TRUE,
    CartBeamHamperParameters,
    cart_beam_hamper_urdf,
)
from .loader import (
    BUNDLED,
    DEFAULT_GRAVITY,
    STANDARD_ARMS,
    Robot,
    RobotLoadError,
    available_robots,
    bundled_urdf_path,
    fixed_base_robots,
    floating_base_robots,
    load_robot,
)
from .meshes import MissingMeshWarning
from .urdf_limits import JointLimitWarning
from .validity import PhysicallyDubiousWarning

__all__ = [
    "BUNDLED",
    "DEFAULT_GRAVITY",
    "JOINT_NAMES",
    "MODEL_FROM_PAPER",
    "PAPER_APPROXIMATE",
    "PAPER_FROM_MODEL",
    "PAPER_TRUE",
    "STANDARD_ARMS",
    "CartBeamHamperParameters",
    "JointLimitWarning",
    "MissingMeshWarning",
    "PhysicallyDubiousWarning",
    "Robot",
    "RobotLoadError",
    "available_robots",
    "bundled_urdf_path",
    "cart_beam_hamper_urdf",
    "fixed_base_robots",
    "floating_base_robots",
    "load_robot",
]
