"""Point functions for the backend tests; importable by spawned worker processes
(pytest puts this folder on sys.path, and spawned children inherit it)."""

from __future__ import annotations

import os


def quick_or_crash(task):
    """A fake point outcome at once, except that point 1 kills its worker process."""
    if task.index == 1:
        os._exit(3)
    return {"status": "completed", "message": "", "joint_names": ["a"],
            "max_abs_error": [float(task.index)], "wall_time": 0.0}
