"""Result object: metrics and the .npz file format."""

import json
import zipfile

import numpy as np
import pytest

from adaptive_rfpt.scenarios import get_scenario
from adaptive_rfpt.simulation import ARRAYS, ResultFileError, SimulationResult


@pytest.fixture(scope="module")
def result():
    return get_scenario("paper-nominal-rfpt").run(duration=0.02)


def test_save_load_round_trip(result, tmp_path):
    path = result.save(tmp_path / "sub" / "result.npz")
    assert sorted(p.name for p in path.parent.iterdir()) == ["result.npz"]  # no temporary left
    loaded = SimulationResult.load(path)
    for name in ARRAYS:
        np.testing.assert_array_equal(getattr(loaded, name), getattr(result, name))
    assert loaded.joint_names == result.joint_names
    assert loaded.metadata == json.loads(json.dumps(result.metadata))
    assert loaded.metadata["scenario"]["name"] == "paper-nominal-rfpt"
    assert loaded.metadata["robot"]["source"] == "cart_beam_hamper"
    with np.load(path) as data:
        assert {
            "t",
            "q",
            "dq",
            "ddq",
            "qN",
            "e",
            "S",
            "tau",
            "ddq_des",
            "a",
            "theta_hat",
            "metadata",
        } <= set(data.files)


def test_metrics(result):
    mask = result.window(0.01)
    np.testing.assert_allclose(result.max_abs_error(0.01), np.abs(result.e[mask]).max(axis=0))
    np.testing.assert_allclose(result.rms_error(0.01), np.sqrt((result.e[mask] ** 2).mean(axis=0)))
    perr = result.parameter_error()
    np.testing.assert_allclose(
        perr[0],
        np.linalg.norm([30, 115, 30, 40, 200]) / np.linalg.norm([20, 60, 20, 40, 200]),
        rtol=1e-12,
    )
    summary = result.summary(transient=0.01)
    assert summary["status"] == "completed"
    assert summary["max_abs_error"] == pytest.approx(result.max_abs_error(0.01).tolist())
    json.dumps(summary)


def test_bad_files(tmp_path):
    with pytest.raises(ResultFileError, match="not found"):
        SimulationResult.load(tmp_path / "missing.npz")
    corrupt = tmp_path / "corrupt.npz"
    corrupt.write_bytes(b"PK\x03\x04 this is not a zip")
    with pytest.raises(ResultFileError, match="cannot read result file"):
        SimulationResult.load(corrupt)
    other = tmp_path / "other.npz"
    np.savez(other, x=np.ones(3))
    with pytest.raises(ResultFileError, match="not an adaptive_rfpt result: it lacks t"):
        SimulationResult.load(other)
    truncated = tmp_path / "truncated.npz"
    good = tmp_path / "good.npz"
    get_scenario("paper-nominal").run(duration=0.01).save(good)
    truncated.write_bytes(good.read_bytes()[:-200])
    with pytest.raises(ResultFileError):
        SimulationResult.load(truncated)
    assert zipfile.is_zipfile(good)
