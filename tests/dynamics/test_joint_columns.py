"""Armature, friction and offset columns of the parameter spaces (docs/method.md §15)."""

from __future__ import annotations

import numpy as np
import pytest

from adaptive_rfpt.dynamics import (
    COULOMB_SCALE,
    AugmentedSpace,
    BaseSpace,
    CartBeamHamperDynamics,
    JointColumns,
    RigidBodyDynamics,
    make_parameter_space,
)
from adaptive_rfpt.robots import load_robot


@pytest.fixture(scope="module")
def talos_dyn():
    """talos_arm: rotor armature 0.1 kg m² on six of its seven joints."""
    return RigidBodyDynamics(load_robot("talos_arm"))


def _friction_torque(dq, joints, viscous, coulomb, scale=COULOMB_SCALE):
    tau = np.zeros(dq.size)
    tau[joints] = viscous * dq[joints] + coulomb * np.tanh(dq[joints] / scale)
    return tau


def test_joint_selections(talos_dyn, ur5_dyn):
    auto = JointColumns().columns(talos_dyn)
    assert [(j, kind) for j, kind, _ in auto] == [(j, "armature") for j in range(6)]
    assert JointColumns().columns(ur5_dyn) == []  # the ur5 has no armature
    chosen = JointColumns(armature="none", viscous="all", coulomb=["elbow_joint", 0],
                          offset=[5], coulomb_scale=0.01).columns(ur5_dyn)
    assert [(j, kind) for j, kind, _ in chosen] == (
        [(j, "viscous") for j in range(6)] + [(0, "coulomb"), (2, "coulomb"), (5, "offset")])
    assert {scale for _, kind, scale in chosen if kind == "coulomb"} == {0.01}


@pytest.mark.parametrize("options, message", [
    ({"viscous": ["elbow"]}, "unknown joint 'elbow'"),
    ({"coulomb": [6]}, "0..5"),
    ({"viscous": "auto"}, "viscous = 'auto'"),
    ({"armature": "some"}, "armature = 'some'"),
])
def test_bad_joint_selections_name_the_problem(ur5_dyn, options, message):
    with pytest.raises(ValueError, match=message):
        JointColumns(**options).columns(ur5_dyn)


@pytest.mark.parametrize("scale", [0.0, -1.0, np.inf, np.nan])
def test_bad_coulomb_scales_are_refused(scale):
    with pytest.raises(ValueError, match="coulomb_scale"):
        JointColumns(coulomb_scale=scale)


def test_full_space_with_armature_matches_pinocchio(talos_dyn, draw_state):
    """Pinocchio's rnea and crba include the armature; the augmented full space
    reproduces them exactly with the model's own Θ."""
    space = make_parameter_space("full", talos_dyn)
    assert isinstance(space, AugmentedSpace)
    assert space.names[-6:] == [f"{j}.I_a" for j in talos_dyn.joint_names[:6]]
    theta = space.true_parameters()
    np.testing.assert_array_equal(theta[-6:], 0.1)
    for _ in range(5):
        q, dq, ddq = draw_state(talos_dyn)
        tau = talos_dyn.inverse_dynamics(q, dq, ddq)
        np.testing.assert_allclose(space.regressor(q, dq, ddq) @ theta, tau, rtol=1e-12,
                                   atol=1e-12)
        np.testing.assert_allclose(space.inertia_basis(q) @ theta, talos_dyn.inertia(q),
                                   rtol=1e-12, atol=1e-13)
    # without the columns the rigid bodies miss the rotors
    rigid = make_parameter_space("full", talos_dyn, armature="none")
    q, dq, ddq = draw_state(talos_dyn)
    tau_rigid = rigid.regressor(q, dq, ddq) @ rigid.true_parameters()
    gap = talos_dyn.inverse_dynamics(q, dq, ddq) - tau_rigid
    np.testing.assert_allclose(gap[:6], 0.1 * ddq[:6], rtol=1e-10, atol=1e-12)


def test_the_velocity_of_each_column(ur5_dyn, rng):
    """Y: armature a_j, viscous v_j, coulomb σ(dq_j), offset 1; Z: ddq_j, dq_j, σ(dq_j), 1."""
    space = make_parameter_space("split-gravity", ur5_dyn, armature=[1], viscous=[2],
                                 coulomb=[3], offset=[4], coulomb_scale=0.5)
    assert space.names[-4:] == ["shoulder_lift_joint.I_a", "elbow_joint.F_v",
                                "wrist_1_joint.F_c", "wrist_2_joint.tau_0"]
    q, dq, v, a = (rng.standard_normal(6) for _ in range(4))
    expected_Y, expected_Z = np.zeros((6, 4)), np.zeros((6, 4))
    expected_Y[[1, 2, 3, 4], [0, 1, 2, 3]] = [a[1], v[2], np.tanh(dq[3] / 0.5), 1.0]
    expected_Z[[1, 2, 3, 4], [0, 1, 2, 3]] = [a[1], dq[2], np.tanh(dq[3] / 0.5), 1.0]
    Y = space.slotine_li_regressor(q, dq, v, a)
    Z = space.regressor(q, dq, a)
    np.testing.assert_allclose(Y[:, -4:], expected_Y, rtol=1e-15, atol=0)
    np.testing.assert_allclose(Z[:, -4:], expected_Z, rtol=1e-15, atol=0)
    # the parent's columns are untouched, and Y(q, dq, dq, ddq) = Z(q, dq, ddq)
    np.testing.assert_array_equal(Y[:, :-4], space.parent.slotine_li_regressor(q, dq, v, a))
    np.testing.assert_allclose(space.slotine_li_regressor(q, dq, dq, a), Z, rtol=1e-12,
                               atol=1e-12)


def test_friction_values_make_the_plant_torque(ur5_dyn, draw_state):
    space = make_parameter_space("base", ur5_dyn, viscous=["elbow_joint"],
                                 coulomb=["elbow_joint"])
    assert isinstance(space, BaseSpace)
    assert "elbow_joint.F_v" in space.names and "elbow_joint.F_c" in space.names
    values = {"elbow_joint.F_v": 0.4, "elbow_joint.F_c": 3.0, "wrist_1_joint.F_c": 9.0}
    theta = space.parameters_of(ur5_dyn, values)  # wrist_1 has no column: ignored
    np.testing.assert_allclose(theta[space.names.index("elbow_joint.F_v")], 0.4, rtol=1e-12)
    np.testing.assert_allclose(theta[space.names.index("elbow_joint.F_c")], 3.0, rtol=1e-12)
    for _ in range(5):
        q, dq, ddq = draw_state(ur5_dyn)
        tau = ur5_dyn.inverse_dynamics(q, dq, ddq) + _friction_torque(dq, [2], 0.4, 3.0)
        np.testing.assert_allclose(space.regressor(q, dq, ddq) @ theta, tau, rtol=1e-10,
                                   atol=1e-10)


def test_joint_values_name_friction_and_offsets_only(ur5_dyn):
    space = make_parameter_space("full", ur5_dyn, viscous="all")
    with pytest.raises(ValueError, match="armature is read from the model"):
        space.parameters_of(ur5_dyn, {"elbow_joint.I_a": 1.0})
    with pytest.raises(ValueError, match="must be finite"):
        space.parameters_of(ur5_dyn, {"elbow_joint.F_v": np.nan})
    with pytest.raises(ValueError, match="unknown joint 'elbow'; the joints are shoulder_pan"):
        space.parameters_of(ur5_dyn, {"elbow.F_v": 0.4})  # a typo is not silently 0


def test_base_reduction_merges_an_armature_with_a_link_inertia(ur5_dyn, draw_state):
    """The ur5's first joint turns about a fixed vertical axis: its armature column
    ddq_1 e_1 is a combination of link inertia columns, so the base space
    merges them (and names the combination)."""
    space = make_parameter_space("base", ur5_dyn, armature="all")
    rigid = make_parameter_space("base", ur5_dyn)
    parent = space.parent.names
    first = parent.index("shoulder_pan_joint.I_a")
    assert first not in space.independent
    merged = [name for i, name in enumerate(space.names) if space.K[i, first] != 0.0]
    assert merged and all("shoulder_pan_joint.I_a" in name for name in merged)
    # so does the second joint's with the second link's (a combination); the other
    # four armature columns are new base parameters
    assert space.dim == rigid.dim + 4
    assert [n for n in space.names if n.endswith(".I_a")][-4:] == [
        f"{joint}.I_a" for joint in ur5_dyn.joint_names[2:]]
    assert len(set(space.names)) == space.dim
    # the base regressor times K Θ equals the parent's (the rank and the map are right)
    theta = space.parent.parameters_of(ur5_dyn)
    theta[parent.index("elbow_joint.I_a")] = 0.3
    theta[first] = 0.2
    for _ in range(5):
        q, dq, ddq = draw_state(ur5_dyn)
        np.testing.assert_allclose(space.regressor(q, dq, ddq) @ (space.K @ theta),
                                   space.parent.regressor(q, dq, ddq) @ theta,
                                   rtol=1e-10, atol=1e-10)


def test_base_space_of_talos_arm_has_a_positive_definite_inertia(talos_dyn):
    """With its armature columns the base Θ of talos_arm reproduces H (before: the
    fit of a space without them was not positive definite)."""
    space = make_parameter_space("base", talos_dyn)
    theta = space.true_parameters()
    q = talos_dyn.robot.neutral()
    H = space.inertia_basis(q) @ theta
    np.testing.assert_allclose(H, talos_dyn.inertia(q), rtol=1e-10, atol=1e-12)
    assert np.linalg.eigvalsh(H)[0] > 0.0


def test_paper_space_with_cart_friction(cbh_dyn, cbh_closed_form, draw_state):
    """The paper space plus viscous and Coulomb columns at the cart, after Θ1..Θ5, on
    the URDF and on the closed-form model alike."""
    options = {"viscous": ["cart"], "coulomb": ["cart"]}
    urdf = make_parameter_space("paper", cbh_dyn, **options)
    closed = make_parameter_space("paper", cbh_closed_form, **options)
    assert urdf.names == closed.names == ["Θ1", "Θ2", "Θ3", "Θ4", "Θ5", "cart.F_v", "cart.F_c"]
    assert urdf.column_map() is not None and closed.column_map() is None
    values = {"cart.F_v": 0.4, "cart.F_c": 10.0}
    for space, model in ((urdf, cbh_dyn), (closed, cbh_closed_form)):
        np.testing.assert_allclose(space.parameters_of(model, values),
                                   [20.0, 60.0, 20.0, 40.0, 200.0, 0.4, 10.0], rtol=1e-10,
                                   atol=1e-10)
    approximate = CartBeamHamperDynamics(
        type(cbh_closed_form.params)(M=60.0, m=20.0, theta=50.0, L=2.5, g=8.0))
    np.testing.assert_allclose(closed.parameters_of(approximate),
                               [50.0, 175.0, 50.0, 80.0, 400.0, 0.0, 0.0], rtol=1e-10,
                               atol=1e-9)
    for _ in range(5):
        q, dq, ddq = draw_state(cbh_dyn)
        v = dq + 0.3
        np.testing.assert_allclose(urdf.regressor(q, dq, ddq), closed.regressor(q, dq, ddq),
                                   rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(urdf.slotine_li_regressor(q, dq, v, ddq),
                                   closed.slotine_li_regressor(q, dq, v, ddq), rtol=1e-12,
                                   atol=1e-12)
        np.testing.assert_allclose(closed.inertia_basis(q), urdf.inertia_basis(q), rtol=1e-12,
                                   atol=1e-12)


def test_the_fit_covers_armature_and_friction(cbh_dyn):
    """A space whose parent has no read-off (the paper's linear space) fits its
    joint columns too: a plant with armature and friction comes out exact."""
    robot = load_robot("cart_beam_hamper")
    robot.model.armature[:] = [0.0, 0.0, 0.5]
    plant = RigidBodyDynamics(robot)
    space = make_parameter_space("paper", cbh_dyn, armature=["hamper"], viscous=["cart"],
                                 coulomb=["cart"])
    theta = space.parameters_of(plant, {"cart.F_v": 0.4, "cart.F_c": 10.0})
    np.testing.assert_allclose(theta, [20.0, 60.0, 20.0, 40.0, 200.0, 0.5, 0.4, 10.0],
                               rtol=1e-9, atol=1e-9)
    values = {"cart.F_v": 0.4, "cart.F_c": 10.0}
    assert space.fit_residual(plant, theta, values) < 1e-12
    assert space.fit_residual(plant, theta) > 1e-3  # the plant without its friction


def test_a_joint_column_given_twice_is_refused(ur5_dyn):
    space = make_parameter_space("full", ur5_dyn, viscous=[0])
    with pytest.raises(ValueError, match="given twice"):
        AugmentedSpace(space, [(0, "viscous", COULOMB_SCALE)])
