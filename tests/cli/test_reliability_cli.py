"""``adaptive-rfpt run`` under faults: Ctrl-C, re-running a saved result,
atomic outputs, and the fault reports in the console and summary.json."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from adaptive_rfpt import __version__
from adaptive_rfpt.atomic import write_atomic
from adaptive_rfpt.cli import main
from adaptive_rfpt.plotting import RESULT_FIGURES
from adaptive_rfpt.simulation import ARRAYS, SimulationResult

QUICK = ["--no-figures", "--no-replay", "-q"]

#: A scenario with every reliability feature: saturation forced on, a sensor with
#: noise and faults, a payload event, the RFPT monitor with a fallback.
FEATURED = """\
name = "featured"
duration = 0.1
saturation = true
rfpt_monitor = { fallback = "reset", window = 20 }

[sensor]
dq_noise = 1e-4
seed = 7
faults = [{ type = "nan", start = 0.02, cycles = 3, joints = ["beam"] },
          { type = "drop", start = 0.04, cycles = 2 }]

[[events]]
type = "payload"
time = 0.05
mass = 2.0
inertia = [1.0, 2.0, 1.0]
"""


def _script() -> Path | None:
    candidate = Path(sys.executable).parent / "adaptive-rfpt"
    return candidate if candidate.exists() else None


@pytest.fixture
def in_tmp(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    return tmp_path


@pytest.mark.skipif(_script() is None or os.name != "posix",
                    reason="needs the installed script and POSIX signals")
def test_sigint_after_two_seconds_saves_the_partial_result(tmp_path):
    out = tmp_path / "run"
    process = subprocess.Popen(
        [str(_script()), "run", "--duration", "60", "--no-replay", "--no-figures", "--out",
         str(out)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert "paper-nominal-rfpt" in process.stdout.readline()  # the simulation starts
        time.sleep(2.0)
        process.send_signal(signal.SIGINT)
        _, err = process.communicate(timeout=60)
    finally:
        if process.poll() is None:
            process.kill()
    assert process.returncode == 130, err
    partial = out / "result.partial.npz"
    assert "interrupted at t = " in err and f"is in {partial}" in err
    result = SimulationResult.load(partial)
    assert result.status == "interrupted" and result.message.startswith("interrupted at t = ")
    assert 0 < len(result.t) < 600_000
    assert not (out / "result.npz").exists()


def test_from_result_reproduces_the_run_exactly(in_tmp, capsys):
    (in_tmp / "featured.toml").write_text(FEATURED)
    assert main(["run", "featured.toml", "--out", "first", *QUICK]) == 0
    first = SimulationResult.load(in_tmp / "first" / "result.npz")
    assert first.metadata["version"] == __version__
    assert first.metadata["scenario"]["name"] == "featured"
    assert main(["run", "--from-result", "first/result.npz", "--out", "again", *QUICK]) == 0
    again = SimulationResult.load(in_tmp / "again" / "result.npz")
    for name in ARRAYS:
        np.testing.assert_array_equal(getattr(again, name), getattr(first, name), err_msg=name)
    assert again.metadata["scenario"] == first.metadata["scenario"]
    for key in ("saturation", "sensor_faults", "events", "rfpt_monitor"):
        assert again.metadata[key] == first.metadata[key], key
    # options still apply on top, and the default folder does not overwrite the original
    assert main(["run", "--from-result", "first/result.npz", "--duration", "0.06", *QUICK]) == 0
    shorter = SimulationResult.load(in_tmp / "runs" / "featured-rerun" / "result.npz")
    assert len(shorter.t) == 600
    np.testing.assert_array_equal(shorter.q, first.q[:600])
    # the stored scenario also prints as TOML
    capsys.readouterr()
    assert main(["scenarios", "--show", "first/result.npz"]) == 0
    text = capsys.readouterr().out
    assert 'name = "featured"' in text and "[[events]]" in text and "[[sensor.faults]]" in text


def test_from_result_of_a_result_without_initial_state_starts_on_the_reference(in_tmp):
    """Results written before scenarios had ``initial_state`` started on the nominal
    motion; re-running them still reproduces them exactly."""
    assert main(["run", "paper-nominal", "--duration", "0.02", "--out", "a", *QUICK]) == 0
    result = SimulationResult.load(in_tmp / "a" / "result.npz")
    assert result.metadata["scenario"]["initial_state"] == {"q": [0.0] * 3, "dq": [0.0] * 3}
    old = SimulationResult.load(in_tmp / "a" / "result.npz")
    del old.metadata["scenario"]["initial_state"]
    old.save(in_tmp / "old.npz")
    assert main(["run", "--from-result", "old.npz", "--out", "b", *QUICK]) == 0
    again = SimulationResult.load(in_tmp / "b" / "result.npz")
    assert again.metadata["initial_state"]["source"] == "reference"
    np.testing.assert_array_equal(again.q[0], again.qN[0])
    np.testing.assert_array_equal(again.dq[0], again.dqN[0])


def test_from_result_of_another_version_warns(in_tmp, capsys):
    assert main(["run", "--duration", "0.02", "--out", "a", *QUICK]) == 0
    result = SimulationResult.load(in_tmp / "a" / "result.npz")
    result.metadata["version"] = "0.0.1"
    result.save(in_tmp / "old.npz")
    assert main(["run", "--from-result", "old.npz", "--out", "b", *QUICK]) == 0
    assert "written by adaptive-rfpt 0.0.1" in capsys.readouterr().err


def test_reports_in_the_console_and_the_summary(in_tmp, capsys):
    (in_tmp / "featured.toml").write_text(FEATURED)
    assert main(["run", "featured.toml", "--out", "o", "--no-figures", "--no-replay"]) == 0
    out = capsys.readouterr().out
    assert "torque saturation: on, no joint reached its effort limit" in out
    assert "sensor faults (joint-cycles): detected drop 6, nan 3, held 9" in out
    assert "plant event: payload of 2 kg at t = 0.05 s" in out
    summary = json.loads((in_tmp / "o" / "summary.json").read_text())
    assert summary["sensor_faults"]["injected"] == {"drop": 6, "freeze": 0, "nan": 3}
    assert summary["events"][0]["applied_at"] == pytest.approx(0.05)
    assert summary["saturation"]["limit"] == [1e6, 1e6, 1e6]
    assert summary["rfpt_monitor"]["fallback"] == "reset" and summary["version"] == __version__


def test_saturation_options(in_tmp):
    assert main(["run", "--saturation", "--duration", "0.01", "--out", "on", *QUICK]) == 0
    on = SimulationResult.load(in_tmp / "on" / "result.npz")
    assert on.metadata["scenario"]["saturation"] is True and "saturation" in on.metadata
    assert main(["run", "ur5", "--no-saturation", "--duration", "0.01", "--out", "off",
                 *QUICK]) == 0
    off = SimulationResult.load(in_tmp / "off" / "result.npz")
    assert off.metadata["scenario"]["saturation"] is False and "saturation" not in off.metadata


def test_diverging_run_reports_the_rfpt_and_saves_the_partial_result(in_tmp, capsys):
    (in_tmp / "wrong.toml").write_text("duration = 0.5\n[gains]\nK_c = 1e7\n")
    assert main(["run", "wrong.toml", "--out", "div", *QUICK]) == 1
    err = capsys.readouterr().err
    assert "diverged at t = " in err and "left its convergence region first at t = " in err
    partial = SimulationResult.load(in_tmp / "div" / "result.partial.npz")
    assert partial.status == "diverged" and partial.metadata["rfpt_monitor"]["count"] >= 1


def test_a_full_disk_keeps_the_result_and_names_what_is_missing(in_tmp, monkeypatch, capsys):
    """A figure that does not fit leaves no truncated file, and takes neither the
    result nor the summary with it; the message names what is missing."""
    from matplotlib.figure import Figure

    def broken(self, path, **kwargs):
        Path(path).write_bytes(b"\x89PNG half a file")
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(Figure, "savefig", broken)
    assert main(["run", "--duration", "0.02", "--no-replay", "--out", "o", "-q"]) == 1
    err = capsys.readouterr().err
    assert "could not write tracking_error.png" in err and "No space left on device" in err
    assert "the result and summary are in o" in err
    assert SimulationResult.load(in_tmp / "o" / "result.npz").status == "completed"
    assert sorted(p.name for p in (in_tmp / "o").iterdir()) == ["result.npz", "summary.json"]
    summary = json.loads((in_tmp / "o" / "summary.json").read_text())
    assert summary["files"] == ["result.npz", "summary.json"]
    assert sorted(summary["missing"]) == sorted(f"{stem}.png" for stem in RESULT_FIGURES)
    assert {"tracking_error", "parameters", "convergence", "parameter_ratio"} <= set(
        RESULT_FIGURES)


def test_write_atomic_keeps_the_old_file_when_the_write_fails(tmp_path, monkeypatch):
    target = tmp_path / "summary.json"
    write_atomic(target, '{"old": true}\n')

    def fail(*args):
        raise OSError(5, "Input/output error")

    monkeypatch.setattr(os, "replace", fail)
    with pytest.raises(OSError):
        write_atomic(target, '{"new": tr')
    assert target.read_text() == '{"old": true}\n'
    assert [p.name for p in tmp_path.iterdir()] == ["summary.json"]
