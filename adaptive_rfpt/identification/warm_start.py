"""A controller's start from an identified estimate (``model = {parameters =
"parameters.toml"}``, ``--model-parameters FILE``; docs/method.md §17).

The file of ``adaptive-rfpt identify`` carries the physically consistent
link parameters (``[links]``) and joint parameters (``[joints]``): they make a
model of the robot, whose ``Θ`` in the controller's space is its start, in any
space. A file without them (``--no-physical``) gives the values of
``[parameters]`` by name, which must then be the space's own names.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from ..dynamics import ParameterSpace, RigidBodyDynamics
from ..dynamics.joint_columns import SUFFIXES
from ..errors import InputError
from ..robots import Robot
from ..robots.inertial_parameters import with_inertial_parameters

LINK_KEYS = ("m", "mcx", "mcy", "mcz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz")


class ParametersFileError(InputError):
    """A parameters file that cannot start the controller; the message names the key."""


def read_parameters_file(path: str | os.PathLike) -> dict:
    """The data of a ``parameters.toml``."""
    try:
        import tomllib
    except ImportError:  # pragma: no cover - Python 3.10
        import tomli as tomllib
    path = Path(path)
    try:
        return tomllib.loads(path.read_text())
    except (OSError, UnicodeDecodeError) as exc:
        raise ParametersFileError(f"cannot read the parameters file {path}: {exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise ParametersFileError(f"{path} is not valid TOML: {exc}") from None


def initial_estimate(path: str | os.PathLike, robot: Robot,
                     space: ParameterSpace) -> np.ndarray:
    """``Θ^_0`` in ``space`` (dim,) from an identified ``parameters.toml``."""
    data = read_parameters_file(path)
    names = list(robot.joint_names)
    given = data.get("joint_names")
    if given is not None and list(given) != names:
        raise ParametersFileError(f"{path}: joint_names {given} are not the robot's {names}: "
                                  "identify this robot")
    links = data.get("links")
    if links:
        return _from_links(path, data, links, robot, space)
    entries = data.get("parameters") or {}
    missing = [name for name in space.names if name not in entries]
    if missing:
        raise ParametersFileError(
            f"{path} has no parameter {missing[0]!r} of the controller's space and no [links] "
            "to compute it from: identify with the scenario's parameter space and columns, "
            "or without --no-physical")
    return np.array([float(entries[name].get("physical", entries[name]["value"]))
                     for name in space.names])


def _from_links(path, data, links, robot, space) -> np.ndarray:
    phi = np.zeros((robot.n, 10))
    for j, joint in enumerate(robot.joint_names):
        link = links.get(joint)
        if link is None:
            raise ParametersFileError(f"{path}: [links] has no {joint!r}")
        for k, key in enumerate(LINK_KEYS):
            if key not in link:
                raise ParametersFileError(f"{path}: links.{joint} has no {key!r}")
            phi[j, k] = float(link[key])
    joints = data.get("joints") or {}
    armature = np.array([float(joints.get(j, {}).get(SUFFIXES["armature"], a))
                         for j, a in zip(robot.joint_names, robot.model.armature, strict=True)])
    values = {f"{joint}.{suffix}": float(value) for joint, entries in joints.items()
              for suffix, value in entries.items() if suffix != SUFFIXES["armature"]}
    try:
        model = RigidBodyDynamics(with_inertial_parameters(robot, phi, armature))
        return space.parameters_of(model, values)
    except ValueError as exc:
        raise ParametersFileError(f"{path}: {exc}") from None


__all__ = ["ParametersFileError", "initial_estimate", "read_parameters_file"]
