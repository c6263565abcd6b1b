"""A finished or interrupted run is never lost: signals while its outputs are
written, a second signal soon after the first, temporary log files of dead
processes, a failed commit, and a corrupt point of a resumed sweep.

The signals are sent by the process to itself at a precise moment (inside a
patched writer), so each case is deterministic and fast.
"""

from __future__ import annotations

import gc
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from adaptive_rfpt.cli import main
from adaptive_rfpt.simulation import SimulationResult, cycle_log

QUICK = ["--no-figures", "--no-replay", "-q"]

posix = pytest.mark.skipif(os.name != "posix", reason="needs POSIX signals")


def _signal_self(*signums: int) -> None:
    """Send the signals to this process, letting each handler run before the next."""
    for signum in signums:
        os.kill(os.getpid(), signum)
        time.sleep(0.005)  # the handler runs here (or records the signal)


@pytest.fixture
def in_tmp(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    return tmp_path


# -- 1. a signal while the outputs of a finished run are written -------------------------


@posix
@pytest.mark.parametrize("name", ["SIGTERM", "SIGINT"])
def test_a_signal_while_the_replay_is_written_keeps_the_result(name, in_tmp, monkeypatch,
                                                               capsys):
    from adaptive_rfpt.cli import run as cli_run

    signum = getattr(signal, name)
    real = cli_run._write_replay

    def signalled(*args, **kwargs):
        _signal_self(signum)
        real(*args, **kwargs)  # never reached: the handler raised

    monkeypatch.setattr(cli_run, "_write_replay", signalled)
    code = main(["run", "--duration", "0.02", "--out", "o", "-q"])
    err = capsys.readouterr().err
    assert code == 128 + signum, err
    names = sorted(p.name for p in (in_tmp / "o").iterdir())
    assert "result.npz" in names and "summary.json" in names and "replay.html" not in names
    assert "tracking_error.png" in names  # written before the signal
    assert SimulationResult.load(in_tmp / "o" / "result.npz").status == "completed"
    summary = json.loads((in_tmp / "o" / "summary.json").read_text())
    assert summary["missing"] == {"replay.html": f"interrupted by "
                                  f"{'Ctrl-C' if name == 'SIGINT' else name}"}
    assert "result.npz" in summary["files"] and "replay.html" not in summary["files"]
    assert "after the simulation finished: the result and summary are in o; not written: " \
           "replay.html" in err
    assert "Traceback" not in err


@posix
def test_two_sigterms_while_the_figures_are_written_keep_the_result(in_tmp, monkeypatch,
                                                                    capfd):
    """The first SIGTERM comes while the figures are written (half a file on disk),
    the second while the summary is: the result and the summary are kept."""
    from adaptive_rfpt import plotting

    def signalled(result, folder):
        (Path(folder) / "tracking_error.png").write_bytes(b"\x89PNG half")
        _signal_self(signal.SIGTERM)

    from adaptive_rfpt.cli import output_set

    real_write = output_set.write_atomic

    def second(path, data):
        _signal_self(signal.SIGTERM)
        return real_write(path, data)

    monkeypatch.setattr(plotting, "write_result_figures", signalled)
    monkeypatch.setattr(output_set, "write_atomic", second)
    assert main(["run", "--duration", "0.02", "--out", "o", "-q"]) == 143
    err = capfd.readouterr().err
    assert sorted(p.name for p in (in_tmp / "o").iterdir()) == ["result.npz", "summary.json"]
    missing = json.loads((in_tmp / "o" / "summary.json").read_text())["missing"]
    assert sorted(missing) == sorted([f"{stem}.png" for stem in plotting.RESULT_FIGURES]
                                     + ["replay.html"])
    assert "saving the result first (a third signal aborts)" in err
    assert "not written: tracking_error.png" in err and "Traceback" not in err


@posix
def test_a_signal_while_realtime_writes_its_figures_keeps_the_result(in_tmp, monkeypatch,
                                                                    capsys):
    """``realtime`` writes its set as ``run`` does: a SIGTERM while the latency
    histogram is drawn skips it and keeps the result and the summary."""
    from adaptive_rfpt.realtime import figure

    def signalled(run, name):
        _signal_self(signal.SIGTERM)

    monkeypatch.setattr(figure, "latency_figure", signalled)
    assert main(["realtime", "--duration", "0.05", "--out", "o", "-q"]) == 143
    err = capsys.readouterr().err
    names = sorted(p.name for p in (in_tmp / "o").iterdir())
    assert "result.npz" in names and "summary.json" in names and "latency.png" not in names
    summary = json.loads((in_tmp / "o" / "summary.json").read_text())
    assert summary["missing"] == {"latency.png": "interrupted by SIGTERM"}
    assert summary["cycles"] == 50 and set(summary["latency_us"]) == {"p50", "p99", "p999",
                                                                       "max"}
    assert len(SimulationResult.load(in_tmp / "o" / "result.npz").t) == 50
    assert "not written: latency.png" in err and "Traceback" not in err


@posix
def test_a_swallowed_signal_still_stops_the_command(in_tmp, monkeypatch, capsys):
    """A signal whose interrupt never reached the command (raised inside a C
    callback) is still obeyed: the run does not exit 0 as if nothing came."""
    from adaptive_rfpt.cli import run as cli_run

    real = cli_run._write_replay

    def swallowing(*args, **kwargs):
        try:
            _signal_self(signal.SIGTERM)
        except KeyboardInterrupt:
            pass  # what a ctypes callback does with it
        real(*args, **kwargs)

    monkeypatch.setattr(cli_run, "_write_replay", swallowing)
    assert main(["run", "--duration", "0.02", "--no-figures", "--out", "o", "-q"]) == 143
    assert (in_tmp / "o" / "result.npz").is_file() and (in_tmp / "o" / "summary.json").is_file()
    assert "not written: none" in capsys.readouterr().err  # the replay was written after all


# -- 2. a second signal soon after the first ----------------------------------------------


def _interrupt_the_simulation(monkeypatch, first: int) -> None:
    """The first signal arrives while the loop runs, after 50 cycles, and ends it
    at the loop's next progress report."""
    from adaptive_rfpt.simulation.closed_loop import ClosedLoop

    real = ClosedLoop.run

    def run(self, cycles, log, report=None, report_every=0.1):
        real(self, 50, log, None, report_every)
        _signal_self(first)  # held back during the run
        report(self.cycle, 1.0)
        raise AssertionError("the signal did not interrupt")  # pragma: no cover

    monkeypatch.setattr(ClosedLoop, "run", run)


@posix
@pytest.mark.parametrize("first, second", [("SIGINT", "SIGINT"), ("SIGTERM", "SIGTERM"),
                                           ("SIGINT", "SIGTERM")])
@pytest.mark.parametrize("when", ["while the partial result is made", "while it is saved"])
def test_a_second_signal_soon_after_the_first_keeps_the_partial_result(first, second, when,
                                                                       in_tmp, monkeypatch,
                                                                       capfd):
    first, second = getattr(signal, first), getattr(signal, second)
    _interrupt_the_simulation(monkeypatch, first)
    if when == "while it is saved":
        real_save = SimulationResult.save

        def save(self, path):
            _signal_self(second)
            return real_save(self, path)

        monkeypatch.setattr(SimulationResult, "save", save)
    else:
        real_result = cycle_log.CycleLog.result

        def result(self, **kwargs):
            _signal_self(second)
            return real_result(self, **kwargs)

        monkeypatch.setattr(cycle_log.CycleLog, "result", result)
    code = main(["run", "--duration", "0.5", "--out", "o", *QUICK])
    err = capfd.readouterr().err
    assert code == 128 + first, err  # the first signal is the one that stopped the run
    partial = SimulationResult.load(in_tmp / "o" / "result.partial.npz")
    assert partial.status == "interrupted" and len(partial.t) == 50
    assert "saving the result first (a third signal aborts)" in err
    assert "Traceback" not in err


@posix
def test_a_third_signal_aborts_the_save(in_tmp, monkeypatch, capsys):
    _interrupt_the_simulation(monkeypatch, signal.SIGINT)
    real_save = SimulationResult.save

    def save(self, path):
        _signal_self(signal.SIGINT, signal.SIGINT)
        return real_save(self, path)

    monkeypatch.setattr(SimulationResult, "save", save)
    assert main(["run", "--duration", "0.5", "--out", "o", *QUICK]) == 130
    err = capsys.readouterr().err
    assert err.endswith("adaptive-rfpt: interrupted\n") and "Traceback" not in err
    assert not (in_tmp / "o" / "result.partial.npz").exists()  # nothing half-written
    assert not [p for p in (in_tmp / "o").iterdir()]


@posix
def test_a_signal_just_after_the_loop_keeps_the_complete_result(in_tmp, monkeypatch, capsys):
    """The loop had finished when SIGTERM came: the complete result is written."""
    from adaptive_rfpt.simulation import runner

    real = runner.lost_tracking

    def signalled(*args, **kwargs):
        _signal_self(signal.SIGTERM)
        return real(*args, **kwargs)

    monkeypatch.setattr(runner, "lost_tracking", signalled)
    assert main(["run", "--duration", "0.03", "--out", "o", "--no-figures", "-q"]) == 143
    err = capsys.readouterr().err
    result = SimulationResult.load(in_tmp / "o" / "result.npz")
    assert result.status == "completed" and len(result.t) == 300
    assert "stopped by SIGTERM after the simulation finished" in err
    assert "not written: replay.html" in err


# -- 3. temporary log files of dead processes ---------------------------------------------

SPILLING_CHILD = """
import sys, time
from adaptive_rfpt.simulation.cycle_log import SpillFiles
spill = SpillFiles(1000, {"t": None, "q": 3})
print(spill.folder, flush=True)
time.sleep(60)
"""


@pytest.mark.skipif(os.name != "posix", reason="needs SIGKILL")
def test_the_log_files_of_a_killed_process_are_removed_by_the_next_run(tmp_path, monkeypatch):
    env = dict(os.environ, TMPDIR=str(tmp_path))
    child = subprocess.Popen([sys.executable, "-c", SPILLING_CHILD], env=env,
                             stdout=subprocess.PIPE, text=True)
    try:
        folder = Path(child.stdout.readline().strip())
        assert folder.parent == tmp_path and folder.name.startswith(
            f"{cycle_log.SPILL_PREFIX}{child.pid}-")
    finally:
        child.kill()
        child.wait()
    assert folder.is_dir()  # SIGKILL gives it no chance to clean up
    (tmp_path / "unrelated").mkdir()
    alive = tmp_path / f"{cycle_log.SPILL_PREFIX}{os.getppid()}-x"  # a live process's
    alive.mkdir()
    monkeypatch.setattr("tempfile.tempdir", str(tmp_path))
    spill = cycle_log.SpillFiles(10, {"t": None})
    assert not folder.exists()
    assert alive.is_dir() and (tmp_path / "unrelated").is_dir() and spill.folder.is_dir()
    del spill
    gc.collect()
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([alive.name, "unrelated"])


def test_a_failed_log_write_leaves_no_temporary_files(tmp_path, monkeypatch):
    from adaptive_rfpt.scenarios import get_scenario

    monkeypatch.setattr("tempfile.tempdir", str(tmp_path))
    monkeypatch.setattr(cycle_log, "SPILL_BYTES", 0)

    def full(self, name, row, block):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(cycle_log.SpillFiles, "write", full)
    with pytest.raises(OSError, match="No space left on device"):
        get_scenario("paper-nominal").run(duration=0.2)
    gc.collect()
    assert list(tmp_path.iterdir()) == []


def test_a_full_tmpdir_is_one_line_naming_it(in_tmp, monkeypatch, capsys):
    monkeypatch.setattr(cycle_log, "SPILL_BYTES", 0)
    real = cycle_log.SpillFiles.write

    def full(self, name, row, block):
        self._files[name].write = lambda data: (_ for _ in ()).throw(
            OSError(28, "No space left on device"))
        return real(self, name, row, block)

    monkeypatch.setattr(cycle_log.SpillFiles, "write", full)
    assert main(["run", "--duration", "0.2", "--out", "o", *QUICK]) == 1
    err = capsys.readouterr().err
    assert "internal error" not in err and len(err.splitlines()) == 1, err
    assert "No space left on device (a long run's log goes to" in err and "TMPDIR" in err


# -- 4. a failed commit keeps the staged run ---------------------------------------------


def test_a_failed_commit_keeps_the_staged_files(in_tmp, monkeypatch, capsys):
    from adaptive_rfpt.cli import outputs

    real = os.replace

    def failing(src, dst):
        if Path(dst).name == "summary.json" and Path(dst).parent.name == "o":
            raise OSError(5, "Input/output error", str(dst))
        return real(src, dst)

    monkeypatch.setattr(outputs.os, "replace", failing)
    assert main(["run", "--duration", "0.02", "--no-figures", "--out", "o", "-q"]) == 1
    err = capsys.readouterr().err
    kept = [p for p in (in_tmp / "o").iterdir() if p.name.startswith("unsaved-")]
    assert len(kept) == 1 and sorted(p.name for p in kept[0].iterdir()) == ["summary.json"]
    assert "could not put the run's files in place in o: o/summary.json: Input/output " \
           "error" in err
    assert f"the files not moved (summary.json) are kept in {kept[0].relative_to(in_tmp)}" \
           in err
    assert SimulationResult.load(in_tmp / "o" / "result.npz").status == "completed"
    assert json.loads((kept[0] / "summary.json").read_text())["status"] == "completed"


def test_a_folder_where_the_result_goes_is_refused_before_the_run(in_tmp, monkeypatch,
                                                                   capsys):
    from adaptive_rfpt.scenarios import builder

    (in_tmp / "o" / "summary.json").mkdir(parents=True)
    ran = []
    monkeypatch.setattr(builder.BuiltScenario, "run", lambda self, **k: ran.append(1))
    assert main(["run", "--duration", "0.02", "--out", "o", *QUICK]) == 2
    err = capsys.readouterr().err
    assert "o/summary.json is not a file: a run writes its summary.json there" in err
    assert not ran and sorted(p.name for p in (in_tmp / "o").iterdir()) == ["summary.json"]


# -- 5. a corrupt point of a resumed sweep runs again -----------------------------------


def test_a_corrupt_point_result_is_run_again(in_tmp, capsys):
    (in_tmp / "w.toml").write_text(
        '[sweep]\nbase = "paper-nominal-rfpt"\ntransient = 0.01\n[sweep.set]\n'
        'duration = 0.02\n[sweep.grid]\n"gains.Lambda" = [4.0, 6.0]\n')
    argv = ["sweep", "w.toml", "--out", "w", "--workers", "1", "--keep-results",
            "--no-figure", "-q"]
    assert main(argv) == 0
    points = sorted((in_tmp / "w" / "points").glob("*.npz"))
    assert len(points) == 2
    points[0].write_bytes(points[0].read_bytes()[:-200])  # truncated: its zip is broken
    intact = points[1].read_bytes()
    from adaptive_rfpt.sweeps import run_sweep

    result = run_sweep(in_tmp / "w.toml", in_tmp / "w", workers=1, keep_results=True,
                       progress=False, figure=False)
    assert (result.resumed, result.run) == (1, 1)
    assert len(SimulationResult.load(points[0]).t) == 200
    assert points[1].read_bytes() == intact
    np.testing.assert_array_equal(sorted(r["point"] for r in result.rows), [0, 1])
