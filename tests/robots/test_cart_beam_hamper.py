"""The cart-beam-hamper URDF against the paper's formulas (docs/method.md §2).

The paper's H, C dq and g are typed here again, in paper order, and compared
with the URDF model after a permutation the test derives from the joint names
itself, so neither the library's closed form nor its permutation constants are
trusted by these checks.
"""

from __future__ import annotations

import importlib
from pathlib import Path

import numpy as np
import pytest

from adaptive_rfpt.dynamics import RigidBodyDynamics
from adaptive_rfpt.robots import (
    JOINT_NAMES,
    MODEL_FROM_PAPER,
    PAPER_APPROXIMATE,
    PAPER_FROM_MODEL,
    PAPER_TRUE,
    CartBeamHamperParameters,
    bundled_urdf_path,
    cart_beam_hamper_urdf,
    load_robot,
)

#: The joints in the paper's order: q1 beam angle, q2 hamper angle, q3 cart position.
PAPER_JOINTS = ("beam", "hamper", "cart")
N_STATES = 120


# -- the paper's formulas, in paper order ------------------------------------------
def paper_inertia(q, p):
    c1 = np.cos(q[0])
    return np.array(
        [
            [p.m * p.L**2 + p.theta, p.theta, p.m * p.L * c1],
            [p.theta, p.theta, 0.0],
            [p.m * p.L * c1, 0.0, p.m + p.M],
        ]
    )


def paper_coriolis_times_dq(q, dq, p):
    return np.array([0.0, 0.0, -p.m * p.L * np.sin(q[0]) * dq[0] ** 2])


def paper_gravity(q, p):
    return np.array([-p.m * p.g * p.L * np.sin(q[0]), 0.0, 0.0])


# -- the test's own permutation, from the joint names -------------------------------
def own_paper_from_model(robot):
    """Index map with q_paper = q_model[index], derived from the model's joint names."""
    return np.array([robot.joint_names.index(name) for name in PAPER_JOINTS])


def paper_to_model_vector(x_paper, paper_from_model):
    x_model = np.empty_like(x_paper)
    x_model[paper_from_model] = x_paper
    return x_model


def paper_to_model_matrix(A_paper, paper_from_model):
    A_model = np.empty_like(A_paper)
    A_model[np.ix_(paper_from_model, paper_from_model)] = A_paper
    return A_model


def states(robot, rng, count=N_STATES):
    """Model-order states; the cart within its ±5 m rail, angles over a full turn."""
    lower = np.maximum(robot.lower_limits, -np.pi)
    upper = np.minimum(robot.upper_limits, np.pi)
    for _ in range(count):
        yield (
            rng.uniform(lower, upper),
            3.0 * rng.standard_normal(3),
            3.0 * rng.standard_normal(3),
        )


# -- the permutation constants -------------------------------------------------------
def test_permutation_constants_are_inverse_of_each_other():
    np.testing.assert_array_equal(PAPER_FROM_MODEL[MODEL_FROM_PAPER], np.arange(3))
    np.testing.assert_array_equal(MODEL_FROM_PAPER[PAPER_FROM_MODEL], np.arange(3))
    x = np.array([10.0, 20.0, 30.0])
    np.testing.assert_array_equal(x[PAPER_FROM_MODEL][MODEL_FROM_PAPER], x)


def test_permutation_constants_match_the_joint_names(cbh_robot):
    assert tuple(cbh_robot.joint_names) == JOINT_NAMES == ("cart", "beam", "hamper")
    np.testing.assert_array_equal(PAPER_FROM_MODEL, own_paper_from_model(cbh_robot))
    assert tuple(np.array(JOINT_NAMES)[PAPER_FROM_MODEL]) == PAPER_JOINTS
    assert tuple(np.array(PAPER_JOINTS)[MODEL_FROM_PAPER]) == JOINT_NAMES


def test_joint_types_and_axes(cbh_robot):
    model = cbh_robot.model
    kinds = [model.joints[i].shortname() for i in range(1, model.njoints)]
    assert kinds == ["JointModelPX", "JointModelRY", "JointModelRY"]
    # The hamper axle is at the beam's tip, L = 2 m along the beam.
    np.testing.assert_allclose(
        model.jointPlacements[3].translation, [0, 0, 2.0], rtol=0, atol=1e-15
    )


# -- H, C dq, g of the URDF against the typed formulas -------------------------------
@pytest.mark.parametrize(
    "params",
    [PAPER_TRUE, PAPER_APPROXIMATE, CartBeamHamperParameters(3.0, 0.5, 0.7, 1.3, 9.0)],
    ids=["true", "approximate", "other"],
)
def test_urdf_matches_paper_formulas(params, rng):
    robot = load_robot(
        "cart_beam_hamper", M=params.M, m=params.m, theta=params.theta, L=params.L, g=params.g
    )
    np.testing.assert_allclose(robot.gravity, [0, 0, -params.g], rtol=0, atol=0)
    dyn = RigidBodyDynamics(robot)
    perm = own_paper_from_model(robot)
    for q, dq, _ in states(robot, rng):
        qp, dqp = q[perm], dq[perm]
        H = paper_to_model_matrix(paper_inertia(qp, params), perm)
        g = paper_to_model_vector(paper_gravity(qp, params), perm)
        Cdq = paper_to_model_vector(paper_coriolis_times_dq(qp, dqp, params), perm)
        scale = max(1.0, np.abs(H).max())
        np.testing.assert_allclose(dyn.inertia(q), H, rtol=0, atol=1e-9 * scale)
        np.testing.assert_allclose(dyn.gravity(q), g, rtol=0, atol=1e-9 * scale)
        np.testing.assert_allclose(dyn.coriolis(q, dq) @ dq, Cdq, rtol=0, atol=1e-9 * scale)
        np.testing.assert_allclose(dyn.nonlinear_effects(q, dq), Cdq + g, rtol=0, atol=1e-9 * scale)


def test_bundled_urdf_matches_paper_formulas(cbh_dyn, cbh_robot, rng):
    """The bundled file (loaded by name, g = 10) is the true plant of the paper."""
    perm = own_paper_from_model(cbh_robot)
    for q, dq, ddq in states(cbh_robot, rng):
        qp, dqp = q[perm], dq[perm]
        H = paper_to_model_matrix(paper_inertia(qp, PAPER_TRUE), perm)
        rhs = paper_coriolis_times_dq(qp, dqp, PAPER_TRUE) + paper_gravity(qp, PAPER_TRUE)
        tau = H @ ddq + paper_to_model_vector(rhs, perm)
        np.testing.assert_allclose(cbh_dyn.inertia(q), H, rtol=0, atol=1e-9)
        np.testing.assert_allclose(cbh_dyn.inverse_dynamics(q, dq, ddq), tau, rtol=0, atol=1e-9)


def test_only_nonzero_coriolis_entry_is_c31(cbh_dyn, cbh_robot, rng):
    perm = own_paper_from_model(cbh_robot)
    mask = np.ones((3, 3), dtype=bool)
    mask[2, 0] = False  # C31 in paper order (0-based [2, 0])
    largest_c31 = 0.0
    for q, dq, _ in states(cbh_robot, rng):
        C_paper = cbh_dyn.coriolis(q, dq)[np.ix_(perm, perm)]
        np.testing.assert_allclose(C_paper[mask], 0.0, rtol=0, atol=1e-9)
        c31 = -PAPER_TRUE.m * PAPER_TRUE.L * np.sin(q[perm[0]]) * dq[perm[0]]
        np.testing.assert_allclose(C_paper[2, 0], c31, rtol=0, atol=1e-9)
        largest_c31 = max(largest_c31, abs(c31))
    assert largest_c31 > 1.0  # the states did exercise the entry


# -- parameters ------------------------------------------------------------------------
def test_paper_theta_values():
    np.testing.assert_allclose(PAPER_TRUE.paper_theta(), [20, 60, 20, 40, 200], rtol=0, atol=1e-12)
    np.testing.assert_allclose(
        PAPER_APPROXIMATE.paper_theta(), [50, 175, 50, 80, 400], rtol=0, atol=1e-12
    )
    assert (PAPER_TRUE.M, PAPER_TRUE.m, PAPER_TRUE.theta, PAPER_TRUE.L, PAPER_TRUE.g) == (
        30.0,
        10.0,
        20.0,
        2.0,
        10.0,
    )


@pytest.mark.parametrize("name", ["M", "m", "theta", "L", "g"])
@pytest.mark.parametrize("value", [0.0, -1.0, np.nan, np.inf])
def test_parameters_must_be_positive_and_finite(name, value):
    with pytest.raises(ValueError, match=rf"parameter {name}=.*positive finite"):
        CartBeamHamperParameters(**{name: value})


# -- the bundled file ----------------------------------------------------------------
def test_bundled_file_equals_generator_output():
    """robots/cart_beam_hamper.urdf is exactly cart_beam_hamper_urdf(): they never drift."""
    assert bundled_urdf_path("cart_beam_hamper").read_text() == cart_beam_hamper_urdf()


def test_bundled_urdf_path_points_into_the_package():
    """Installed: the file of the package ``adaptive_rfpt._robot_files``; when the
    source tree shadows the installation (``python -m pytest`` from the
    repository root), the repository's ``robots/`` folder. (The wheel itself is
    checked in tests/test_packaging.py.)"""
    path = bundled_urdf_path("cart_beam_hamper")
    assert path.is_file()
    assert path.name == "cart_beam_hamper.urdf"
    try:
        package = importlib.import_module("adaptive_rfpt._robot_files")
    except ModuleNotFoundError:
        import adaptive_rfpt

        expected = Path(adaptive_rfpt.__file__).resolve().parents[1] / "robots"
    else:
        expected = Path(next(iter(package.__path__)))
    assert path.parent.resolve() == expected.resolve()


def test_generated_urdf_carries_the_values():
    text = cart_beam_hamper_urdf(CartBeamHamperParameters(M=1.5, m=2.5, theta=3.5, L=4.5))
    assert '<mass value="1.5"/>' in text
    assert '<mass value="2.5"/>' in text
    assert 'iyy="3.5"' in text
    assert '<origin xyz="0 0 4.5" rpy="0 0 0"/>' in text
