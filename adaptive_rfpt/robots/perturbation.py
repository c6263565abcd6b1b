"""Perturbed copies of a robot: the controller's (wrong) model of the plant."""

from __future__ import annotations

import copy

import numpy as np
import pinocchio as pin

from .loader import Robot


def perturbed(robot: Robot, *, mass_scale: float = 1.0) -> Robot:
    """A copy of ``robot`` whose link masses and rotational inertias are scaled
    by ``mass_scale`` (centres of mass unchanged)."""
    if not np.isfinite(mass_scale) or mass_scale <= 0.0:
        raise ValueError(f"mass_scale must be a positive finite number, got {mass_scale!r}")
    model = robot.model.copy()
    for i in range(1, model.njoints):
        inertia = model.inertias[i]
        model.inertias[i] = pin.Inertia(
            inertia.mass * mass_scale, inertia.lever.copy(), inertia.inertia * mass_scale
        )
    spec = copy.deepcopy(robot.spec)
    spec["perturbation"] = {"mass_scale": float(mass_scale)}
    return Robot(name=robot.name, model=model, visual_model=robot.visual_model, spec=spec,
                 mesh_dirs=list(robot.mesh_dirs))
