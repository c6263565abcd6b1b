"""A parameter space's columns as a fixed sparse map of raw regressor columns (docs/method.md §4).

Every regressor of a space is ``[R-block | G-block | X-block] · M``:

- R-block: the dynamics' own regressor columns (Pinocchio's joint-torque
  regressor, 10 per joint; for split-gravity spaces on the gravity-free model;
  for a closed-form space its own regressor, with ``M`` the identity);
- G-block: ``R(q, 0, 0)`` (split-gravity spaces only);
- X-block: optional per-joint extra columns ``(joint, kind)`` with kind in
  :data:`EXTRA_KINDS`, non-zero in row ``joint`` only: in the Slotine-Li
  regressor ``Y(q, dq, v, a)`` armature ``a_j``, viscous ``v_j``, coulomb
  ``σ(dq_j)``, offset 1; in ``Z(q, dq, ddq)`` armature ``ddq_j``, viscous
  ``dq_j``, coulomb ``σ(dq_j)``, offset 1, with the smooth sign
  ``σ(x) = tanh(x / scale)``.

:class:`ColumnMap` holds the non-zeros of ``M`` by column; the assembly laws
below build a regressor from the raw blocks in one pass. The Slotine-Li
R-block is ``P − M_`` with ``P = R'(q, ½(dq + v), a)`` and
``M_ = R0(q, ½(dq − v), 0)``, the polarization of docs/method.md §3
(:func:`polarization_velocities`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from ..kernels import kernel

#: Kinds of extra (X-block) columns.
EXTRA_KINDS = ("armature", "viscous", "coulomb", "offset")
ARMATURE, VISCOUS, COULOMB, OFFSET = range(4)
#: Default velocity scale of the Coulomb column's smooth sign [rad/s or m/s].
COULOMB_SCALE = 1e-3

#: One non-zero of ``M``: the space's ``column``, the ``raw`` column (the row of
#: ``M``) and the ``value``.
NONZERO = np.dtype([("column", np.int64), ("raw", np.int64), ("value", np.float64)])
#: One extra column: its joint, kind (index into :data:`EXTRA_KINDS`), Coulomb
#: scale and ``value`` (the assembly's work: its entry in the joint's row).
EXTRA = np.dtype([("joint", np.int64), ("kind", np.int64), ("scale", np.float64),
                  ("value", np.float64)])


class ColumnMap:
    """``M`` of shape (raw width, dim) as its non-zeros, column by column.

    ``matrix``: dense ``M`` over the raw columns ``[R (r_width) | G (g_width) |
    X (one per extra)]``; ``extras``: ``(joint, kind)`` or ``(joint, kind,
    scale)`` per X column (kind a name of :data:`EXTRA_KINDS`). Arrays for the
    kernels: ``nonzeros`` (nnz,) :data:`NONZERO` by increasing column, then raw
    column; ``extras`` (x_width,) :data:`EXTRA`.
    """

    def __init__(self, matrix, *, n: int, r_width: int, g_width: int = 0,
                 extras: Sequence = ()):
        M = np.asarray(matrix, dtype=float)
        self.n, self.r_width, self.g_width = int(n), int(r_width), int(g_width)
        table = np.zeros(len(extras), dtype=EXTRA)
        for m, spec in enumerate(extras):
            joint, kind = spec[0], spec[1]
            scale = spec[2] if len(spec) > 2 else COULOMB_SCALE
            if kind not in EXTRA_KINDS:
                raise ValueError(f"extra column kind {kind!r}: choose one of {EXTRA_KINDS}")
            if not 0 <= int(joint) < self.n:
                raise ValueError(f"extra column joint {joint} must be in 0..{self.n - 1}")
            if not (math.isfinite(scale) and scale > 0.0):
                raise ValueError(f"extra column scale must be finite and > 0, got {scale!r}")
            table[m] = (int(joint), EXTRA_KINDS.index(kind), float(scale), 0.0)
        self.extras = table
        self.x_width = len(table)
        raw_width = self.r_width + self.g_width + self.x_width
        if M.ndim != 2 or M.shape[0] != raw_width:
            raise ValueError(f"the map needs {raw_width} rows (raw columns), got shape {M.shape}")
        self.dim = M.shape[1]
        entries = [(j, int(i), float(M[i, j])) for j in range(self.dim)
                   for i in np.flatnonzero(M[:, j])]
        self.nonzeros = np.array(entries, dtype=NONZERO)

    def matrix(self) -> np.ndarray:
        """The dense ``M``, shape (raw width, dim)."""
        M = np.zeros((self.r_width + self.g_width + self.x_width, self.dim))
        M[self.nonzeros["raw"], self.nonzeros["column"]] = self.nonzeros["value"]
        return M

    def _extra_specs(self) -> list[tuple[int, str, float]]:
        return [(int(x["joint"]), EXTRA_KINDS[int(x["kind"])], float(x["scale"]))
                for x in self.extras]

    def select(self, columns) -> ColumnMap:
        """The map of the columns ``columns`` (a base space's independent columns)."""
        return ColumnMap(self.matrix()[:, np.asarray(columns, dtype=int)], n=self.n,
                         r_width=self.r_width, g_width=self.g_width, extras=self._extra_specs())

    def compose(self, T: np.ndarray) -> ColumnMap:
        """The map of a linear space ``Θ = T p`` over this one: ``M T``."""
        return ColumnMap(self.matrix() @ np.asarray(T, dtype=float), n=self.n,
                         r_width=self.r_width, g_width=self.g_width, extras=self._extra_specs())

    def augment(self, extras: Sequence) -> ColumnMap:
        """This map with one column per extra ``(joint, kind[, scale])`` appended: each
        new column is its own new X-block raw column (the map's identity there)."""
        M, k = self.matrix(), len(extras)
        out = np.zeros((M.shape[0] + k, self.dim + k))
        out[:M.shape[0], :self.dim] = M
        out[M.shape[0]:, self.dim:] = np.eye(k)
        return ColumnMap(out, n=self.n, r_width=self.r_width, g_width=self.g_width,
                         extras=[*self._extra_specs(), *extras])

    def __repr__(self) -> str:
        return (f"ColumnMap(n={self.n}, dim={self.dim}, R {self.r_width}, G {self.g_width}, "
                f"X {self.x_width}, {len(self.nonzeros)} non-zeros)")


# -- the laws ---------------------------------------------------------------------------


@kernel
def polarization_velocities(dq, v, plus, minus):
    """``plus = ½(dq + v)``, ``minus = ½(dq − v)``: where Pinocchio's regressor is
    evaluated for the Slotine-Li regressor (docs/method.md §3). Shapes (n,)."""
    for i in range(dq.shape[0]):
        plus[i] = 0.5 * (dq[i] + v[i])
        minus[i] = 0.5 * (dq[i] - v[i])


@kernel
def extra_values(extras, dq, velocity, acceleration):
    """The X-block's values in their joint's row into ``extras['value']``: armature
    ``acceleration_j``, viscous ``velocity_j``, coulomb ``tanh(dq_j / scale)``,
    offset 1."""
    for m in range(extras.shape[0]):
        x = extras[m]
        j = x["joint"]
        kind = x["kind"]
        if kind == ARMATURE:
            x["value"] = acceleration[j]
        elif kind == VISCOUS:
            x["value"] = velocity[j]
        elif kind == COULOMB:
            x["value"] = math.tanh(dq[j] / x["scale"])
        else:
            x["value"] = 1.0


@kernel
def assemble_columns(nonzeros, extras, PT, MT, GT, subtract, out):
    """``out = [P (− M if subtract) | G | X] · map``, shape (n, dim), with the X values
    of :func:`extra_values` (column m non-zero in row ``extras[m]['joint']`` only).

    The raw blocks come transposed: ``PT``, ``MT`` (r_width, n), ``GT``
    (g_width, n). Each entry is the sum over its column's non-zeros in order,
    from 0.
    """
    n = out.shape[0]
    r_width = PT.shape[0]
    g_end = r_width + GT.shape[0]
    for i in range(n):
        for j in range(out.shape[1]):
            out[i, j] = 0.0
    for m in range(nonzeros.shape[0]):
        nz = nonzeros[m]
        j = nz["column"]
        c = nz["raw"]
        value = nz["value"]
        if c < r_width:
            if subtract:
                for i in range(n):
                    out[i, j] += (PT[c, i] - MT[c, i]) * value
            else:
                for i in range(n):
                    out[i, j] += PT[c, i] * value
        elif c < g_end:
            for i in range(n):
                out[i, j] += GT[c - r_width, i] * value
        else:
            x = extras[c - g_end]
            for i in range(n):
                out[i, j] += (x["value"] if x["joint"] == i else 0.0) * value


@kernel
def assemble_slotine_li(nonzeros, extras, PT, MT, GT, dq, v, a, out):
    """``Y(q, dq, v, a)`` from the raw blocks of ``slotine_li_blocks`` (R-block ``P − M``)."""
    extra_values(extras, dq, v, a)
    assemble_columns(nonzeros, extras, PT, MT, GT, True, out)


@kernel
def assemble_regressor(nonzeros, extras, PT, GT, dq, ddq, out):
    """``Z(q, dq, ddq)`` from the raw blocks of ``response_blocks`` (R-block ``P``)."""
    extra_values(extras, dq, dq, ddq)
    assemble_columns(nonzeros, extras, PT, PT, GT, False, out)


__all__ = [
    "ARMATURE",
    "COULOMB",
    "COULOMB_SCALE",
    "EXTRA",
    "EXTRA_KINDS",
    "NONZERO",
    "OFFSET",
    "VISCOUS",
    "ColumnMap",
    "assemble_columns",
    "assemble_regressor",
    "assemble_slotine_li",
    "extra_values",
    "polarization_velocities",
]
