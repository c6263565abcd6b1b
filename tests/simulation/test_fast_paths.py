"""The shortcuts of the control cycle give the same numbers as the plain computation.

Each shortcut is checked against what it replaces: the memo of R(q, 0, 0), the
parameter spaces' regressors, diagonal gains as vectors (bit for bit), the
Gram-Schmidt law against NumPy's indexed formulation (to rounding: BLAS sums
in another order), and the preallocated log.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from adaptive_rfpt.controllers import ErrorMetric, gram_schmidt_step
from adaptive_rfpt.controllers.gains import diagonal_or_none
from adaptive_rfpt.dynamics import BaseSpace, FullSpace, SplitGravitySpace, paper_space
from adaptive_rfpt.scenarios import get_scenario
from adaptive_rfpt.simulation import CycleLog
from adaptive_rfpt.simulation.cycle_log import log_row


def test_gravity_regressor_memo_is_exact_and_private(ur5_dyn, rng):
    model, data = ur5_dyn.model, ur5_dyn.model.createData()
    zero = np.zeros(ur5_dyn.n)
    q = rng.uniform(-1, 1, ur5_dyn.n)
    first = ur5_dyn.gravity_regressor(q)
    raw = pin.computeJointTorqueRegressor(model, data, q, zero, zero)
    np.testing.assert_array_equal(first, raw)
    first[:] = 0.0  # the caller's copy: the memo is unaffected
    again = ur5_dyn.gravity_regressor(q)
    assert np.any(again != 0.0)
    # another regressor call in between does not disturb it
    ur5_dyn.regressor(q, rng.standard_normal(ur5_dyn.n), rng.standard_normal(ur5_dyn.n))
    np.testing.assert_array_equal(ur5_dyn.gravity_regressor(q), again)
    q[0] += 0.3  # the same array changed in place: a new key
    np.testing.assert_array_equal(
        ur5_dyn.gravity_regressor(q), pin.computeJointTorqueRegressor(model, data, q, zero, zero)
    )


def test_space_regressors_equal_the_plain_assembly(cbh_dyn, ur5_dyn, rng):
    q, dq, v, a = (rng.standard_normal(3) for _ in range(4))
    split = SplitGravitySpace(cbh_dyn)
    plain_z = np.hstack([cbh_dyn.inertial_regressor(q, dq, a), cbh_dyn.gravity_regressor(q)])
    plain_y = np.hstack(
        [cbh_dyn.inertial_slotine_li_regressor(q, dq, v, a), cbh_dyn.gravity_regressor(q)]
    )
    np.testing.assert_array_equal(split.regressor(q, dq, a), plain_z)
    np.testing.assert_array_equal(split.slotine_li_regressor(q, dq, v, a), plain_y)
    paper = paper_space(cbh_dyn)
    np.testing.assert_array_equal(paper.regressor(q, dq, a), plain_z @ paper.T)

    base = BaseSpace(FullSpace(ur5_dyn))
    q, dq, a = (rng.standard_normal(6) for _ in range(3))
    Z = base.regressor(q, dq, a)
    np.testing.assert_array_equal(Z, ur5_dyn.regressor(q, dq, a)[:, base.independent])
    Z2 = base.regressor(q, dq + 1.0, a)  # a fresh array each call, not a view
    assert not np.shares_memory(Z, Z2)
    np.testing.assert_array_equal(Z, ur5_dyn.regressor(q, dq, a)[:, base.independent])


def test_diagonal_gains_as_vectors_are_exact(rng):
    n = 4
    lam = np.array([10.0, 3.3, 7.1, 0.9])
    vector_path = ErrorMetric(lam, n)
    matrix_path = ErrorMetric(lam, n)
    matrix_path.settings[0]["diagonal"] = False  # force the (n, n) products
    assert vector_path.settings[0]["diagonal"]
    xi = rng.standard_normal(n)
    vector_path.reset(xi)
    matrix_path.reset(xi)
    args = [rng.standard_normal(n) for _ in range(5)]
    a, b = vector_path.signals(*args), matrix_path.signals(*args)
    for name in ("e", "de", "S", "v", "dv", "ddq_des"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    assert diagonal_or_none(np.array([[1.0, 0.1], [0.0, 1.0]])) is None


def _gram_schmidt_indexed(Z, b, epsilon=1e-6):
    """The original formulation (indexing rows of arrays) that the fast one replaces."""
    n = Z.shape[0]
    zt, bt = np.array(Z, dtype=float), np.array(b, dtype=float)
    norms2 = np.empty(n)
    for i in range(n):
        for j in range(i):
            if norms2[j] > epsilon:
                c = (zt[i] @ zt[j]) / norms2[j]
                zt[i] -= c * zt[j]
                bt[i] -= c * bt[j]
        norms2[i] = zt[i] @ zt[i]
    return zt.T @ (bt / (norms2 + epsilon))


@pytest.mark.parametrize("shape", [(3, 5), (6, 36), (7, 43)])
def test_gram_schmidt_equals_the_indexed_formulation(rng, shape):
    n, p = shape
    for trial in range(50):
        Z, b = rng.standard_normal((n, p)), rng.standard_normal(n)
        if trial % 3 == 0:
            Z[-1] = 0.5 * Z[0] + 1e-5 * Z[1]  # nearly dependent
        if trial % 5 == 0:
            Z[1] = 0.0  # a zero row is skipped
        # the law sums in loop order, NumPy's dot products in BLAS order: equal to
        # rounding, which the nearly dependent row amplifies (its z~ has norm ~1e-5)
        rtol = 1e-6 if trial % 3 == 0 else 1e-12
        np.testing.assert_allclose(gram_schmidt_step(Z, b), _gram_schmidt_indexed(Z, b),
                                   rtol=rtol, atol=1e-12)


def test_log_preallocates_exactly_the_rows_asked_for():
    log = CycleLog(cycles=1001, every=10, n=3, p=5, chunk=16)
    assert log.t.shape == (101,) and log.theta_hat.shape == (101, 5)
    zeros = np.zeros(3)
    written = 0
    for k in range(1001):
        vectors = [np.full(3, float(k))] * 12
        if log_row(log.kernel_data, k * 1e-4, *vectors[:11], np.full(5, float(k))):
            log.flush()
        written += k % 10 == 0
    log.flush()
    assert log.rows == written == 101
    np.testing.assert_array_equal(log.joint["q"][:, 0], np.arange(0, 1001, 10))
    np.testing.assert_array_equal(log.joint["e"], 0.0)  # e = qN − q
    np.testing.assert_array_equal(log.theta_hat[:, 4], np.arange(0, 1001, 10))
    assert not log_row(log.kernel_data, 0.0, *[zeros] * 11, np.zeros(5))
    with pytest.raises(RuntimeError, match="log full"):
        for _ in range(10):
            log_row(log.kernel_data, 0.0, *[zeros] * 11, np.zeros(5))
        log.flush()
    log.record[0]["row"] = 0
    result = log.result(joint_names=["a", "b", "c"], parameter_names=list("abcde"))
    assert result.q is log.joint["q"]  # no copy when full


def test_simulation_keeps_only_the_logged_rows():
    r = get_scenario("paper-nominal").run(duration=0.01, log_every=7)
    assert len(r.t) == len(range(0, 100, 7))
    assert r.q.shape == (len(r.t), 3) and r.theta_hat.shape == (len(r.t), 5)
