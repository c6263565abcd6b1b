"""The raw regressor blocks of a parameter space and their column map (docs/method.md §3-4).

A :class:`RegressorTerms` object is how every parameter space computes its
regressors: a method fills its persistent raw blocks ``P, M, G`` (arrays it
owns, valid until its next call), and the assembly laws of
:mod:`.column_maps` turn them into ``Y`` or ``Z`` with the space's
:class:`~.column_maps.ColumnMap`. The compiled control cycle calls the block
methods between its kernels and assembles inside them; the spaces' own
``*_into`` methods do the same in one call. Blocks are Fortran-ordered
float64 arrays, so one compilation of the assembly serves every space.

- :class:`PinocchioTerms`: the joint-torque regressor ``R`` of a Pinocchio
  model (on the gravity-free copy ``R0`` for split-gravity maps). Each block
  has its own ``pinocchio.Data``, so no other call overwrites it.
- :class:`DirectTerms`: a space with a closed-form regressor; the R-block is
  that regressor (``M`` the identity, the ``M`` block zero).

The composite law's prediction (docs/method.md §18) has a block of its own
(:meth:`RegressorTerms.prediction_blocks`): the R-block of ``Z`` at the previous
cycle's state with the velocity's forward difference as acceleration (its
G-block is the previous cycle's torque G-block, which the law keeps).
"""

from __future__ import annotations

from collections.abc import Callable
from functools import partial

import numpy as np
import pinocchio as pin

from ..kernels import specialise
from .column_maps import ColumnMap
from .inertia_basis import InertiaBasis, column_starts, inertia_basis_column


class RegressorTerms:
    """Raw blocks ``P`` (n, r_width), ``M`` (n, r_width), ``G`` (n, g_width) and work
    arrays for one column map.

    After :meth:`slotine_li_blocks` the Slotine-Li regressor's R-block is
    ``P − M``; after :meth:`response_blocks` the regressor's R-block is ``P``;
    ``G`` is the G-block of both (``PT, MT, GT``: the same buffers transposed).
    ``extras`` is this object's copy of the map's X-block table (the assembly
    writes its values); ``plus``/``minus`` hold polarization velocities for
    the spaces' own ``slotine_li_regressor_into``.
    """

    column_map: ColumnMap
    P: np.ndarray
    M: np.ndarray
    G: np.ndarray

    def _allocate_work(self) -> None:
        cmap = self.column_map
        self.PT, self.MT, self.GT = self.P.T, self.M.T, self.G.T
        self.extras = cmap.extras.copy()
        self.plus = np.zeros(cmap.n)
        self.minus = np.zeros(cmap.n)
        self.column_start = column_starts(cmap)

    def prediction_arrays(self) -> tuple:
        """``(PreviousT,)`` (r_width, n): the transposed prediction block the composite
        law assembles (allocated by the first call)."""
        if not hasattr(self, "Previous"):
            zero = np.zeros(self.column_map.n)
            self.prediction_blocks(zero, zero, zero)
        return (self.PreviousT,)

    @property
    def arrays(self) -> tuple:
        """``(nonzeros, extras, PT, MT, GT)``: what the assembly laws take."""
        return (self.column_map.nonzeros, self.extras, self.PT, self.MT, self.GT)

    def slotine_li_blocks(self, q, dq, v, a, plus, minus) -> None:
        """Fill the blocks of ``Y(q, dq, v, a)``; ``plus, minus`` must hold
        :func:`~.column_maps.polarization_velocities` of ``dq, v``."""
        raise NotImplementedError

    def response_blocks(self, q, dq, ddq, *, gravity: bool = True) -> None:
        """Fill the blocks of ``Z(q, dq, ddq)``; ``gravity=False`` keeps ``G`` from the
        previous call (the caller guarantees it was at the same ``q``)."""
        raise NotImplementedError

    def raw_rows(self) -> list[np.ndarray]:
        """Per raw R-block column, the rows (joints) where it can be non-zero."""
        raise NotImplementedError

    def new_inertia_basis(self) -> InertiaBasis:
        """An :class:`~.inertia_basis.InertiaBasis` laid out for this map (values zero)."""
        cmap = self.column_map
        if self.__dict__.get("_raw_rows") is None:
            self._raw_rows = self.raw_rows()
        basis = InertiaBasis.for_map(cmap, self._raw_rows)
        if self.__dict__.get("_column_kernel") is None:  # compiled once, before any loop
            self._column_kernel = specialise(inertia_basis_column, (
                basis.rows_start, basis.rows, basis.values_start, basis.values, basis.position,
                cmap.nonzeros, self.column_start, cmap.extras, cmap.r_width, cmap.g_width,
                np.zeros((cmap.r_width, cmap.n)), 0))
        return basis

    def inertia_basis_into(self, q, basis: InertiaBasis) -> None:
        """The inertia basis at ``q`` into ``basis`` (from :meth:`new_inertia_basis`)."""
        raise NotImplementedError

    def _inertia_column(self, basis: InertiaBasis, rawT, j: int) -> None:
        cmap = self.column_map
        self._column_kernel(basis.rows_start, basis.rows, basis.values_start, basis.values,
                            basis.position, cmap.nonzeros, self.column_start, cmap.extras,
                            cmap.r_width, cmap.g_width, rawT, j)

    def prediction_blocks(self, q, dq, ddq) -> None:
        """Fill the prediction block ``Previous`` (n, r_width; ``PreviousT`` its
        transpose, docs/method.md §18): the R-block of ``Z(q, dq, ddq)`` at the previous
        cycle's state, on the gravity-free model for a split-gravity map (whose G-block
        is the previous cycle's torque G-block)."""
        raise NotImplementedError

    def prediction_call(self, q, dq, ddq) -> Callable[[], None]:
        """:meth:`prediction_blocks` bound to these arrays (read at each call)."""
        return partial(self.prediction_blocks, q, dq, ddq)

    # Bound forms for a loop that calls them every cycle with the same arrays.
    def slotine_li_call(self, q, dq, v, a, plus, minus) -> Callable[[], None]:
        """:meth:`slotine_li_blocks` bound to these arrays (read at each call)."""
        return partial(self.slotine_li_blocks, q, dq, v, a, plus, minus)

    def response_call(self, q, dq, ddq, *, gravity: bool = True) -> Callable[[], None]:
        """:meth:`response_blocks` bound to these arrays (read at each call)."""
        return partial(self.response_blocks, q, dq, ddq, gravity=gravity)


class PinocchioTerms(RegressorTerms):
    """Blocks from ``pinocchio.computeJointTorqueRegressor`` (see the module docstring)."""

    def __init__(self, model, column_map: ColumnMap):
        n = model.nv
        if column_map.n != n or column_map.r_width != 10 * (model.njoints - 1):
            raise ValueError(f"{column_map} does not fit a model with {n} joints")
        self.column_map = column_map
        self.split = column_map.g_width > 0
        self.model = model
        self.model_no_gravity = model.copy()
        self.model_no_gravity.gravity.linear = np.zeros(3)
        p_model = self.model_no_gravity if self.split else model
        self._p = (p_model, p_model.createData())
        self._m = (self.model_no_gravity, self.model_no_gravity.createData())
        self._g = (model, model.createData())
        self._i = (self.model_no_gravity, self.model_no_gravity.createData())
        self.P = _regressor_buffer(self._p[1], n)
        self.M = _regressor_buffer(self._m[1], n)
        self.G = _regressor_buffer(self._g[1], n) if self.split else np.zeros((n, 0), order="F")
        self._inertia = _regressor_buffer(self._i[1], n)
        self._zero = np.zeros(n)
        self._unit = np.eye(n)
        self._allocate_work()
        self._prediction = None  # the Data of the prediction block, made when first used

    def _prediction_data(self) -> tuple:
        if self._prediction is None:
            self._prediction = (self._p[0], self._p[0].createData())
            # The block is a view of its Data's regressor buffer.
            self.Previous = _regressor_buffer(self._prediction[1], self.column_map.n)
            self.PreviousT = self.Previous.T
        return self._prediction

    def prediction_blocks(self, q, dq, ddq) -> None:
        self.prediction_call(q, dq, ddq)()

    def prediction_call(self, q, dq, ddq) -> Callable[[], None]:
        return partial(pin.computeJointTorqueRegressor, *self._prediction_data(), q, dq, ddq)

    def slotine_li_blocks(self, q, dq, v, a, plus, minus) -> None:
        regressor = pin.computeJointTorqueRegressor
        regressor(*self._p, q, plus, a)
        regressor(*self._m, q, minus, self._zero)
        if self.split:
            regressor(*self._g, q, self._zero, self._zero)

    def response_blocks(self, q, dq, ddq, *, gravity: bool = True) -> None:
        pin.computeJointTorqueRegressor(*self._p, q, dq, ddq)
        if self.split and gravity:
            pin.computeJointTorqueRegressor(*self._g, q, self._zero, self._zero)

    def slotine_li_call(self, q, dq, v, a, plus, minus) -> Callable[[], None]:
        R = pin.computeJointTorqueRegressor
        p = partial(R, *self._p, q, plus, a)
        m = partial(R, *self._m, q, minus, self._zero)
        if not self.split:
            def call():
                p()
                m()
            return call
        g = partial(R, *self._g, q, self._zero, self._zero)

        def call_split():
            p()
            m()
            g()
        return call_split

    def response_call(self, q, dq, ddq, *, gravity: bool = True) -> Callable[[], None]:
        R = pin.computeJointTorqueRegressor
        p = partial(R, *self._p, q, dq, ddq)
        if not (self.split and gravity):
            return p
        g = partial(R, *self._g, q, self._zero, self._zero)

        def call():
            p()
            g()
        return call

    def raw_rows(self) -> list[np.ndarray]:
        # Column c belongs to the link of joint c // 10 + 1: non-zero in the rows of
        # the joints that carry it (its support), as Pinocchio's regressor fills them.
        model = self.model
        dofs = [np.arange(j.idx_v, j.idx_v + j.nv) for j in model.joints]
        per_joint = [np.concatenate([dofs[a] for a in model.supports[joint] if a > 0])
                     for joint in range(1, model.njoints)]
        return [per_joint[c // 10] for c in range(self.column_map.r_width)]

    def inertia_basis_into(self, q, basis: InertiaBasis) -> None:
        # R0(q, 0, e_j) is the inertial part exactly (no gravity to subtract).
        regressor = pin.computeJointTorqueRegressor
        (model, data), zero, rawT = self._i, self._zero, self._inertia.T
        for j, unit in enumerate(self._unit):
            regressor(model, data, q, zero, unit)
            self._inertia_column(basis, rawT, j)


def _regressor_buffer(data, n: int) -> np.ndarray:
    """The persistent (n, 10 n) view of ``data.jointTorqueRegressor`` (Fortran order).

    Pinocchio writes every regressor call into this buffer (and returns a copy);
    for a one-joint model NumPy sees it as a vector, reshaped here to one row.
    """
    view = data.jointTorqueRegressor
    return view.reshape(n, -1) if view.ndim == 1 else view


class DirectTerms(RegressorTerms):
    """Blocks of a space whose ``regressor`` and ``slotine_li_regressor`` are its own
    (a closed form): the R-block is that regressor, the map the identity."""

    def __init__(self, space):
        n, dim = space.dynamics.n, space.dim
        self.space = space
        self.column_map = ColumnMap(np.eye(dim), n=n, r_width=dim)
        self.P = np.zeros((n, dim), order="F")
        self.M = np.zeros((n, dim), order="F")  # stays zero: P − M == P
        self.G = np.zeros((n, 0), order="F")
        self._zero = np.zeros(n)
        self._unit = np.eye(n)
        self._allocate_work()

    def slotine_li_blocks(self, q, dq, v, a, plus, minus) -> None:
        self.P[:] = self.space.slotine_li_regressor(q, dq, v, a)

    def response_blocks(self, q, dq, ddq, *, gravity: bool = True) -> None:
        self.P[:] = self.space.regressor(q, dq, ddq)

    def raw_rows(self) -> list[np.ndarray]:
        rows = np.arange(self.column_map.n)  # a closed form: no structure known
        return [rows] * self.column_map.r_width

    def inertia_basis_into(self, q, basis: InertiaBasis) -> None:
        space, zero = self.space, self._zero
        z0 = space.regressor(q, zero, zero)
        for j in range(self.column_map.n):
            rawT = np.ascontiguousarray((space.regressor(q, zero, self._unit[j]) - z0).T)
            self._inertia_column(basis, rawT, j)

    def prediction_blocks(self, q, dq, ddq) -> None:
        if not hasattr(self, "Previous"):
            self.Previous = np.zeros((self.column_map.n, self.column_map.r_width), order="F")
            self.PreviousT = self.Previous.T
        self.Previous[:] = self.space.regressor(q, dq, ddq)


__all__ = ["DirectTerms", "PinocchioTerms", "RegressorTerms"]
