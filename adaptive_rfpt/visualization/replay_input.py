"""What a replay shows: the result (object or ``.npz`` path) and its robot.

A :class:`~adaptive_rfpt.simulation.result.SimulationResult` stores the robot's
spec under ``metadata["robot"]``; :func:`robot_for_result` rebuilds the robot
from it, or checks that a robot given by the caller fits the result.
"""

from __future__ import annotations

import os
from typing import Any

import numpy as np

from ..robots import Robot, load_robot
from ..simulation.result import SimulationResult
from .frames import ReplayError


def as_result(result: SimulationResult | str | os.PathLike) -> SimulationResult:
    """The result itself, or the one loaded from a ``.npz`` path.

    A missing or corrupt file raises
    :class:`~adaptive_rfpt.simulation.result.ResultFileError` unchanged.
    """
    if isinstance(result, SimulationResult):
        return result
    if isinstance(result, (str, os.PathLike)):
        return SimulationResult.load(result)
    raise TypeError(
        f"a replay needs a SimulationResult or the path of its .npz file, "
        f"not {type(result).__name__}"
    )


def _describe_spec(spec: Any) -> str:
    if isinstance(spec, dict) and spec.get("kind") != "urdf_string":
        return repr(spec.get("source", spec))
    return "<URDF string>"


def robot_for_result(result: SimulationResult, robot: Robot | None = None) -> Robot:
    """The robot whose motion ``result`` logged.

    Without ``robot`` it is rebuilt from ``result.metadata["robot"]``. With
    ``robot`` that robot is used, after checking that its joints (count and
    names, in model order) are the result's; a mismatch is a :class:`ReplayError`
    that names both.
    """
    spec = result.metadata.get("robot")
    if robot is None:
        if spec is None:
            raise ReplayError(
                "the result does not say which robot it logged (no metadata['robot']); "
                "pass the robot explicitly"
            )
        robot = load_robot(spec)
        where = f"the result's robot {_describe_spec(spec)}"
    else:
        where = f"robot {robot.name!r}"
    names = list(robot.joint_names)
    logged = list(result.joint_names)
    result_name = f"the result (robot {_describe_spec(spec)})" if spec is not None else "the result"
    if names != logged:
        raise ReplayError(
            f"{where} does not match {result_name}: the robot has {len(names)} joints "
            f"{names}, the result logged {len(logged)} joints {logged}"
        )
    for array in ("q", "qN"):
        shape = np.shape(getattr(result, array))
        if len(shape) != 2 or shape[1] != len(names) or shape[0] != len(result.t):
            raise ReplayError(
                f"{result_name}: {array} has shape {shape}, "
                f"expected ({len(result.t)}, {len(names)})"
            )
    return robot


def finite_configurations(q: np.ndarray, fallback: np.ndarray) -> np.ndarray:
    """``q`` (K, n) with non-finite rows replaced by the last finite row
    (``fallback`` (n,) before the first one), so a diverged run still plays."""
    q = np.array(q, dtype=float, copy=True)
    if np.isfinite(q).all():
        return q
    last = np.asarray(fallback, dtype=float)
    for k in range(len(q)):
        if np.all(np.isfinite(q[k])):
            last = q[k]
        else:
            q[k] = last
    return q
