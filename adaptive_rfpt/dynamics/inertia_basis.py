"""A parameter space's inertia basis ``B(q)``, ``H(q) = B(q) Θ``, stored by its non-zero blocks
(docs/method.md §9).

``B[:, j, k] = Z(q, 0, e_j)[:, k] − Z(q, 0, 0)[:, k]``. A regressor column of a
link's inertia is non-zero only in the rows of the joints that carry that link
(its support: the joints between it and the root), and an inertia matrix entry
``H_ij`` gets a link's inertia only when both joints ``i`` and ``j`` carry it. So
the slice ``B[:, :, k]`` vanishes outside ``U_k × U_k``, ``U_k`` the union of the
supports of the raw columns that column ``k`` combines (the joint's own row for an
armature column; nothing for gravity, friction and offset columns). On a tree
with many branches that is a small part of ``n × n × dim`` (tiago: 4 %, tiago_dual:
1.2 %). :class:`InertiaBasis` keeps, per column ``k``, ``U_k`` and the dense
block ``B[U_k, U_k, k]``.

The laws: :func:`inertia_basis_column` fills column ``j`` of every block from the
transposed raw R-block of ``Z(q, 0, e_j) − Z(q, 0, 0)`` (each entry the sum over
its column's non-zeros of the map in order, from 0, as
:func:`~.column_maps.assemble_columns`), :func:`sparse_model_inertia` gives
``sym(B Θ)`` (each entry summed over ``k`` in increasing order, from 0), and
:func:`scatter_inertia_basis` the dense ``B``. Outside the blocks the dense sums
only add exact zeros, so the numbers are bit for bit those of the dense
``(n, n, dim)`` arrays (only a non-finite ``Θ_k`` differs: it spoils its block's
entries only, the dense product every entry).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..kernels import kernel, named_struct, struct_values
from .column_maps import ARMATURE, ColumnMap

#: The kernels' view of an :class:`InertiaBasis`: ``rows_start`` (dim + 1,) and
#: ``rows`` (the ``U_k`` one after the other, ascending), ``values_start`` (dim + 1,)
#: and ``values`` (the blocks ``B[U_k, U_k, k]`` one after the other, row-major),
#: ``position`` (dim, n): the index of joint ``j`` in ``U_k``, −1 where absent.
InertiaBasisArrays = named_struct("InertiaBasisArrays", (
    "rows_start", "rows", "values_start", "values", "position"), __name__)


@kernel
def _new_arrays(*values):
    return InertiaBasisArrays(*values)


class InertiaBasis:
    """``B`` (n, n, dim) by its blocks ``B[U_k, U_k, k]`` (see the module docstring).

    ``column_rows``: ``U_k`` per column of the space (sequences of joint rows, any
    order; duplicates are merged). The values are filled by a space's
    ``inertia_basis_into``; :meth:`dense` gives the full array.
    """

    def __init__(self, column_rows: Sequence, n: int):
        self.n, self.dim = int(n), len(column_rows)
        rows = [np.unique(np.asarray(r, dtype=np.int64)) for r in column_rows]
        for r in rows:
            if r.size and not (0 <= r[0] and r[-1] < self.n):
                raise ValueError(f"a column's rows must be in 0..{self.n - 1}, got {r}")
        sizes = np.array([r.size for r in rows], dtype=np.int64)
        self.rows_start = np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)
        self.rows = np.concatenate([np.zeros(0, np.int64), *rows]).astype(np.int64)
        self.values_start = np.concatenate([[0], np.cumsum(sizes ** 2)]).astype(np.int64)
        self.values = np.zeros(int(self.values_start[-1]))
        self.position = np.full((self.dim, self.n), -1, dtype=np.int64)
        for k, r in enumerate(rows):
            self.position[k, r] = np.arange(r.size)
        self.kernel_data = _new_arrays(*struct_values(InertiaBasisArrays, {
            "rows_start": self.rows_start, "rows": self.rows,
            "values_start": self.values_start, "values": self.values,
            "position": self.position}))

    @classmethod
    def for_map(cls, column_map: ColumnMap, raw_rows: Sequence) -> InertiaBasis:
        """The layout of a space with map ``column_map`` whose raw R-block column ``c``
        is non-zero in the rows ``raw_rows[c]`` only."""
        U: list[list[int]] = [[] for _ in range(column_map.dim)]
        g_end = column_map.r_width + column_map.g_width
        for nz in column_map.nonzeros:
            k, c = int(nz["column"]), int(nz["raw"])
            if c < column_map.r_width:
                U[k].extend(int(i) for i in raw_rows[c])
            elif c >= g_end:  # the X-block: only an armature column has inertia
                x = column_map.extras[c - g_end]
                if x["kind"] == ARMATURE:
                    U[k].append(int(x["joint"]))
        return cls(U, column_map.n)

    @property
    def stored(self) -> int:
        """How many entries of ``B`` the blocks hold."""
        return int(self.values.size)

    def dense(self) -> np.ndarray:
        """The full ``B``, shape (n, n, dim)."""
        out = np.empty((self.n, self.n, self.dim))
        scatter_inertia_basis(self.kernel_data, out)
        return out

    def __repr__(self) -> str:
        return (f"InertiaBasis(n={self.n}, dim={self.dim}, {self.stored} of "
                f"{self.n * self.n * self.dim} entries stored)")


@kernel
def inertia_basis_column(rows_start, rows, values_start, values, position, nonzeros,
                         column_start, extras, r_width, g_width, rawT, j):
    """Column ``j`` of every block: ``B[i, j, k]`` for ``i`` in ``U_k`` from ``rawT``
    (r_width, n), the R-block of ``Z(q, 0, e_j) − Z(q, 0, 0)`` transposed; the
    G-block adds nothing, the X-block the armature of joint ``j`` (1 in its row).
    The basis comes as the arrays of :data:`InertiaBasisArrays` (plain arrays: a
    call from Python keeps nothing); ``column_start`` (dim + 1,): where each
    column's non-zeros of the map begin."""
    g_end = r_width + g_width
    for k in range(position.shape[0]):
        b = position[k, j]
        if b < 0:
            continue
        r0 = rows_start[k]
        m = rows_start[k + 1] - r0
        v0 = values_start[k]
        for a in range(m):
            i = rows[r0 + a]
            acc = 0.0
            for t in range(column_start[k], column_start[k + 1]):
                nz = nonzeros[t]
                c = nz["raw"]
                value = nz["value"]
                if c < r_width:
                    acc += rawT[c, i] * value
                elif c < g_end:
                    acc += 0.0 * value
                else:
                    x = extras[c - g_end]
                    unit = x["kind"] == ARMATURE and x["joint"] == j and i == j
                    acc += (1.0 if unit else 0.0) * value
            values[v0 + a * m + b] = acc


@kernel
def sparse_model_inertia(basis, theta, H):
    """``H = sym(B Θ)`` (n, n), symmetrised ``½(A + Aᵀ)``; ``theta`` (dim,)."""
    rows_start, rows, values_start, values = (basis.rows_start, basis.rows,
                                              basis.values_start, basis.values)
    n = H.shape[0]
    for i in range(n):
        for j in range(n):
            H[i, j] = 0.0
    for k in range(theta.shape[0]):
        r0 = rows_start[k]
        m = rows_start[k + 1] - r0
        v0 = values_start[k]
        t = theta[k]
        for a in range(m):
            i = rows[r0 + a]
            for b in range(m):
                H[i, rows[r0 + b]] += values[v0 + a * m + b] * t
    for i in range(n):
        for j in range(i):
            s = 0.5 * (H[i, j] + H[j, i])
            H[i, j] = s
            H[j, i] = s


@kernel
def scatter_inertia_basis(basis, out):
    """The dense ``B`` into ``out`` (n, n, dim): the blocks, zeros elsewhere."""
    rows_start, rows, values_start, values = (basis.rows_start, basis.rows,
                                              basis.values_start, basis.values)
    n, _, dim = out.shape
    for i in range(n):
        for j in range(n):
            for k in range(dim):
                out[i, j, k] = 0.0
    for k in range(dim):
        r0 = rows_start[k]
        m = rows_start[k + 1] - r0
        v0 = values_start[k]
        for a in range(m):
            for b in range(m):
                out[rows[r0 + a], rows[r0 + b], k] = values[v0 + a * m + b]


def column_starts(column_map: ColumnMap) -> np.ndarray:
    """Where each column's non-zeros begin in ``column_map.nonzeros``, shape (dim + 1,)."""
    return np.searchsorted(column_map.nonzeros["column"],
                           np.arange(column_map.dim + 1)).astype(np.int64)


__all__ = [
    "InertiaBasis",
    "InertiaBasisArrays",
    "column_starts",
    "inertia_basis_column",
    "scatter_inertia_basis",
    "sparse_model_inertia",
]
