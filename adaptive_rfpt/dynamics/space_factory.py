"""Parameter spaces by name: :func:`make_parameter_space` (docs/method.md §4, §15, §16).

The one place that knows every kind of space: the rigid-body spaces of
:mod:`.parameter_spaces`, the physically consistent ones of
:mod:`.physical_space`, the joint columns appended and the base reduction.
"""

from __future__ import annotations

from collections.abc import Sequence

from .closed_form import CartBeamHamperDynamics
from .column_maps import COULOMB_SCALE
from .interface import Dynamics
from .joint_columns import JointColumns
from .parameter_spaces import (
    AugmentedSpace,
    BaseSpace,
    ClosedFormPaperSpace,
    FullSpace,
    ParameterSpace,
    SplitGravitySpace,
    has_physical_blocks,
    paper_space,
)
from .physical_space import AugmentedPhysicalSpace, LogCholeskySpace
from .rigid_body import RigidBodyDynamics


def with_joint_columns(space: ParameterSpace,
                       columns: Sequence[tuple[int, str, float]]) -> ParameterSpace:
    """``space`` with the joint columns appended (itself when there are none).

    On a physical space (``log-cholesky``) the joint columns are its free
    columns (docs/method.md §16)."""
    if not len(columns):
        return space
    if has_physical_blocks(space):
        return AugmentedPhysicalSpace(space, columns)
    return AugmentedSpace(space, columns)



#: Names accepted by :func:`make_parameter_space`.
SPACE_NAMES = ("full", "split-gravity", "base", "base-split-gravity", "paper", "log-cholesky")
#: Base spaces: the name of the space they reduce.
BASE_OF = {"base": "full", "base-split-gravity": "split-gravity"}


def make_parameter_space(
    name: str,
    dynamics: Dynamics,
    *,
    armature: str | Sequence = "auto",
    viscous: str | Sequence = "none",
    coulomb: str | Sequence = "none",
    offset: str | Sequence = "none",
    coulomb_scale: float = COULOMB_SCALE,
) -> ParameterSpace:
    """A parameter space by name (see :data:`SPACE_NAMES`) over ``dynamics``, with
    per-joint columns (docs/method.md §15; :class:`~.joint_columns.JointColumns`).

    ``armature``, ``viscous``, ``coulomb``, ``offset``: the joints that get that
    column, ``"all"``, ``"none"`` or a list of joint names or model indices;
    ``armature="auto"`` (default): the joints whose model has rotor armature.
    ``coulomb_scale`` [rad/s or m/s]: the smooth sign ``tanh(dq / scale)``.
    The columns come after the space's own parameters, kind by kind; a base
    space reduces the augmented space (a joint column that coincides with a
    link's inertia column merges into one combination).
    """
    choice = JointColumns(armature, viscous, coulomb, offset, coulomb_scale)
    rigid = rigid_space(BASE_OF.get(name, name), dynamics)
    space = with_joint_columns(rigid, choice.columns(dynamics))
    return BaseSpace(space) if name in BASE_OF else space


def rigid_space(name: str, dynamics: Dynamics) -> ParameterSpace:
    """The space ``name`` of the rigid bodies alone (no joint columns, no base reduction)."""
    if name == "paper":
        if isinstance(dynamics, CartBeamHamperDynamics):
            return ClosedFormPaperSpace(dynamics)
        return paper_space(dynamics)
    if name not in SPACE_NAMES:
        raise ValueError(
            f"unknown parameter space {name!r}: choose one of {', '.join(SPACE_NAMES)}")
    if not isinstance(dynamics, RigidBodyDynamics):
        raise ValueError(
            f"parameter space {name!r} needs a URDF model, not {type(dynamics).__name__}"
        )
    if name == "full":
        return FullSpace(dynamics)
    if name == "split-gravity":
        return SplitGravitySpace(dynamics)
    if name == "log-cholesky":  # docs/method.md §16
        return LogCholeskySpace(dynamics)
    raise ValueError(f"{name!r} is a base space: make it with make_parameter_space")


__all__ = ["BASE_OF", "SPACE_NAMES", "make_parameter_space", "rigid_space",
           "with_joint_columns"]
