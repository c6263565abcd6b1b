"""Sweep execution backends: a worker that dies, Ctrl-C, bad arguments."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from adaptive_rfpt.sweeps import SweepError, run_sweep
from adaptive_rfpt.sweeps.backends import (
    DaskBackend,
    ProcessBackend,
    SerialBackend,
    make_backend,
)
from adaptive_rfpt.sweeps.worker import PointTask, run_point


def test_a_worker_that_dies_fails_its_point_only(monkeypatch):
    # spawned workers import the point function by name: they inherit sys.path
    monkeypatch.syspath_prepend(str(Path(__file__).resolve().parent))
    from sweep_test_helpers import quick_or_crash

    tasks = [PointTask(i, f"key{i}", {}, 0.0) for i in range(5)]
    outcomes = dict((t.index, o) for t, o in ProcessBackend(2, quick_or_crash).run(tasks))
    assert sorted(outcomes) == [0, 1, 2, 3, 4]
    assert outcomes[1]["status"] == "failed"
    assert "worker process died" in outcomes[1]["message"]
    for i in (0, 2, 3, 4):
        assert outcomes[i]["status"] == "completed" and outcomes[i]["max_abs_error"] == [i]


def test_run_point_reports_bad_points_instead_of_raising():
    outcome = run_point(PointTask(0, "k", {"name": "x", "controller": "nope"}, 0.0))
    assert outcome["status"] == "failed" and "controller: is 'nope'" in outcome["message"]
    assert outcome["wall_time"] >= 0


def test_make_backend():
    assert isinstance(make_backend("local", workers=1), SerialBackend)
    assert make_backend("local", workers=3).workers == 3
    assert isinstance(make_backend("dask", scheduler="tcp://127.0.0.1:1"), DaskBackend)
    for kwargs, message in (({"executor": "slurm"}, "unknown executor 'slurm'"),
                            ({"workers": 0}, "workers must be"),
                            ({"scheduler": "tcp://x:1"}, "needs executor='dask'")):
        with pytest.raises(ValueError, match=message):
            make_backend(**kwargs)


def test_no_scheduler_at_the_address(tmp_path):
    dask = pytest.importorskip("dask")
    pytest.importorskip("distributed")
    sweep = tmp_path / "s.toml"
    sweep.write_text('[sweep]\nbase = "paper-nominal"\ntransient = 0.01\n'
                     '[sweep.set]\nduration = 0.02\n')
    # a port nobody listens on: connecting fails fast
    with dask.config.set({"distributed.comm.timeouts.connect": "1s"}), \
            pytest.raises(SweepError, match="cannot connect to the Dask scheduler"):
        run_sweep(sweep, tmp_path / "out", executor="dask", scheduler="tcp://127.0.0.1:9",
                  progress=False)


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc")
def test_ctrl_c_stops_the_workers_keeps_the_rows_and_resumes(tmp_path, child_pids):
    sweep = tmp_path / "s.toml"
    sweep.write_text('[sweep]\nbase = "paper-nominal-rfpt"\ntransient = 0.1\n'
                     '[sweep.set]\nduration = 0.6\n'
                     '[sweep.grid]\n"gains.Lambda" = [4.0, 6.0, 8.0, 10.0, 12.0, 14.0]\n')
    out = tmp_path / "out"
    command = [sys.executable, "-m", "adaptive_rfpt", "sweep", str(sweep), "--out", str(out),
               "--workers", "2", "--no-figure"]
    proc = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    table = out / "results.csv"
    deadline = time.monotonic() + 60
    children: set[int] = set()
    while time.monotonic() < deadline and proc.poll() is None:
        children |= child_pids(proc.pid)
        if table.is_file() and len(table.read_text().splitlines()) >= 2:
            break
        time.sleep(0.05)
    assert proc.poll() is None, proc.communicate()
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 130, err
    assert "interrupted" in err and "resume" in err
    done = len(table.read_text().splitlines()) - 1
    assert 1 <= done < 6
    time.sleep(0.5)
    alive = [pid for pid in children if Path(f"/proc/{pid}").exists()
             and "Z" not in (Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0])]
    assert not alive, f"worker processes left running: {alive}"
    again = subprocess.run(command, capture_output=True, text=True, timeout=120)
    assert again.returncode == 0, again.stderr
    assert f"({done} resumed, {6 - done} run)" in again.stderr
    assert len(table.read_text().splitlines()) == 7
    assert os.path.exists(out / "sweep.json")
