"""One seed of the noisy-log target (benchmarks/identification.py runs 20 on ur5 and
panda): 12 s at 1 kHz of the designed 0.1 Hz, 5-harmonic excitation with torque
noise 1 %, positions quantised to 2^20 counts per turn, velocity noise 2e-3 rad/s,
no acceleration."""

from __future__ import annotations

import numpy as np
import pytest

from adaptive_rfpt.dynamics import RigidBodyDynamics, random_states
from adaptive_rfpt.identification import identify
from adaptive_rfpt.identification.excitation import ExcitationSettings, design_excitation
from adaptive_rfpt.identification.outputs import urdf_text
from adaptive_rfpt.identification.synthetic import inverse_dynamics_log, with_sensor_noise
from adaptive_rfpt.robots import load_robot


@pytest.mark.slow
def test_noisy_log_of_the_designed_excitation(ur5_robot, ur5_plant, plant_friction,
                                              ur5_friction_values):
    motion = design_excitation(ur5_robot, ExcitationSettings(starts=1, iterations=8))
    clean = inverse_dynamics_log(ur5_plant, motion.trajectory(), 12.0, 1000.0,
                                 friction={j: plant_friction for j in ur5_robot.joint_names})
    fit = identify(with_sensor_noise(clean, seed=0), ur5_robot)
    states = random_states(ur5_plant, 300, seed=2024)
    reference = np.array([ur5_plant.inverse_dynamics(*s) for s in states])
    model = RigidBodyDynamics(load_robot(urdf_text(fit)))
    predicted = np.array([model.inverse_dynamics(*s) for s in states])
    torque_error = np.linalg.norm(predicted - reference) / np.linalg.norm(reference)
    truth = fit.space.parameters_of(ur5_plant, ur5_friction_values)
    friction = np.array([n.endswith((".F_v", ".F_c")) for n in fit.names])
    big = ~friction & (np.abs(truth) > 1e-3 * np.max(np.abs(truth[~friction])))
    base_error = np.median(np.abs(fit.theta[big] - truth[big]) / np.abs(truth[big]))
    friction_error = np.median(np.abs(fit.theta[friction] - truth[friction]) / truth[friction])
    noise = 0.01 * np.sqrt(np.mean(clean.tau ** 2, axis=0))
    held = np.sqrt(np.mean((fit.held_raw_rms / noise) ** 2))
    # What this seed reaches (the README's table has the medians over 20 seeds).
    assert torque_error < 0.005
    assert base_error < 0.03
    assert friction_error < 0.02
    assert held < 1.6
    assert np.all(fit.physical.min_eigenvalues > 0.0)
    assert np.linalg.norm(fit.physical_held_raw_rms) <= 1.1 * np.linalg.norm(fit.held_raw_rms)
