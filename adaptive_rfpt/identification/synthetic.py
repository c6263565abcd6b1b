"""Logs of a robot that follows a motion exactly, with a sensor model (for tests,
the benchmark and the example; docs/method.md §17).

:func:`inverse_dynamics_log`: the torque a plant needs to follow
``trajectory`` exactly (its inverse dynamics plus viscous and Coulomb
friction, ``F_v dq + F_c tanh(dq / scale)``), sampled at ``rate``.
:func:`with_sensor_noise`: that log as sensors would give it: torque noise as
a fraction of each joint's RMS torque, positions quantised to a number of
counts per turn, white velocity noise, no acceleration.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from ..dynamics.column_maps import COULOMB_SCALE
from ..dynamics.interface import Dynamics
from ..trajectories import Trajectory
from .log import JointLog


def inverse_dynamics_log(plant: Dynamics, trajectory: Trajectory, duration: float,
                         rate: float, *, friction: Mapping[str, tuple[float, float]] | None = None,
                         coulomb_scale: float = COULOMB_SCALE) -> JointLog:
    """``duration`` [s] at ``rate`` [Hz] of ``plant`` following ``trajectory``;
    ``friction``: joint -> ``(F_v, F_c)``. The log has q, dq, ddq and tau."""
    names = list(plant.joint_names)
    t = np.arange(int(round(duration * rate))) / rate
    q, dq, ddq = (np.array(x) for x in zip(*(trajectory(float(s)) for s in t), strict=True))
    tau = np.array([plant.inverse_dynamics(a, b, c) for a, b, c in zip(q, dq, ddq,
                                                                       strict=True)])
    for joint, (viscous, coulomb) in (friction or {}).items():
        j = names.index(joint)
        tau[:, j] += viscous * dq[:, j] + coulomb * np.tanh(dq[:, j] / coulomb_scale)
    return JointLog(t, q, tau, names, dq=dq, ddq=ddq, source="inverse-dynamics log")


def with_sensor_noise(log: JointLog, *, torque: float = 0.01, counts_per_turn: float = 2 ** 20,
                      velocity: float = 2e-3, seed: int = 0) -> JointLog:
    """``log`` as sensors give it: torque noise ``torque`` × each joint's RMS
    torque (normal), positions rounded to ``2π / counts_per_turn``, velocity
    noise of standard deviation ``velocity`` [rad/s]; no acceleration."""
    rng = np.random.default_rng(seed)
    rms = np.sqrt(np.mean(log.tau ** 2, axis=0))
    tau = log.tau + torque * rms * rng.standard_normal(log.tau.shape)
    step = 2.0 * np.pi / counts_per_turn
    q = np.round(log.q / step) * step
    dq = None if log.dq is None else log.dq + velocity * rng.standard_normal(log.dq.shape)
    return JointLog(log.t.copy(), q, tau, list(log.joint_names), dq=dq, ddq=None,
                    source=f"{log.source} with sensor noise (seed {seed})")


__all__ = ["inverse_dynamics_log", "with_sensor_noise"]
