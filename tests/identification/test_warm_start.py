"""A controller started from an identified estimate (``--model-parameters``,
``model = {parameters = FILE}``)."""

from __future__ import annotations

import numpy as np
import pytest

from adaptive_rfpt.cli.app import main
from adaptive_rfpt.dynamics import make_parameter_space
from adaptive_rfpt.identification import identify
from adaptive_rfpt.identification.outputs import write_outputs
from adaptive_rfpt.identification.warm_start import ParametersFileError, initial_estimate
from adaptive_rfpt.simulation.result import SimulationResult


@pytest.fixture(scope="module")
def parameters_file(ur5_robot, ur5_clean_log, tmp_path_factory):
    out = tmp_path_factory.mktemp("ident")
    write_outputs(identify(ur5_clean_log, ur5_robot), out, "clean log", figure=False)
    return out / "parameters.toml"


def test_run_starts_from_the_identified_plant(parameters_file, ur5_plant, tmp_path,
                                              monkeypatch):
    monkeypatch.chdir(tmp_path)
    code = main(["run", "--robot", "ur5", "--model-parameters", str(parameters_file),
                 "--duration", "0.01", "--dt", "1e-3", "--out", "o", "--no-figures",
                 "--no-replay", "-q"])
    assert code == 0
    result = SimulationResult.load(tmp_path / "o" / "result.npz")
    space = make_parameter_space("base", ur5_plant)  # the run's space (no joint columns)
    truth = space.parameters_of(ur5_plant)
    # The consistent fit of a noise-free log: the plant's Θ up to its regularisation.
    np.testing.assert_allclose(result.theta_hat[0], truth, rtol=1e-3,
                               atol=1e-5 * np.max(np.abs(truth)))
    # In a scenario file, by a path relative to it.
    (tmp_path / "p.toml").write_text(parameters_file.read_text())
    (tmp_path / "s.toml").write_text('name = "w"\nrobot = {name = "ur5"}\n'
                                     'model = {parameters = "p.toml"}\n'
                                     'trajectory = {type = "excitation"}\n'
                                     "duration = 0.01\ndt = 1e-3\n")
    assert main(["run", "s.toml", "--out", "o2", "--no-figures", "--no-replay", "-q"]) == 0
    again = SimulationResult.load(tmp_path / "o2" / "result.npz")
    np.testing.assert_allclose(again.theta_hat[0], result.theta_hat[0], rtol=1e-12)


def test_bad_parameters_files(tmp_path, ur5_robot, ur5_dyn, capsys, monkeypatch):
    space = make_parameter_space("base", ur5_dyn)
    (tmp_path / "bad.toml").write_text('joint_names = ["a"]\n')
    with pytest.raises(ParametersFileError, match="are not the robot's"):
        initial_estimate(tmp_path / "bad.toml", ur5_robot, space)
    (tmp_path / "empty.toml").write_text("[parameters]\n")
    with pytest.raises(ParametersFileError, match="has no parameter"):
        initial_estimate(tmp_path / "empty.toml", ur5_robot, space)
    monkeypatch.chdir(tmp_path)
    code = main(["run", "--robot", "ur5", "--model-parameters", "missing.toml",
                 "--duration", "0.01", "--out", "o"])
    assert code == 2
    assert "names the parameters file" in capsys.readouterr().err
