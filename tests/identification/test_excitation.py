"""Excitation design: the Fourier series, the designed motion's condition number and
limits, the trajectory file and the scenario type that runs it."""

from __future__ import annotations

import numpy as np
import pytest

from adaptive_rfpt.cli.app import main
from adaptive_rfpt.identification.excitation import (
    ExcitationFileError,
    ExcitationSettings,
    design_excitation,
    read_excitation,
    sampled,
    write_excitation,
)
from adaptive_rfpt.simulation.result import SimulationResult
from adaptive_rfpt.trajectories import fourier_trajectory


def test_fourier_series_of_swevers():
    rng = np.random.default_rng(0)
    a, b = rng.standard_normal((2, 3, 4))
    f, q0 = 0.2, np.array([0.1, -0.2, 0.3])
    traj = fourier_trajectory(a, b, f, q0)
    w = 2 * np.pi * f * np.arange(1, 5)
    for t in (0.0, 0.7, 3.1):
        q = q0 + np.sum(a / w * np.sin(w * t) - b / w * np.cos(w * t), axis=1)
        dq = np.sum(a * np.cos(w * t) + b * np.sin(w * t), axis=1)
        got = traj(t)
        np.testing.assert_allclose(got[0], q, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(got[1], dq, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(sampled(traj, np.array([t]))[2][0], got[2], rtol=1e-12,
                                   atol=1e-12)
    # Periodic with the base period.
    np.testing.assert_allclose(traj(1.3)[0], traj(1.3 + 1 / f)[0], rtol=0, atol=1e-12)


@pytest.fixture(scope="module")
def ur5_excitation(ur5_robot):
    return design_excitation(ur5_robot, ExcitationSettings(starts=1, iterations=3))


def test_designed_excitation_beats_the_default_within_the_limits(ur5_excitation):
    assert ur5_excitation.condition <= ur5_excitation.default_condition / 5
    for kind, share in ur5_excitation.limit_use.items():
        assert 0.0 < share <= 1.0, kind


def test_trajectory_file_round_trip_and_scenario(ur5_excitation, ur5_robot, tmp_path,
                                                 monkeypatch):
    path = write_excitation(ur5_excitation, tmp_path / "traj.toml", "ur5")
    back = read_excitation(path, ur5_robot.joint_names)
    for t in (0.0, 2.5):
        np.testing.assert_allclose(back(t)[0], ur5_excitation.trajectory()(t)[0], rtol=1e-14)
    (tmp_path / "s.toml").write_text('name = "f"\nrobot = {name = "ur5"}\n'
                                     'trajectory = {type = "fourier", file = "traj.toml"}\n'
                                     "duration = 0.05\ndt = 1e-3\n")
    monkeypatch.chdir(tmp_path)
    assert main(["run", "s.toml", "--out", "o", "--no-figures", "--no-replay", "-q"]) == 0
    result = SimulationResult.load(tmp_path / "o" / "result.npz")
    np.testing.assert_allclose(result.qN[20], back(float(result.t[20]))[0], rtol=0, atol=1e-12)


def test_bad_trajectory_files(tmp_path, ur5_robot, capsys, monkeypatch):
    (tmp_path / "bad.toml").write_text('type = "fourier"\nbase_frequency = 0.1\n')
    with pytest.raises(ExcitationFileError, match="no key 'offsets'"):
        read_excitation(tmp_path / "bad.toml")
    monkeypatch.chdir(tmp_path)
    (tmp_path / "s.toml").write_text('name = "f"\nrobot = {name = "ur5"}\n'
                                     'trajectory = {type = "fourier", file = "none.toml"}\n')
    assert main(["run", "s.toml", "--out", "o"]) == 2
    assert "trajectory.file: names the trajectory file 'none.toml'" in capsys.readouterr().err
