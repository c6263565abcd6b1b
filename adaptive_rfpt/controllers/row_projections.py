"""The Gram-Schmidt step of the geometric tuning on rows, four rows at a time (docs/method.md §8).

:func:`~.tuning.gram_schmidt_projection` takes every row ``z_i`` of ``Z`` (n, p)
through the projections on the finished rows ``z~_j``, ``j < i``, in order:
``z_i −= (z_i · z~_j / ‖z~_j‖²) z~_j``, ``b_i`` alongside. A row's projections
only read finished rows, so four rows can take the same projection on
``z~_j`` in one pass over its ``p`` entries (:func:`project_four_rows`):
``z~_j`` is read once for four rows, and the four dot products are four
independent sums, which the processor runs side by side instead of waiting
for each addition of one sum. Each row's dot product is still summed over
``k = 0 .. p−1`` in order, and each row still sees its projections in the
order ``j = 0, 1, ..``: the numbers are bit for bit those of one row at a
time (:func:`project_row`). :func:`rows_times` (``A x``) runs four rows' sums side
by side the same way.
"""

from __future__ import annotations

from ..kernels import kernel


@kernel
def project_row(Z, b, i, j, nj):
    """Row ``i`` of ``Z`` (n, p) and ``b[i]`` minus their projection on row ``j``
    (``nj = ‖z_j‖²``): ``c = z_i · z_j / nj``, ``z_i −= c z_j``, ``b_i −= c b_j``."""
    p = Z.shape[1]
    zi, zj = Z[i], Z[j]
    d = 0.0
    for k in range(p):
        d += zi[k] * zj[k]
    c = d / nj
    for k in range(p):
        zi[k] -= c * zj[k]
    b[i] -= c * b[j]


@kernel
def four_dots(a0, a1, a2, a3, x):
    """``(a0 · x, a1 · x, a2 · x, a3 · x)``, each summed over ``k`` in order from 0,
    the four sums side by side in one pass over ``x`` (all of length ``x.size``)."""
    d0 = 0.0
    d1 = 0.0
    d2 = 0.0
    d3 = 0.0
    for k in range(x.shape[0]):
        xk = x[k]
        d0 += a0[k] * xk
        d1 += a1[k] * xk
        d2 += a2[k] * xk
        d3 += a3[k] * xk
    return d0, d1, d2, d3


@kernel
def project_four_rows(Z, b, i, j, nj):
    """:func:`project_row` of rows ``i .. i+3`` on row ``j`` (not among them), in one
    pass over the columns: the same numbers as four calls."""
    p = Z.shape[1]
    z0, z1, z2, z3, zj = Z[i], Z[i + 1], Z[i + 2], Z[i + 3], Z[j]
    d0, d1, d2, d3 = four_dots(z0, z1, z2, z3, zj)
    c0, c1, c2, c3 = d0 / nj, d1 / nj, d2 / nj, d3 / nj
    for k in range(p):
        x = zj[k]
        z0[k] -= c0 * x
        z1[k] -= c1 * x
        z2[k] -= c2 * x
        z3[k] -= c3 * x
    bj = b[j]
    b[i] -= c0 * bj
    b[i + 1] -= c1 * bj
    b[i + 2] -= c2 * bj
    b[i + 3] -= c3 * bj


@kernel
def orthogonalise_rows(Z, b, epsilon, norms2):
    """Gram-Schmidt of the rows of ``Z`` (n, p) in place, ``b`` (n,) carried along;
    ``norms2[i] = ‖z~_i‖²``. A row ``j`` with ``norms2[j] <= epsilon`` is not
    projected on (its direction is numerically absent)."""
    n = Z.shape[0]
    p = Z.shape[1]
    for i0 in range(0, n, 4):
        i1 = min(n, i0 + 4)
        for j in range(i0):  # the finished rows, on the block's rows together
            nj = norms2[j]
            if nj > epsilon:
                if i1 - i0 == 4:
                    project_four_rows(Z, b, i0, j, nj)
                else:
                    for i in range(i0, i1):
                        project_row(Z, b, i, j, nj)
        for i in range(i0, i1):  # then within the block, one row at a time
            for j in range(i0, i):
                nj = norms2[j]
                if nj > epsilon:
                    project_row(Z, b, i, j, nj)
            zi = Z[i]
            d = 0.0
            for k in range(p):
                d += zi[k] * zi[k]
            norms2[i] = d


@kernel
def rows_times(A, x, out):
    """``out = A x`` for ``A`` (n, p), ``x`` (p,): each ``out[i]`` summed over ``k`` in
    order from 0, four rows in one pass over ``x`` (four independent sums side by
    side; the numbers of one row at a time)."""
    n, p = A.shape
    i = 0
    while i + 4 <= n:
        out[i], out[i + 1], out[i + 2], out[i + 3] = four_dots(A[i], A[i + 1], A[i + 2],
                                                             A[i + 3], x)
        i += 4
    while i < n:
        ai = A[i]
        d = 0.0
        for k in range(p):
            d += ai[k] * x[k]
        out[i] = d
        i += 1


__all__ = ["four_dots", "orthogonalise_rows", "project_four_rows", "project_row", "rows_times"]
