"""Per-joint parameters beyond the rigid bodies (docs/method.md §15).

A real joint's torque has terms no link inertia carries: the rotor's
reflected inertia (Pinocchio's ``model.armature``, which ``crba``, ``rnea``
and ``aba`` add to ``H`` but ``computeJointTorqueRegressor`` leaves out),
viscous and Coulomb friction, and a constant offset. Each is one parameter
of one joint ``j``, non-zero in row ``j`` of the regressors only:

| kind | name | parameter [unit] | in ``Y(q, dq, v, a)`` | in ``Z(q, dq, ddq)`` |
|---|---|---|---|---|
| ``armature`` | ``joint.I_a`` | ``I_a`` [kg m² or kg] | ``a_j`` | ``ddq_j`` |
| ``viscous`` | ``joint.F_v`` | ``F_v`` [N m s/rad or N s/m] | ``v_j`` | ``dq_j`` |
| ``coulomb`` | ``joint.F_c`` | ``F_c`` [N m or N] | ``σ(dq_j)`` | ``σ(dq_j)`` |
| ``offset`` | ``joint.tau_0`` | ``τ_0`` [N m or N] | ``1`` | ``1`` |

with the smooth sign ``σ(x) = tanh(x / scale)`` (``scale``
:data:`COULOMB_SCALE` by default, the plant's
:class:`~adaptive_rfpt.disturbances.ViscousCoulombFriction` ``v_eps``).

Why these velocities. The plant is ``H ddq + C dq + g + F_v dq + F_c σ(dq)
= τ`` (armature inside ``H``). ``Z`` must reproduce it exactly at the
plant's own state, so that ``τ − Z Θ^ = Z (Θ − Θ^)``: every column there
uses the realised ``dq`` and ``ddq``. ``Y`` is the Slotine-Li torque
``H a + C(q, dq) v + g + F_v v + F_c σ(dq)``: armature acts like ``H``, on
the command ``a``; viscous friction on the reference velocity ``v``, so
that with ``S = v − dq`` the error equation becomes
``H Ṡ + (C + K_D + F_v) S = Y (Θ − Θ^)`` and ``F_v ≥ 0`` only adds
damping to the Lyapunov function ``½ Sᵀ H S + ½ Θ~ᵀ Γ Θ~``; Coulomb friction
on the plant's ``dq``, so that the plant's friction is ``Y``-linear in the
true ``F_c`` and leaves no remainder in that equation.

:class:`JointColumns` chooses the columns per joint; the parameter spaces
append them to any space (:class:`~.parameter_spaces.AugmentedSpace`), on
the X-block of its column map (:mod:`.column_maps`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from ..robots.joint_index import joint_index
from .column_maps import (
    COULOMB_SCALE,
    EXTRA_KINDS,
    ColumnMap,
    assemble_regressor,
    assemble_slotine_li,
)
from .interface import Dynamics

#: Kinds of joint columns, in the order a space appends them.
JOINT_COLUMN_KINDS = EXTRA_KINDS
#: The suffix of each kind's parameter name (``elbow_joint.I_a``).
SUFFIXES = {"armature": "I_a", "viscous": "F_v", "coulomb": "F_c", "offset": "tau_0"}
#: Joint selections besides a list of joints: every joint, none; ``auto``
#: (armature only): the joints whose model has a non-zero armature.
ALL, NONE, AUTO = "all", "none", "auto"

#: A joint selection: ``"all"``, ``"none"``, ``"auto"`` or joint names / model indices.
Selection = str | Sequence[str | int]


def joint_column_name(joint: str, kind: str) -> str:
    """The parameter name of a joint column: ``<joint>.<I_a | F_v | F_c | tau_0>``."""
    return f"{joint}.{SUFFIXES[kind]}"


def model_armature(dynamics: Dynamics) -> np.ndarray:
    """The rotor armature per joint of ``dynamics`` [kg m² or kg], shape (n,)
    (:attr:`~.interface.Dynamics.rotor_armature`; zero for models without one)."""
    return np.asarray(dynamics.rotor_armature, dtype=float).reshape(dynamics.n)


@dataclass(frozen=True)
class JointColumns:
    """Which joints get which columns: per kind a selection (``"all"``, ``"none"``,
    a list of joint names or model indices; armature also ``"auto"``, the
    default: the joints whose model has armature), and the Coulomb columns'
    smooth-sign ``coulomb_scale`` [rad/s or m/s]."""

    armature: Selection = AUTO
    viscous: Selection = NONE
    coulomb: Selection = NONE
    offset: Selection = NONE
    coulomb_scale: float = COULOMB_SCALE

    def __post_init__(self) -> None:
        scale = self.coulomb_scale
        if not (isinstance(scale, (int, float)) and math.isfinite(scale) and scale > 0):
            raise ValueError(f"coulomb_scale must be a finite number > 0 [rad/s or m/s], got "
                             f"{scale!r}")
        for kind in JOINT_COLUMN_KINDS:
            selection = getattr(self, kind)
            if isinstance(selection, str):
                allowed = (ALL, NONE, AUTO) if kind == "armature" else (ALL, NONE)
                if selection not in allowed:
                    raise ValueError(f"{kind} = {selection!r}: give {', '.join(allowed)} or a "
                                     "list of joint names")
            else:
                object.__setattr__(self, kind, tuple(selection))

    def columns(self, dynamics: Dynamics) -> list[tuple[int, str, float]]:
        """``(joint index, kind, scale)`` of every column, kind by kind
        (:data:`JOINT_COLUMN_KINDS`), joints in model order."""
        names = list(dynamics.joint_names)
        armature = model_armature(dynamics)
        out = []
        for kind in JOINT_COLUMN_KINDS:
            selection = getattr(self, kind)
            if selection == ALL:
                joints = list(range(len(names)))
            elif selection == NONE:
                joints = []
            elif selection == AUTO:
                joints = [int(j) for j in np.flatnonzero(armature > 0.0)]
            else:
                joints = sorted({_joint_index(j, names, kind) for j in selection})
            scale = float(self.coulomb_scale) if kind == "coulomb" else COULOMB_SCALE
            out += [(j, kind, scale) for j in joints]
        return out


def _joint_index(joint: str | int, names: list[str], kind: str) -> int:
    try:
        return joint_index(joint, names)
    except ValueError as exc:
        raise ValueError(f"{kind} columns: {exc}") from None


class JointColumnTerms:
    """The joint columns alone: ``Z`` and ``Y`` of the columns (n, len(columns)),
    computed by the assembly laws of :mod:`.column_maps` (for spaces without a
    column map, and for fits)."""

    def __init__(self, n: int, columns: Sequence[tuple[int, str, float]]):
        self.columns = list(columns)
        self.map = ColumnMap(np.eye(len(self.columns)), n=n, r_width=0, extras=self.columns)
        self._extras = self.map.extras.copy()
        self._empty = np.zeros((n, 0), order="F").T

    def regressor(self, dq: np.ndarray, ddq: np.ndarray) -> np.ndarray:
        """The columns of ``Z(q, dq, ddq)``, shape (n, len(columns))."""
        out = np.empty((self.map.n, self.map.dim))
        e = self._empty
        assemble_regressor(self.map.nonzeros, self._extras, e, e, _vector(dq), _vector(ddq),
                           out)
        return out

    def slotine_li_regressor(self, dq: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
        """The columns of ``Y(q, dq, v, a)``, shape (n, len(columns))."""
        out = np.empty((self.map.n, self.map.dim))
        e = self._empty
        assemble_slotine_li(self.map.nonzeros, self._extras, e, e, e, _vector(dq), _vector(v),
                            _vector(a), out)
        return out


def _vector(x) -> np.ndarray:
    return np.ascontiguousarray(x, dtype=float)


def joint_values(columns: Sequence[tuple[int, str, float]], dynamics: Dynamics,
                 values: Mapping[str, float] | None) -> np.ndarray:
    """The parameters of ``columns`` of the model ``dynamics``: its armature for
    armature columns, ``values[name]`` (0 where absent) for the others (friction
    and offsets, which no model carries), shape (len(columns),)."""
    values = dict(values or {})
    names = list(dynamics.joint_names)
    armature = model_armature(dynamics)
    out = np.zeros(len(columns))
    for m, (j, kind, _) in enumerate(columns):
        if kind == "armature":
            out[m] = armature[j]
        else:
            out[m] = float(values.get(joint_column_name(names[j], kind), 0.0))
    return out


def joint_column_counts(columns: Sequence[tuple[int, str, float]]) -> dict[str, int]:
    """How many columns of each kind ``columns`` has (a space's ``joint_columns``),
    in the order the kinds first appear, e.g. ``{"armature": 6}``."""
    counts: dict[str, int] = {}
    for _, kind, _ in columns:
        counts[kind] = counts.get(kind, 0) + 1
    return counts


def check_joint_values(values: Mapping[str, float] | None, joint_names: Sequence[str]) -> None:
    """``values`` name friction and offset columns of the joints ``joint_names`` only
    (armature is the model's own). A joint without such a column is ignored by the
    callers; a name that is no joint is an error (a typo would be silent)."""
    for name, value in (values or {}).items():
        joint, _, suffix = name.rpartition(".")
        if suffix not in SUFFIXES.values() or suffix == SUFFIXES["armature"]:
            raise ValueError(f"joint value {name!r}: give <joint>.F_v, <joint>.F_c or "
                             "<joint>.tau_0 (the armature is read from the model)")
        if joint not in joint_names:
            raise ValueError(f"joint value {name!r}: unknown joint {joint!r}; the joints are "
                             f"{', '.join(joint_names)}")
        if not math.isfinite(float(value)):
            raise ValueError(f"joint value {name!r} must be finite, got {value!r}")


__all__ = [
    "ALL",
    "AUTO",
    "JOINT_COLUMN_KINDS",
    "NONE",
    "SUFFIXES",
    "JointColumnTerms",
    "JointColumns",
    "check_joint_values",
    "joint_column_counts",
    "joint_column_name",
    "joint_values",
    "model_armature",
]
