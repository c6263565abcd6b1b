"""``adaptive-rfpt realtime``: the paced loop from the command line (short runs on
the real clock: the timing numbers are checked for their structure, never for
their values, which depend on the machine's load)."""

import errno
import json
import os
import socket

import numpy as np
import pytest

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


def test_scheduling_and_pacing_options_reach_the_summary(tmp_path):
    allowed = os.sched_getaffinity(0)
    cpu = min(allowed)
    out = tmp_path / "pinned"
    assert main(["realtime", "--duration", "0.1", "--cpu", str(cpu), "--spin", "150",
                 "--out", str(out), "--no-figures", "--quiet"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["scheduling"] == {"policy": "SCHED_OTHER", "priority": None, "cpus": [cpu],
                                     "memory_locked": False}
    assert summary["pacing"] == {"spin_us": 150.0, "spin_only": False}
    assert set(summary["parts_us"]) == {"read", "compute", "send"}
    assert os.sched_getaffinity(0) == allowed  # undone after the cycles
    out = tmp_path / "spinning"
    assert main(["realtime", "--duration", "0.05", "--spin-only", "--out", str(out),
                 "--no-figures", "--quiet"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["pacing"] == {"spin_us": None, "spin_only": True}
    assert "scheduling" not in summary


def test_a_refused_priority_is_a_usage_error_before_anything_is_written(tmp_path, monkeypatch,
                                                                         capsys):
    def refuse(pid, policy, param):
        raise PermissionError(errno.EPERM, "Operation not permitted")

    monkeypatch.setattr(os, "sched_setscheduler", refuse)
    out = tmp_path / "refused"
    assert main(["realtime", "--priority", "50", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "SCHED_FIFO priority 50 was refused" in err and "CAP_SYS_NICE" in err
    assert len(err.strip().splitlines()) == 1
    assert not out.exists()


@pytest.mark.parametrize("argv, option", [
    (["--priority", "0"], "--priority"), (["--priority", "100"], "--priority"),
    (["--spin", "-1"], "--spin"), (["--view-rate", "0"], "--view-rate"),
    (["--spin", "10", "--spin-only"], "--spin-only")])
def test_bad_scheduling_and_view_options_are_usage_errors(argv, option, capsys):
    assert main(["realtime", *argv]) == 2
    assert option in capsys.readouterr().err


def test_the_help_names_the_library_defaults():
    from adaptive_rfpt.cli.realtime import HELP_SPIN_US, HELP_VIEW_RATE
    from adaptive_rfpt.realtime.pacing import SPIN
    from adaptive_rfpt.realtime.view import VIEW_RATE

    assert HELP_SPIN_US == SPIN * 1e6 and HELP_VIEW_RATE == VIEW_RATE


@pytest.mark.slow  # the viewer process starts (imports Pinocchio, Meshcat) before it fails
def test_a_view_that_cannot_start_is_reported_and_the_run_goes_on(tmp_path, capsys):
    with socket.socket() as taken:  # the page's port is in use: the viewer cannot start
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        out = tmp_path / "no-view"
        assert main(["realtime", "--duration", "0.1", "--view-port", str(port),
                     "--out", str(out), "--no-figures", "--no-progress"]) == 0
    err = capsys.readouterr().err
    assert "the live view cannot start" in err and "the run goes on without it" in err
    assert err.count("live view") == 1  # said once, when it failed
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "completed" and summary["cycles"] == 100
    assert summary["view"]["frames"] == 0 and str(port) in summary["view"]["error"]
