"""The closed-form paper model (paper eq. 10, docs/method.md §2).

Checked against the paper's H, C, g and Z typed again here in paper order, and
against the URDF model (Pinocchio) at many random states.
"""

from __future__ import annotations

import numpy as np
import pytest

from adaptive_rfpt.dynamics import (
    PAPER_PARAMETER_NAMES,
    CartBeamHamperDynamics,
    Dynamics,
    RigidBodyDynamics,
    SingularInertiaError,
)
from adaptive_rfpt.robots import (
    JOINT_NAMES,
    PAPER_APPROXIMATE,
    PAPER_TRUE,
    CartBeamHamperParameters,
    load_robot,
)

N_STATES = 120
#: q_paper = q_model[P] for model order (cart, beam, hamper), typed independently.
P = np.array([1, 2, 0])


def to_model_vector(x_paper):
    x = np.empty_like(x_paper)
    x[P] = x_paper
    return x


def to_model_matrix(A_paper):
    A = np.empty_like(A_paper)
    A[np.ix_(P, P)] = A_paper
    return A


def to_model_rows(Z_paper):
    Z = np.empty_like(Z_paper)
    Z[P] = Z_paper
    return Z


# -- docs/method.md §2, typed in paper order ------------------------------------------------
def spec_H(q, p):
    c = np.cos(q[0])
    return np.array(
        [
            [p.m * p.L**2 + p.theta, p.theta, p.m * p.L * c],
            [p.theta, p.theta, 0.0],
            [p.m * p.L * c, 0.0, p.m + p.M],
        ]
    )


def spec_C(q, dq, p):
    C = np.zeros((3, 3))
    C[2, 0] = -p.m * p.L * np.sin(q[0]) * dq[0]
    return C


def spec_g(q, p):
    return np.array([-p.m * p.g * p.L * np.sin(q[0]), 0.0, 0.0])


def spec_Z(q, dq, ddq):
    c, s = np.cos(q[0]), np.sin(q[0])
    return np.array(
        [
            [c * ddq[2], ddq[0], ddq[1], 0.0, -s],
            [0.0, 0.0, ddq[0] + ddq[1], 0.0, 0.0],
            [c * ddq[0] - s * dq[0] ** 2, 0.0, 0.0, ddq[2], 0.0],
        ]
    )


def spec_Y(q, dq, v, dv):
    """Z with C(q, dq) v in place of C dq: only the entry −sin q1 dq1 v1 changes."""
    Y = spec_Z(q, dq, dv)
    Y[2, 0] = np.cos(q[0]) * dv[0] - np.sin(q[0]) * dq[0] * v[0]
    return Y


def model_states(rng, count=N_STATES):
    for _ in range(count):
        q = np.array([rng.uniform(-5, 5), rng.uniform(-np.pi, np.pi), rng.uniform(-np.pi, np.pi)])
        yield q, 3.0 * rng.standard_normal(3), 3.0 * rng.standard_normal(3)


PARAMETERS = [PAPER_TRUE, PAPER_APPROXIMATE, CartBeamHamperParameters(3.0, 0.5, 0.7, 1.3, 9.0)]
IDS = ["true", "approximate", "other"]


@pytest.mark.parametrize("params", PARAMETERS, ids=IDS)
def test_closed_form_matches_spec_formulas(params, rng):
    dyn = CartBeamHamperDynamics(params)
    for q, dq, ddq in model_states(rng):
        qp, dqp = q[P], dq[P]
        np.testing.assert_allclose(
            dyn.inertia(q), to_model_matrix(spec_H(qp, params)), rtol=0, atol=1e-9
        )
        np.testing.assert_allclose(
            dyn.coriolis(q, dq), to_model_matrix(spec_C(qp, dqp, params)), rtol=0, atol=1e-9
        )
        np.testing.assert_allclose(
            dyn.gravity(q), to_model_vector(spec_g(qp, params)), rtol=0, atol=1e-9
        )
        expected = to_model_vector(
            spec_H(qp, params) @ ddq[P] + spec_C(qp, dqp, params) @ dqp + spec_g(qp, params)
        )
        np.testing.assert_allclose(dyn.inverse_dynamics(q, dq, ddq), expected, rtol=0, atol=1e-9)


@pytest.mark.parametrize("params", PARAMETERS, ids=IDS)
def test_closed_form_matches_the_urdf(params, rng):
    urdf = RigidBodyDynamics(
        load_robot(
            "cart_beam_hamper", M=params.M, m=params.m, theta=params.theta, L=params.L, g=params.g
        )
    )
    closed = CartBeamHamperDynamics(params)
    assert closed.joint_names == urdf.joint_names
    for q, dq, ddq in model_states(rng):
        np.testing.assert_allclose(closed.inertia(q), urdf.inertia(q), rtol=0, atol=1e-9)
        np.testing.assert_allclose(closed.coriolis(q, dq), urdf.coriolis(q, dq), rtol=0, atol=1e-9)
        np.testing.assert_allclose(closed.gravity(q), urdf.gravity(q), rtol=0, atol=1e-9)
        np.testing.assert_allclose(
            closed.inverse_dynamics(q, dq, ddq),
            urdf.inverse_dynamics(q, dq, ddq),
            rtol=0,
            atol=1e-9,
        )


def test_closed_form_z_matches_spec_z(cbh_closed_form, rng):
    for q, dq, ddq in model_states(rng):
        Z = cbh_closed_form.paper_regressor(q, dq, ddq)
        assert Z.shape == (3, 5)
        np.testing.assert_allclose(
            Z, to_model_rows(spec_Z(q[P], dq[P], ddq[P])), rtol=0, atol=1e-12
        )


def test_closed_form_z_theta_is_inverse_dynamics(cbh_closed_form, cbh_dyn, rng):
    theta = cbh_closed_form.theta
    np.testing.assert_allclose(theta, [20, 60, 20, 40, 200], rtol=0, atol=1e-12)
    for q, dq, ddq in model_states(rng):
        tau = cbh_closed_form.paper_regressor(q, dq, ddq) @ theta
        np.testing.assert_allclose(
            tau, cbh_closed_form.inverse_dynamics(q, dq, ddq), rtol=0, atol=1e-9
        )
        np.testing.assert_allclose(tau, cbh_dyn.inverse_dynamics(q, dq, ddq), rtol=0, atol=1e-9)


def test_closed_form_slotine_li_regressor(cbh_closed_form, rng):
    theta = cbh_closed_form.theta
    for q, dq, dv in model_states(rng):
        v = 3.0 * rng.standard_normal(3)
        Y = cbh_closed_form.paper_slotine_li_regressor(q, dq, v, dv)
        np.testing.assert_allclose(
            Y, to_model_rows(spec_Y(q[P], dq[P], v[P], dv[P])), rtol=0, atol=1e-12
        )
        expected = (
            cbh_closed_form.inertia(q) @ dv
            + cbh_closed_form.coriolis(q, dq) @ v
            + cbh_closed_form.gravity(q)
        )
        np.testing.assert_allclose(Y @ theta, expected, rtol=0, atol=1e-9)


def test_forward_dynamics_inverts_inverse_dynamics(cbh_closed_form, rng):
    for q, dq, ddq in model_states(rng, 20):
        tau = cbh_closed_form.inverse_dynamics(q, dq, ddq)
        np.testing.assert_allclose(
            cbh_closed_form.forward_dynamics(q, dq, tau), ddq, rtol=0, atol=1e-9
        )


def test_names_and_limits(cbh_closed_form):
    assert cbh_closed_form.joint_names == list(JOINT_NAMES)
    assert cbh_closed_form.n == 3
    assert PAPER_PARAMETER_NAMES == ("Θ1", "Θ2", "Θ3", "Θ4", "Θ5")
    lower, upper = cbh_closed_form.position_limits()
    np.testing.assert_allclose(lower, [-5, -np.pi, -np.pi], rtol=0, atol=0)
    np.testing.assert_allclose(upper, [5, np.pi, np.pi], rtol=0, atol=0)


class _Singular(Dynamics):
    """A made-up two-joint model whose inertia matrix is singular."""

    joint_names = ["a", "b"]

    def inertia(self, q):
        return np.array([[1.0, 1.0], [1.0, 1.0]])

    def coriolis(self, q, dq):
        return np.zeros((2, 2))

    def gravity(self, q):
        return np.zeros(2)


def test_interface_forward_dynamics_raises_on_singular_inertia():
    with pytest.raises(SingularInertiaError, match="singular inertia matrix"):
        _Singular().forward_dynamics(np.zeros(2), np.zeros(2), np.ones(2))
