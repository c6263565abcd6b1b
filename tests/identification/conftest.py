"""Logs for the identification tests: a perturbed plant with friction following a
5-harmonic, 0.1 Hz Fourier motion exactly (its inverse dynamics; no simulation)."""

from __future__ import annotations

import numpy as np
import pytest

from adaptive_rfpt.dynamics import RigidBodyDynamics
from adaptive_rfpt.identification.synthetic import inverse_dynamics_log
from adaptive_rfpt.robots.perturbation import perturbed
from adaptive_rfpt.trajectories import SumOfSines

#: Viscous and Coulomb friction of every joint of the test plants [N m s/rad, N m].
FRICTION = (1.5, 0.8)


def fourier_motion(robot, harmonics: int = 5, base: float = 0.1, seed: int = 1,
                   scale: float = 0.25) -> SumOfSines:
    """A seeded Fourier-series motion around the middle of the limits."""
    n = robot.n
    rng = np.random.default_rng(seed)
    order = np.arange(1, harmonics + 1)
    amplitudes = rng.uniform(0.2, 1.0, (n, harmonics)) * scale / np.sqrt(order)
    phases = rng.uniform(0.0, 2.0 * np.pi, (n, harmonics))
    frequencies = np.tile(2.0 * np.pi * base * order, (n, 1))
    lower = np.maximum(robot.lower_limits, -np.pi)
    upper = np.minimum(robot.upper_limits, np.pi)
    return SumOfSines(amplitudes, frequencies, phases, 0.5 * (lower + upper))


def friction_of(robot) -> dict[str, tuple[float, float]]:
    return {j: FRICTION for j in robot.joint_names}


def joint_values_of(robot) -> dict[str, float]:
    """The friction as the parameter spaces name it (``<joint>.F_v``, ``<joint>.F_c``)."""
    return ({f"{j}.F_v": FRICTION[0] for j in robot.joint_names}
            | {f"{j}.F_c": FRICTION[1] for j in robot.joint_names})


@pytest.fixture(scope="session")
def ur5_plant(ur5_robot):
    """ur5 with seeded random inertia errors (the plant a log comes from)."""
    return RigidBodyDynamics(perturbed(ur5_robot, sigma=0.2, com_sigma=0.01, seed=3))


@pytest.fixture(scope="session")
def ur5_clean_log(ur5_robot, ur5_plant):
    """8 s at 500 Hz of the perturbed ur5 with friction, with exact dq and ddq."""
    return inverse_dynamics_log(ur5_plant, fourier_motion(ur5_robot), 8.0, 500.0,
                                friction=friction_of(ur5_robot))
