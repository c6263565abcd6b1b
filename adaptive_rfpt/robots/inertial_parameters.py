"""A copy of a robot with given link parameters (an identified model).

``phi`` (10 n,) are Pinocchio's parameters ``[m, m c, I]`` of each joint's body
(inertia about the joint frame; docs/method.md §4), in model order, as
:meth:`~adaptive_rfpt.dynamics.RigidBodyDynamics.inertial_parameters` gives
them; ``armature`` (n,) the rotor armature. The kinematics are unchanged.
"""

from __future__ import annotations

import copy

import numpy as np
import pinocchio as pin

from .loader import Robot


def with_inertial_parameters(robot: Robot, phi: np.ndarray,
                             armature: np.ndarray | None = None) -> Robot:
    """``robot`` with the bodies ``phi`` (10 n,) and, when given, ``armature`` (n,)."""
    phi = np.asarray(phi, dtype=float).reshape(robot.n, 10)
    model = robot.model.copy()
    for i in range(robot.n):
        model.inertias[i + 1] = pin.Inertia.FromDynamicParameters(phi[i])
    if armature is not None:
        model.armature = np.asarray(armature, dtype=float).reshape(robot.n)
    spec = dict(robot.spec or {})
    spec["perturbation"] = {"identified": True}  # not the URDF's own inertias any more
    return Robot(name=robot.name, model=model, visual_model=robot.visual_model, spec=spec,
                 mesh_dirs=list(robot.mesh_dirs),
                 continuous_joints=list(copy.copy(robot.continuous_joints)))


__all__ = ["with_inertial_parameters"]
