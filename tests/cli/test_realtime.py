"""``adaptive-rfpt realtime``: the paced loop from the command line (short runs on
the real clock: the timing numbers are checked for their structure, never for
their values, which depend on the machine's load)."""

import json

import numpy as np

from adaptive_rfpt.cli import main
from adaptive_rfpt.realtime.mujoco_robot import MuJoCoRobot
from adaptive_rfpt.simulation import SimulationResult


def test_realtime_writes_result_summary_and_latency_figure(tmp_path, capsys):
    out = tmp_path / "rt"
    assert main(["realtime", "--duration", "0.2", "--out", str(out), "--no-progress"]) == 0
    printed = capsys.readouterr().out
    assert "latency read -> send [us]: p50" in printed
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "completed" and summary["cycles"] == 200
    for key in ("latency_us", "period_us"):
        assert set(summary[key]) == {"p50", "p99", "p999", "max"}
        assert 0 < summary[key]["p50"] <= summary[key]["p99"] <= summary[key]["p999"] \
            <= summary[key]["max"]
    assert 0 <= summary["deadline_misses"] <= 200
    assert summary["rate_hz"] == 1000.0 and summary["machine"]["cpus"] >= 1
    assert summary["scenario"]["name"] == "ur5"
    for name in ("result.npz", "latency.png", "tracking_error.png", "summary.json"):
        assert (out / name).is_file(), name
    result = SimulationResult.load(out / "result.npz")
    assert len(result.t) == 200 and result.dt == 1e-3
    assert result.metadata["timing"]["latency_us"] == summary["latency_us"]


def test_realtime_rate_duration_and_robot_reach_the_loop(tmp_path):
    out = tmp_path / "panda"
    assert main(["realtime", "--robot", "panda", "--rate", "500", "--duration", "0.1",
                 "--out", str(out), "--no-figures", "--quiet"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["cycles"] == 50 and summary["rate_hz"] == 500.0
    assert len(summary["joint_names"]) == 7
    assert not (out / "latency.png").exists()


def test_ctrl_c_keeps_the_result_so_far(tmp_path, monkeypatch, capsys):
    reads = {"n": 0}
    read = MuJoCoRobot.read

    def interrupted_read(self, q, dq):
        reads["n"] += 1
        if reads["n"] == 103:
            raise KeyboardInterrupt
        return read(self, q, dq)

    monkeypatch.setattr(MuJoCoRobot, "read", interrupted_read)
    out = tmp_path / "stopped"
    assert main(["realtime", "--duration", "1", "--out", str(out), "--no-figures"]) == 130
    assert "the result so far is in" in capsys.readouterr().err
    result = SimulationResult.load(out / "result.npz")
    # Reads 1-2 come before the clock starts, read 103 is cycle 100's: rows 0-98 have
    # their response (row 99's was in the read that was interrupted).
    assert result.status == "interrupted" and len(result.t) == 99
    assert np.all(np.isfinite(result.q))
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "interrupted" and summary["cycles"] == 99


def test_bad_rate_is_a_usage_error(capsys):
    assert main(["realtime", "--rate", "0"]) == 2
    assert "--rate" in capsys.readouterr().err
