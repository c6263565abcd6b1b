"""Validation of controller gains given as scalars, per-joint vectors or matrices."""

from __future__ import annotations

import numpy as np

from ..errors import InputError


class GainError(InputError):
    """A gain has the wrong shape or value; the message names the gain."""


def gain_matrix(value, n: int, name: str, *, positive_definite: bool = True,
                entries: str = "one per joint") -> np.ndarray:
    """An (n, n) gain from a scalar (``value * I``), a vector (diagonal) or a matrix.

    ``entries`` says what the ``n`` entries of a vector are (the error messages).
    With ``positive_definite`` the matrix must be symmetric positive definite
    (its symmetric part for non-symmetric matrices).
    """
    arr = np.asarray(value, dtype=float)
    if not np.all(np.isfinite(arr)):
        raise GainError(f"gain {name} must be finite, got {value!r}")
    if arr.ndim == 0:
        M = float(arr) * np.eye(n)
    elif arr.ndim == 1:
        if arr.shape != (n,):
            raise GainError(
                f"gain {name} as a vector needs {n} entries ({entries}), got {arr.size}"
            )
        M = np.diag(arr)
    elif arr.shape == (n, n):
        M = arr.copy()
    else:
        raise GainError(
            f"gain {name} must be a scalar, a {n}-vector or a {n}x{n} matrix, got {arr.shape}"
        )
    if positive_definite and n:
        eig = np.linalg.eigvalsh(0.5 * (M + M.T))
        if eig.min() <= 0.0:
            raise GainError(
                f"gain {name} must be positive definite (positive scalars/entries), "
                f"its smallest eigenvalue is {eig.min():.6g}"
            )
    return M


def diagonal_or_none(M: np.ndarray) -> np.ndarray | None:
    """The diagonal of ``M`` (a copy) when ``M`` is diagonal, else None.

    For a diagonal ``M``, ``M @ x`` equals ``d * x`` bit for bit (the other
    terms are exact zeros), so callers may use the cheaper vector product.
    """
    d = np.diag(M).copy()
    return d if np.array_equal(M, np.diag(d)) else None


def positive_scalar(value, name: str, *, allow_zero: bool = False) -> float:
    """A finite positive scalar (or non-negative with ``allow_zero``)."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise GainError(f"{name} must be a number, got {value!r}") from None
    if not np.isfinite(x) or x < 0.0 or (x == 0.0 and not allow_zero):
        bound = ">= 0" if allow_zero else "> 0"
        raise GainError(f"{name} must be finite and {bound}, got {value!r}")
    return x


def finite_scalar(value, name: str, *, nonzero: bool = False) -> float:
    """A finite scalar (non-zero with ``nonzero``)."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise GainError(f"{name} must be a number, got {value!r}") from None
    if not np.isfinite(x) or (nonzero and x == 0.0):
        raise GainError(f"{name} must be finite{' and non-zero' if nonzero else ''}, got {value!r}")
    return x
