"""Identify a robot's parameters from a log of its joints.

Writes a CSV log of a ur5 with wrong inertias and joint friction following a
Fourier motion (torque noise, quantised positions, no velocities or
accelerations: what a driver gives), then identifies it and writes
parameters.toml, report.md, torque.png and identified.urdf into ident/.

    python examples/identify_from_log.py [DURATION_S]

The same from a shell: adaptive-rfpt identify ur5_log.csv --robot ur5 --out ident
"""

import sys

import numpy as np

from adaptive_rfpt.dynamics import RigidBodyDynamics
from adaptive_rfpt.identification import IdentifySettings, identify, read_log
from adaptive_rfpt.identification.outputs import write_outputs
from adaptive_rfpt.identification.readers import write_csv
from adaptive_rfpt.identification.synthetic import inverse_dynamics_log, with_sensor_noise
from adaptive_rfpt.robots import load_robot
from adaptive_rfpt.robots.perturbation import perturbed
from adaptive_rfpt.trajectories import fourier_trajectory

duration = float(sys.argv[1]) if len(sys.argv) > 1 else 12.0
robot = load_robot("ur5")
plant = RigidBodyDynamics(perturbed(robot, sigma=0.2, com_sigma=0.01, seed=3))

# The "real" arm's log: 5 harmonics of 0.1 Hz, 1 kHz, friction F_v = 1.5, F_c = 0.8.
rng = np.random.default_rng(0)
motion = fourier_trajectory(rng.uniform(-0.15, 0.15, (6, 5)), rng.uniform(-0.15, 0.15, (6, 5)),
                            0.1, np.zeros(6))
clean = inverse_dynamics_log(plant, motion, duration, 1000.0,
                             friction={j: (1.5, 0.8) for j in robot.joint_names})
log = with_sensor_noise(clean, seed=0)
log.dq = None  # the driver logs positions and torques only
write_csv(log, "ur5_log.csv")

fit = identify(read_log("ur5_log.csv", robot.joint_names), robot,
               IdentifySettings(space="base", friction="all"))
written = write_outputs(fit, "ident", "ur5_log.csv")
viscous = fit.theta[fit.names.index("elbow_joint.F_v")]
std = fit.wls.std[fit.names.index("elbow_joint.F_v")]
print(f"{fit.space.dim} base parameters from {len(fit.t)} samples, condition number "
      f"{fit.wls.condition:.3g}")
print(f"elbow viscous friction: {viscous:.4f} +- {std:.4f} N m s/rad (true 1.5)")
print("held-out torque RMS error [N m]: " + ", ".join(f"{x:.3g}" for x in fit.held_raw_rms))
print("wrote ident/: " + ", ".join(written))
