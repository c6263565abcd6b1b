"""Adaptive control of a UR5 (example-robot-data) whose model is 1.5x too heavy.

    python examples/urdf_arm.py          # 5 s
    python examples/urdf_arm.py 1        # 1 s
"""

import sys

import numpy as np

from adaptive_rfpt.controllers import modified_slotine_li_rfpt
from adaptive_rfpt.dynamics import RigidBodyDynamics, make_parameter_space
from adaptive_rfpt.robots import load_robot
from adaptive_rfpt.robots.perturbation import perturbed
from adaptive_rfpt.simulation import Plant, simulate
from adaptive_rfpt.trajectories import SumOfSines


def main(duration: float = 5.0):
    robot = load_robot("ur5")  # an example-robot-data name, a URDF path or a URDF string
    plant = Plant(RigidBodyDynamics(robot))
    model = RigidBodyDynamics(perturbed(robot, mass_scale=1.5))  # the controller's wrong model
    space = make_parameter_space("base", model)  # identifiable parameters of the arm
    controller = modified_slotine_li_rfpt(
        space, space.true_parameters(), Lambda=10.0, K_D=100.0, K_c=-1e5, A_c=1e-6
    )
    n = robot.n
    trajectory = SumOfSines(
        amplitudes=np.full((n, 2), 0.2),
        frequencies=np.column_stack([np.linspace(0.5, 1.2, n), np.linspace(1.3, 2.1, n)]),
        offsets=np.array([0.0, -1.2, 1.2, -1.5, -1.5, 0.0]),
    )
    theta_true = space.parameters_of(plant.dynamics)
    result = simulate(plant, controller, trajectory, duration=duration, dt=1e-4, log_every=10,
                      theta_true=theta_true)
    err = result.parameter_error()
    print(f"max |e| after 0.5 s [rad]: {np.array2string(result.max_abs_error(0.5), precision=1)}")
    print(f"base-parameter error: {err[0]:.3f} at start -> {err[-1]:.3f} at {duration:g} s")
    return result


if __name__ == "__main__":
    main(float(sys.argv[1]) if len(sys.argv) > 1 else 5.0)
