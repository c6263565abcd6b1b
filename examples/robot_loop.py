"""Your own 1 kHz control loop: the controller drives a UR5 that MuJoCo simulates in
place of the hardware.

    python examples/robot_loop.py          # 5 s
    python examples/robot_loop.py 1        # 1 s

Every millisecond the loop reads the joint positions and velocities, asks the
controller for the torque, sends it (clipped to the effort limits) and, once
the robot has moved, gives the controller the response it measured: the
acceleration estimated from the velocities (the backward difference through a
200 Hz low-pass, :class:`~adaptive_rfpt.controllers.AccelerationEstimator`),
since a real robot has no acceleration sensor. The controller's model is the
UR5 with 1.5x masses and inertias; it never sees MuJoCo. At the end the loop
prints the tracking error and the controller's latency per cycle (``step``,
the estimate and ``update``).
"""

import sys
import time

import mujoco
import numpy as np

from adaptive_rfpt.controllers import (
    AccelerationEstimator,
    InertiaSafeguard,
    modified_slotine_li_rfpt,
)
from adaptive_rfpt.dynamics import RigidBodyDynamics, make_parameter_space
from adaptive_rfpt.dynamics.mujoco_dynamics import MuJoCoDynamics
from adaptive_rfpt.robots import load_robot
from adaptive_rfpt.robots.perturbation import perturbed
from adaptive_rfpt.simulation.plant import effort_limits
from adaptive_rfpt.trajectories import robot_excitation_trajectory

DT = 1e-3  # the control period [s]: 1 kHz


class SimulatedArm:
    """The "hardware": MuJoCo integrates the arm with 0.1 ms steps while the torque
    sent is held for one control period."""

    def __init__(self, robot, substeps: int = 10):
        self.dynamics = MuJoCoDynamics(robot)
        self.model, self.data = self.dynamics.mj_model, self.dynamics.data
        self.model.opt.timestep = DT / substeps
        self.substeps = substeps
        self.dof = np.array([self.model.joint(name).dofadr[0] for name in robot.joint_names])

    def start(self, q, dq) -> None:
        self.data.qpos[self.dof], self.data.qvel[self.dof] = q, dq
        mujoco.mj_forward(self.model, self.data)

    def read(self) -> tuple[np.ndarray, np.ndarray]:
        return self.data.qpos[self.dof].copy(), self.data.qvel[self.dof].copy()

    def send(self, tau: np.ndarray) -> None:
        self.data.qfrc_applied[self.dof] = tau
        for _ in range(self.substeps):
            mujoco.mj_step(self.model, self.data)


def make_controller(robot, q_home):
    """Modified Slotine-Li + RFPT in the base space of a 1.5x too heavy model, with the
    inertia safeguard; ``K_D = 200/s · H^_0(q_home)`` (as the ur5 scenario)."""
    model = RigidBodyDynamics(perturbed(robot, mass_scale=1.5))
    space = make_parameter_space("base", model)
    theta0 = space.true_parameters()
    H0 = space.inertia_basis(q_home) @ theta0
    controller = modified_slotine_li_rfpt(space, theta0, Lambda=10.0, K_D=200.0 * H0,
                                          K_c=-1e7, B_c=1.0, A_c=1e-8)
    controller.safeguard = InertiaSafeguard(relative=0.1, every=10)
    return controller


def main(duration: float = 5.0):
    robot = load_robot("ur5")
    trajectory = robot_excitation_trajectory(robot)
    arm = SimulatedArm(robot)
    q, dq, _ = trajectory(0.0)
    arm.start(q, dq)
    controller = make_controller(robot, q)
    controller.reset(DT)
    estimator = AccelerationEstimator(cutoff=200.0)
    limit = effort_limits(robot)
    q, dq = arm.read()
    estimator.reset(DT, dq, first_sample=True)  # the velocity read before the first cycle
    cycles = int(round(duration / DT))
    latency = np.empty(cycles)
    errors = np.empty((cycles, robot.n))
    clock = time.perf_counter
    for k in range(cycles):
        qN, dqN, ddqN = trajectory(k * DT)
        errors[k] = qN - q
        start = clock()
        tau = controller.step(q, dq, qN, dqN, ddqN).tau
        tau = np.clip(tau, -limit, limit)
        stepped = clock()
        arm.send(tau)  # the robot moves for one control period
        q, dq = arm.read()
        measured = clock()
        controller.update(estimator.update(dq), tau)
        latency[k] = (stepped - start) + (clock() - measured)
    after = errors[int(round(min(1.0, duration / 2) / DT)):]
    print(f"max |e| after {min(1.0, duration / 2):g} s [rad]: "
          f"{np.array2string(np.max(np.abs(after), axis=0), precision=1)}")
    us = 1e6 * latency[1:]  # the first call loads the compiled kernels
    print(f"controller latency per cycle [us]: p50 {np.percentile(us, 50):.1f}, "
          f"p99 {np.percentile(us, 99):.1f}, max {us.max():.1f} "
          f"(first call {1e6 * latency[0]:.0f}); safeguard checks {controller.safeguard.checks}")
    return errors, latency


if __name__ == "__main__":
    main(float(sys.argv[1]) if len(sys.argv) > 1 else 5.0)
