"""A long run's log goes to temporary files, not memory, and gives the same result."""

from __future__ import annotations

import gc
from pathlib import Path

import numpy as np
import pytest

from adaptive_rfpt.scenarios import get_scenario
from adaptive_rfpt.simulation import ARRAYS, DivergenceError, SimulationResult, cycle_log
from adaptive_rfpt.simulation.result import mapped_npy_file


@pytest.fixture
def spill_everything(monkeypatch):
    monkeypatch.setattr(cycle_log, "SPILL_BYTES", 0)


def test_a_spilled_log_gives_the_same_result_and_file(tmp_path, monkeypatch):
    in_memory = get_scenario("paper-lugre-rfpt").run(duration=0.2)
    assert not isinstance(in_memory.q, np.memmap)
    monkeypatch.setattr(cycle_log, "SPILL_BYTES", 0)
    spilled = get_scenario("paper-lugre-rfpt").run(duration=0.2)
    for name in ARRAYS:
        value = getattr(spilled, name)
        assert isinstance(value, np.memmap) and not value.flags.writeable, name
        np.testing.assert_array_equal(value, getattr(in_memory, name), err_msg=name)
        assert mapped_npy_file(value) == value.filename  # saved by copying the file
    assert mapped_npy_file(spilled.q[:10]) is None  # a part of it is written as an array
    spilled.save(tmp_path / "spilled.npz")
    back = SimulationResult.load(tmp_path / "spilled.npz")
    for name in ARRAYS:
        np.testing.assert_array_equal(getattr(back, name), getattr(in_memory, name),
                                      err_msg=name)
    folder = Path(spilled.q.filename).parent
    assert folder.is_dir()
    del spilled, value
    gc.collect()
    assert not folder.exists()  # the files go with the result


def test_a_spilled_partial_result_keeps_the_rows_written(tmp_path, spill_everything):
    s = get_scenario("paper-nominal-rfpt")
    wrong = s.replace(gains=dict(s.gains, K_c=1e7), duration=0.5, initial_state="reference")
    with pytest.raises(DivergenceError) as info:
        wrong.run()
    partial = info.value.result
    rows = len(partial.t)
    assert 0 < rows < 5000 and partial.q.shape == (rows, 3)
    partial.save(tmp_path / "partial.npz")
    back = SimulationResult.load(tmp_path / "partial.npz")
    np.testing.assert_array_equal(back.theta_hat, partial.theta_hat)


def test_npy_header_is_fixed_length_and_readable(tmp_path):
    path = tmp_path / "a.npy"
    for shape in [(0,), (600000, 3), (5, 43), (123456789, 101)]:
        header = cycle_log.npy_header(shape)
        assert len(header) == cycle_log.NPY_HEADER_BYTES
        path.write_bytes(header)
        with open(path, "rb") as f:
            assert np.lib.format.read_magic(f) == (1, 0)
            assert np.lib.format.read_array_header_1_0(f) == (shape, False, np.float64)
            assert f.tell() == cycle_log.NPY_HEADER_BYTES
