"""Faults of the environment rather than of a file or key: a full disk or stdout
(exit 1, one line: not bad input), a read-only folder, a server that is no Dask
scheduler, a deleted working directory, odd settings of Matplotlib, numba and the
locale. Every case is one error line and never "internal error"."""

from __future__ import annotations

import errno
import io
import os
import socket
import subprocess
import sys
import threading
from pathlib import Path

import numpy as np
import pytest

from adaptive_rfpt.cli import main
from adaptive_rfpt.scenarios import get_scenario

QUICK = ["--no-figures", "--no-replay", "-q"]
SWEEP = ('[sweep]\nbase = "paper-nominal-rfpt"\ntransient = 0.01\n[sweep.set]\n'
         'duration = 0.02\n[sweep.grid]\n"gains.Lambda" = [5.0]\n')


def _one_error_line(err: str) -> None:
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("adaptive-rfpt: error: "), err
    assert "internal error" not in err and "Traceback" not in err


@pytest.fixture
def in_tmp(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    return tmp_path


@pytest.fixture(scope="module")
def short_result(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("env") / "r.npz"
    get_scenario("paper-nominal").run(duration=0.01).save(path)
    return path


def test_a_full_disk_while_the_replay_is_written_exits_1(in_tmp, short_result, monkeypatch,
                                                         capsys):
    from adaptive_rfpt import visualization

    def full(*args, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device", "r.html")

    monkeypatch.setattr(visualization, "write_replay_html", full)
    assert main(["replay", str(short_result), "--html", "r.html"]) == 1
    err = capsys.readouterr().err
    _one_error_line(err)
    assert "could not write r.html: r.html: No space left on device" in err


class _FullStdout(io.StringIO):
    def write(self, text):
        raise OSError(errno.ENOSPC, "No space left on device")

    def fileno(self):
        raise io.UnsupportedOperation("no file descriptor")


@pytest.mark.parametrize("argv", [["scenarios", "--show", "paper-nominal"], ["robots"],
                                  ["run", "--duration", "0.01", "--out", "o", "--no-figures",
                                   "--no-replay"]])
def test_stdout_that_cannot_be_written_exits_1(argv, in_tmp, monkeypatch, capsys):
    monkeypatch.setattr(sys, "stdout", _FullStdout())
    code = main(argv)
    err = capsys.readouterr().err
    assert code == 1, err
    _one_error_line(err)
    assert "cannot write to the standard output: No space left on device" in err


def test_a_read_only_sweep_folder_is_refused_before_the_sweep(in_tmp, monkeypatch, capsys):
    import tempfile

    (in_tmp / "w.toml").write_text(SWEEP)
    assert main(["sweep", "w.toml", "--out", "w", "--workers", "1", "-q", "--no-figure"]) == 0
    real = tempfile.TemporaryFile

    def read_only(*args, dir=None, **kwargs):
        if dir is not None and Path(dir).name == "w":
            raise OSError(errno.EROFS, "Read-only file system")
        return real(*args, dir=dir, **kwargs)

    monkeypatch.setattr(tempfile, "TemporaryFile", read_only)
    for extra in ([], ["--overwrite"]):  # resumed, or replaced
        assert main(["sweep", "w.toml", "--out", "w", "-q", *extra]) == 2
        err = capsys.readouterr().err
        _one_error_line(err)
        assert "the output folder w is not writable: Read-only file system" in err


def test_os_errors_are_reported_by_their_cause():
    from adaptive_rfpt.cli.exits import os_error_report

    assert os_error_report(OSError(errno.ENOSPC, "No space left on device", "a.csv")) == (
        1, "could not write a.csv: No space left on device")
    code, message = os_error_report(OSError(errno.EROFS, "Read-only file system", "w"))
    assert code == 2 and message.startswith("cannot use w: the file system is read-only")
    code, message = os_error_report(OSError(errno.ENAMETOOLONG, "File name too long", "x"))
    assert code == 2 and "at most 255 bytes" in message


# -- a server at the scheduler address that is not a Dask scheduler (loopback only) ------


class _FakeServer:
    """A TCP server on 127.0.0.1: to each client it sends ``banner`` (``"silent"``:
    nothing, ``"close"``: it closes the connection at once)."""

    def __init__(self, banner):
        self.socket = socket.create_server(("127.0.0.1", 0))
        self.port = self.socket.getsockname()[1]
        self.banner = banner
        self.clients: list[socket.socket] = []
        threading.Thread(target=self._serve, daemon=True).start()

    def _serve(self):
        while True:
            try:
                client, _ = self.socket.accept()
            except OSError:
                return
            if self.banner == "close":
                client.close()
                continue
            self.clients.append(client)
            if self.banner != "silent":
                client.sendall(self.banner)

    def close(self):
        for client in self.clients:
            client.close()
        self.socket.close()


@pytest.mark.parametrize("banner, fragment", [
    (b"SSH-2.0-OpenSSH_9.6\r\n", "is not a Dask scheduler: its first message declares "
                                 "3256153323631825747 bytes (a handshake has at most 1048576)"),
    ("silent", "sent no Dask handshake within 0.5 s (the limit)"),
    ("close", "closed the connection before its handshake"),
])
def test_a_server_that_is_not_a_dask_scheduler_is_refused(banner, fragment, in_tmp,
                                                          monkeypatch, capsys):
    pytest.importorskip("distributed")
    from adaptive_rfpt.sweeps import backends

    monkeypatch.setattr(backends, "HANDSHAKE_TIMEOUT", 0.5)
    (in_tmp / "w.toml").write_text(SWEEP)
    server = _FakeServer(banner)
    try:
        code = main(["sweep", "w.toml", "--out", "w", "-q", "--scheduler",
                     f"tcp://127.0.0.1:{server.port}"])
    finally:
        server.close()
    err = capsys.readouterr().err
    assert code == 2, err
    _one_error_line(err)
    assert fragment in err


# -- the process's environment ------------------------------------------------------------


def _cli(args: list[str], cwd: Path, **env) -> subprocess.CompletedProcess:
    environment = {**os.environ, **env}
    return subprocess.run([sys.executable, "-m", "adaptive_rfpt", *args], cwd=cwd,
                          env=environment, capture_output=True, text=True, timeout=300)


def test_a_deleted_working_directory_is_one_line(tmp_path):
    gone = tmp_path / "gone"
    gone.mkdir()
    code = ("import os, sys, runpy\nos.chdir(sys.argv[1])\nos.rmdir(sys.argv[1])\n"
            "sys.argv = ['adaptive-rfpt', 'run', '--duration', '0.01']\n"
            "from adaptive_rfpt.cli import main\nsys.exit(main())\n")
    process = subprocess.run([sys.executable, "-c", code, str(gone)], capture_output=True,
                             text=True, timeout=120)
    assert process.returncode == 2, process.stderr
    _one_error_line(process.stderr)
    assert "the working directory cannot be read" in process.stderr


def test_a_bogus_matplotlib_backend_does_not_matter(tmp_path):
    process = _cli(["run", "--duration", "0.01", "--out", "o", "--no-replay", "-q"], tmp_path,
                   MPLBACKEND="bogus")
    assert process.returncode == 0, process.stderr
    assert (tmp_path / "o" / "tracking_error.png").is_file()


def test_the_bundled_urdf_reads_as_utf8_in_any_locale(tmp_path):
    process = _cli(["run", "--duration", "0.01", "--out", "o", *QUICK], tmp_path,
                   PYTHONUTF8="0", LC_ALL="C", LANG="C")
    assert process.returncode == 0, process.stderr


ONE_JOINT = """<robot name="twö"><link name="base"/>
  <joint name="hinge" type="revolute"><parent link="base"/><child link="arm"/>
    <axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="50" velocity="10"/></joint>
  <link name="arm"><inertial><origin xyz="0.3 0 0"/><mass value="2"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/></inertial></link></robot>
"""


def test_a_non_ascii_robot_name_on_an_ascii_terminal(tmp_path):
    (tmp_path / "robé.urdf").write_text(ONE_JOINT, encoding="utf-8")
    process = _cli(["run", "--robot", "robé.urdf", "--duration", "0.01", "--out", "o",
                    "--no-figures", "--no-replay"], tmp_path, PYTHONIOENCODING="ascii")
    assert process.returncode == 0, process.stderr
    assert "rob\\xe9" in process.stdout  # escaped, not an internal error
    process = _cli(["run", "--robot", "nowhére.urdf"], tmp_path, PYTHONIOENCODING="ascii")
    assert process.returncode == 2
    _one_error_line(process.stderr)


@pytest.mark.skipif(os.environ.get("ADAPTIVE_RFPT_NO_NUMBA", "") not in ("", "0"),
                    reason="needs numba's cache")
def test_a_corrupt_kernel_cache_names_the_folder_to_remove(tmp_path):
    from adaptive_rfpt.kernels import kernel_cache_dir

    real = kernel_cache_dir()
    get_scenario("paper-nominal").run(duration=0.001)  # the cache holds the kernels
    indexes = list(real.rglob("*.nbi"))
    assert indexes
    copy = tmp_path / "cache"
    for index in indexes:  # the same cache, every index truncated
        target = copy / real.name / index.relative_to(real)
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_bytes(index.read_bytes()[:7])
    process = _cli(["run", "--duration", "0.01", "--out", "o", *QUICK], tmp_path,
                   NUMBA_CACHE_DIR=str(copy))
    assert process.returncode == 2, process.stderr
    _one_error_line(process.stderr)
    assert "the cache of compiled kernels is corrupt" in process.stderr
    assert f"remove {copy / real.name} (it is rebuilt by the next run)" in process.stderr


@pytest.mark.slow
def test_numba_switched_off_runs_as_plain_python(tmp_path):
    process = _cli(["run", "--duration", "0.005", "--out", "o", *QUICK], tmp_path,
                   NUMBA_DISABLE_JIT="1")
    assert process.returncode == 0, process.stderr
    from adaptive_rfpt.simulation import SimulationResult

    assert SimulationResult.load(tmp_path / "o" / "result.npz").metadata["compiled"] is False


# -- the Python API -----------------------------------------------------------------------


def test_the_python_api_names_its_bad_arguments():
    from adaptive_rfpt.scenarios import ScenarioError, load_scenario

    with pytest.raises(ScenarioError, match="load_scenario needs the path of a scenario file, "
                                            "got NoneType"):
        load_scenario(None)
    s = get_scenario("paper-nominal").replace(initial_state={"q": np.array([0.0, 0.1, 0.0])},
                                              duration=np.float64(0.5), log_every=np.int64(2))
    assert s.initial_state == {"q": [0.0, 0.1, 0.0]} and s.log_every == 2
    assert type(s.duration) is float


def test_plot_and_replay_read_a_bounded_number_of_rows(short_result, in_tmp, monkeypatch,
                                                       capsys):
    from adaptive_rfpt.cli import plot, replay

    monkeypatch.setattr(plot, "MAX_RESULT_ROWS", 50)
    monkeypatch.setattr(replay, "MAX_RESULT_ROWS", 50)
    for argv in (["plot", str(short_result), "--out", "figs"],
                 ["replay", str(short_result), "--html", "r.html"]):
        assert main(argv) == 2
        err = capsys.readouterr().err
        _one_error_line(err)
        assert "holds 100 logged rows; the limit is 50 rows: re-run it with a larger " \
               "log_every" in err
    assert not (in_tmp / "figs").exists() and not (in_tmp / "r.html").exists()


def test_a_full_disk_during_a_sweep_exits_1_naming_the_table(in_tmp, monkeypatch, capsys):
    from adaptive_rfpt.sweeps import table

    (in_tmp / "w.toml").write_text(SWEEP)

    def full(path, mode="r", *args, **kwargs):
        if "a" in mode:
            raise OSError(errno.ENOSPC, "No space left on device")
        return open(path, mode, *args, **kwargs)

    monkeypatch.setattr(table, "open", full, raising=False)  # the table's appends fail
    assert main(["sweep", "w.toml", "--out", "w", "--workers", "1", "-q"]) == 1
    err = capsys.readouterr().err
    _one_error_line(err)
    assert f"could not write {Path('w') / 'results.csv'}: No space left on device" in err
