"""Your own 1 kHz control loop: the controller drives a UR5 that MuJoCo simulates in
place of the hardware, at wall-clock pace.

    python examples/robot_loop.py          # 5 s
    python examples/robot_loop.py 1        # 1 s

:class:`~adaptive_rfpt.realtime.RealtimeLoop` releases one cycle per
millisecond (sleep, then a short spin): it reads the joint positions and
velocities, gives the controller the response to the previous torque (the
acceleration estimated from the velocities through a 200 Hz low-pass, since a
real robot has no acceleration sensor), asks for the torque, clips it to the
effort limits and sends it. The robot is anything with ``start``, ``read``,
``send`` and ``stop`` (:class:`~adaptive_rfpt.realtime.RobotInterface`): here
:class:`~adaptive_rfpt.realtime.mujoco_robot.MuJoCoRobot`, on hardware an
adapter of :mod:`adaptive_rfpt.realtime.adapters`. The controller's model is
the UR5 with 1.5x masses and inertias; it never sees MuJoCo. At the end the
loop prints the tracking error, the latency per cycle (read -> send) and the
deadline misses.
"""

import sys

import numpy as np

from adaptive_rfpt.controllers import InertiaSafeguard, modified_slotine_li_rfpt
from adaptive_rfpt.dynamics import RigidBodyDynamics, make_parameter_space
from adaptive_rfpt.realtime import RealtimeLoop
from adaptive_rfpt.realtime.mujoco_robot import MuJoCoRobot
from adaptive_rfpt.robots import load_robot
from adaptive_rfpt.robots.perturbation import perturbed
from adaptive_rfpt.simulation.plant import effort_limits
from adaptive_rfpt.trajectories import robot_excitation_trajectory

DT = 1e-3  # the control period [s]: 1 kHz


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
    q, dq, _ = trajectory(0.0)
    arm = MuJoCoRobot(robot, DT)  # the "hardware"
    arm.reset(q, dq)
    loop = RealtimeLoop(arm, make_controller(robot, q), trajectory, period=DT,
                        torque_limit=effort_limits(robot))
    run = loop.run(duration)
    result, timing = run.result, run.timing()
    after = np.max(np.abs(result.e[result.t >= min(1.0, duration / 2)]), axis=0)
    print(f"max |e| after {min(1.0, duration / 2):g} s [rad]: "
          + " ".join(f"{x:.1e}" for x in after))
    lat = timing["latency_us"]
    print(f"controller latency per cycle [us]: p50 {lat['p50']:.1f}, p99 {lat['p99']:.1f}, "
          f"p99.9 {lat['p999']:.1f}, max {lat['max']:.1f}; deadline misses "
          f"{timing['deadline_misses']} of {timing['cycles']} cycles")
    return run


if __name__ == "__main__":
    main(float(sys.argv[1]) if len(sys.argv) > 1 else 5.0)
