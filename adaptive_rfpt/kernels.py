"""Compilation of the package's numerical laws (layer 0: imports nothing of the package).

Every law of the control cycle is written once, as a function over explicit
arrays and scalar records in the subset of Python that numba compiles.
:func:`kernel` compiles such a function with ``numba.njit(cache=True)`` (the
machine code goes to numba's on-disk cache, so only the first run of a new
installation pays for compiling). With the environment variable
``ADAPTIVE_RFPT_NO_NUMBA=1`` numba is not imported and the same functions run
as plain Python: slow, for debugging, and bit for bit the same numbers.
"""

from __future__ import annotations

import os

#: Environment variable that runs every kernel as plain Python.
NO_NUMBA_ENV = "ADAPTIVE_RFPT_NO_NUMBA"

if os.environ.get(NO_NUMBA_ENV, "") not in ("", "0"):
    _numba = None
else:
    import numba as _numba

#: Whether kernels are compiled (numba imported and not switched off).
NUMBA_ENABLED = _numba is not None


def kernel(func):
    """``numba.njit(cache=True)(func)``, or ``func`` itself without numba."""
    if _numba is None:
        return func
    return _numba.njit(cache=True)(func)


__all__ = ["NO_NUMBA_ENV", "NUMBA_ENABLED", "kernel"]
