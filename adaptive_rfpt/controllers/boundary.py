"""The checks at the one-cycle API's public boundary (``RobotController.step``,
``update`` and ``reset``, ``ClosedLoop``): the compiled kernels inside read
their arrays unchecked, so an array of the wrong length or kind must be refused
before it gets there (a short one would be read past its end).

:func:`joint_vector` costs about half a microsecond for an array that is
already right (``benchmarks/boundary.py`` times it against the unchecked call).
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError

#: dtype kinds taken as numbers: signed and unsigned integers, floats.
NUMBER_KINDS = "iuf"


class JointArrayError(InputError):
    """An array given to the one-cycle API has the wrong shape or dtype."""


def joint_vector(value, n: int, name: str, per: str = "joint") -> np.ndarray:
    """``value`` as a C-contiguous float64 array of shape ``(n,)`` (no copy when it
    already is one: one value per ``per``); :class:`JointArrayError` naming
    ``name``, the shape or dtype and the fix otherwise."""
    if (type(value) is np.ndarray and value.dtype == np.float64 and value.shape == (n,)
            and value.flags.c_contiguous):
        return value
    try:
        array = np.asarray(value)
    except (ValueError, TypeError) as exc:
        raise JointArrayError(f"{name}: is not an array of numbers ({exc}); give an array "
                              f"of shape ({n},)") from None
    if array.dtype.kind not in NUMBER_KINDS:
        raise JointArrayError(f"{name}: has dtype {array.dtype}, not real numbers; give a "
                              f"float array of shape ({n},)")
    if array.shape != (n,):
        raise JointArrayError(f"{name}: has shape {array.shape}, expected ({n},): one value "
                              f"per {per}")
    return np.ascontiguousarray(array, dtype=np.float64)


__all__ = ["JointArrayError", "joint_vector"]
