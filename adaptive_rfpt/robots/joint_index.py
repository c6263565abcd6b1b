"""A joint given by name or by model index, checked against a robot's joints."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


def joint_index(joint: str | int, names: Sequence[str]) -> int:
    """The model index (0-based, model order) of ``joint``, a name of ``names`` or an
    index into them; ``ValueError`` naming the robot's joints otherwise."""
    names = list(names)
    if isinstance(joint, str):
        if joint not in names:
            raise ValueError(f"unknown joint {joint!r}: the robot's joints are "
                             f"{', '.join(names)}")
        return names.index(joint)
    if isinstance(joint, bool) or not isinstance(joint, (int, np.integer)):
        raise ValueError(f"joint {joint!r} is not a joint name or a model index")
    if not 0 <= int(joint) < len(names):
        raise ValueError(f"joint index {joint} is out of range: the robot has {len(names)} "
                         f"joints (0..{len(names) - 1}: {', '.join(names)})")
    return int(joint)


__all__ = ["joint_index"]
