"""Fixtures of the visualization tests: robots and synthetic results."""

from __future__ import annotations

import numpy as np
import pytest

from adaptive_rfpt.robots import load_robot
from adaptive_rfpt.simulation.result import JOINT_ARRAYS, SimulationResult


def synthetic_result(
    robot, duration: float = 20.0, dt: float = 1e-3, *, lag: float = 0.3
) -> SimulationResult:
    """A result with every field set: sinusoidal q (period 4 s, one phase per
    joint), qN the same motion ``lag`` rad of phase ahead, zeros elsewhere."""
    t = np.arange(int(round(duration / dt)) + 1) * dt
    n = robot.n
    amplitude = np.array([1.0, 0.6, 1.5]) if n == 3 else np.full(n, 0.8)
    phase = 2.0 * np.pi * 0.25 * t[:, None] + 0.5 * np.arange(n)
    q = amplitude * np.sin(phase)
    qN = amplitude * np.sin(phase + lag)
    zeros = np.zeros_like(q)
    arrays = {name: zeros.copy() for name in JOINT_ARRAYS}
    arrays.update(q=q, qN=qN)
    return SimulationResult(
        t=t,
        **arrays,
        theta_hat=np.zeros((len(t), 5)),
        joint_names=list(robot.joint_names),
        parameter_names=[f"theta{i}" for i in range(5)],
        metadata={"robot": robot.spec, "dt": dt},
    )


@pytest.fixture(scope="session")
def viz_cbh():
    """The bundled cart-beam-hamper."""
    return load_robot("cart_beam_hamper")


@pytest.fixture(scope="session")
def viz_ur5():
    """example-robot-data's UR5 (with its meshes)."""
    return load_robot("ur5")


@pytest.fixture(scope="session")
def cbh_result_20s(viz_cbh):
    """A 20 s cart-beam-hamper run logged at 1 kHz."""
    return synthetic_result(viz_cbh, 20.0, 1e-3)


@pytest.fixture(scope="session")
def cbh_replay_html(cbh_result_20s, tmp_path_factory):
    """The 20 s run's replay at the default 30 fps, with the ghost."""
    from adaptive_rfpt.visualization import write_replay_html

    return write_replay_html(cbh_result_20s, tmp_path_factory.mktemp("replay") / "replay.html")


@pytest.fixture
def make_result():
    """``make_result(robot, duration=20.0, dt=1e-3, lag=0.3)`` -> SimulationResult."""
    return synthetic_result
