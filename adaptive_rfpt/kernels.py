"""Compilation of the package's numerical laws (layer 0: imports nothing of the package).

Every law of the control cycle is written once, as a function over explicit
arrays and scalar records in the subset of Python that numba compiles.
:func:`kernel` compiles such a function with ``numba.njit(cache=True)`` (the
machine code goes to numba's on-disk cache, so only the first run of a new
installation pays for compiling). With the environment variable
``ADAPTIVE_RFPT_NO_NUMBA=1`` numba is not imported and the same functions run
as plain Python: slow, for debugging, and bit for bit the same numbers.

Scalar settings and state live in *records*: NumPy structured arrays of shape
(1,) with a fixed dtype (:func:`record`), read and written as ``rec[0]['name']``
in both modes. Arrays of any shape are passed as they are, so one compilation
serves every robot size.

:func:`specialise` returns the compiled entry point of a kernel for the types
of given arguments: calling it skips numba's per-call type dispatch (about
0.05 µs per argument), which matters in a loop that calls a few kernels per
control cycle with the same buffers every time.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence

import numpy as np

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
    return _numba.njit(cache=True, inline="always")(func)


def record(dtype: np.dtype) -> np.ndarray:
    """A zeroed scalar record of ``dtype``: a structured array of shape (1,)."""
    return np.zeros(1, dtype=dtype)


def as_array(x) -> np.ndarray:
    """``x`` as a C-contiguous float64 array (the type kernels are compiled for; no
    copy when it already is one)."""
    return np.ascontiguousarray(x, dtype=np.float64)


def specialise(func: Callable, args: Sequence) -> Callable:
    """``func`` compiled for the types of ``args``, as a callable that skips type dispatch.

    The result must only be called with arguments of exactly those types (the
    same buffers, or arrays of the same dtype, dimension and layout): it does
    not check them. Without numba (or for a function that is not a kernel)
    it is ``func`` itself.
    """
    if _numba is None or not hasattr(func, "typeof_pyval"):
        return func
    signature = tuple(func.typeof_pyval(a) for a in args)
    try:
        return func.compile(signature)
    except Exception:  # pragma: no cover - numba internals changed: dispatch as usual
        return func


__all__ = ["NO_NUMBA_ENV", "NUMBA_ENABLED", "as_array", "kernel", "record", "specialise"]
