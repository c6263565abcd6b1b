"""The live Meshcat viewer: server start and stop, scene, playback, errors (localhost only)."""

from __future__ import annotations

import base64
import os
import re
import signal
import socket
import subprocess
import sys
import time
import urllib.parse
import urllib.request

import meshcat
import pytest

from adaptive_rfpt.visualization import (
    ReplayScene,
    SceneRecorder,
    ViewerError,
    live_viewer,
    load_replay_scene,
    play_live,
    play_scene,
    start_server,
)


def exported_commands(html: str) -> list[bytes]:
    """The msgpack commands in Meshcat's static HTML export."""
    return [
        base64.b64decode(b)
        for b in re.findall(r"data:application/octet-binary;base64,([A-Za-z0-9+/=]+)", html)
    ]


def port_of(url: str) -> int:
    return urllib.parse.urlsplit(url).port


def is_listening(port: int) -> bool:
    with socket.socket() as probe:
        probe.settimeout(0.5)
        return probe.connect_ex(("127.0.0.1", port)) == 0


@pytest.fixture
def plain_listener():
    """A localhost TCP port held by something that is not Meshcat."""
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        sock.listen()
        yield sock.getsockname()[1]


class Tee:
    """A Meshcat window that sends every command to two windows."""

    def __init__(self, *windows):
        self.windows = windows

    def send(self, command):
        for window in self.windows:
            window.send(command)


def test_live_server_takes_the_scene_serves_the_page_and_stops(viz_cbh, make_result):
    result = make_result(viz_cbh, duration=1.0)
    with live_viewer() as viewer:
        process = viewer.server.process
        assert process.poll() is None
        assert urllib.parse.urlsplit(viewer.url).hostname == "127.0.0.1"
        scene = load_replay_scene(viewer.visualizer, result, viz_cbh)
        assert isinstance(scene, ReplayScene)
        with urllib.request.urlopen(viewer.url, timeout=5) as response:
            assert response.status == 200
            page = response.read().decode("utf-8")
        assert "MeshCat.Viewer" in page and "main.min.js" in page
        exported = viewer.window.get_scene()  # the server's own static export
        assert b"/meshcat/robot/visuals/hamper_link_0" in b"".join(exported_commands(exported))
        web_port = port_of(viewer.url)
    assert process.poll() is not None, "the meshcat server outlived its viewer"
    assert not is_listening(web_port)


def test_recorded_scene_is_the_scene_the_server_exports(viz_cbh, make_result):
    """The HTML file's commands are exactly those of Meshcat's own static export."""
    result = make_result(viz_cbh, duration=0.5)
    recorder = SceneRecorder()
    with live_viewer() as viewer:
        tee = meshcat.Visualizer(window=Tee(viewer.window, recorder))
        load_replay_scene(tee, result, viz_cbh)
        exported = viewer.window.get_scene()
    assert sorted(exported_commands(exported)) == sorted(recorder.commands())


def test_play_live_plays_and_leaves_no_server(viz_cbh, make_result):
    urls = []
    url = play_live(make_result(viz_cbh, duration=1.0), speed=10.0, open_url_callback=urls.append)
    assert urls == [url] and url.startswith("http://127.0.0.1:")
    assert not is_listening(port_of(url))


def test_ctrl_c_ends_play_live_quietly_and_stops_the_server(viz_cbh, make_result):
    urls = []

    def interrupt(url):
        urls.append(url)
        raise KeyboardInterrupt

    result = make_result(viz_cbh, duration=5.0)
    assert play_live(result, loop=True, open_url_callback=interrupt) == urls[0]
    assert not is_listening(port_of(urls[0]))


def test_play_live_on_a_running_server_leaves_it_running(viz_cbh, make_result):
    server = start_server()
    try:
        url = play_live(
            make_result(viz_cbh, duration=0.5),
            zmq_url=server.zmq_url,
            speed=5.0,
            open_url_callback=lambda u: None,
            ghost=False,
        )
        assert url == server.web_url
        assert server.running
    finally:
        server.stop()
    assert not server.running


def test_busy_web_port_is_a_clear_error(plain_listener):
    start = time.monotonic()
    with pytest.raises(ViewerError, match=rf"port {plain_listener}.*in use"):
        live_viewer(web_port=plain_listener)
    assert time.monotonic() - start < 10


def test_zmq_url_where_no_meshcat_listens_times_out(plain_listener):
    start = time.monotonic()
    with pytest.raises(ViewerError, match=rf"no Meshcat server answered at .*:{plain_listener}"):
        live_viewer(f"tcp://127.0.0.1:{plain_listener}", timeout=0.5)
    assert time.monotonic() - start < 5


def test_malformed_zmq_url_is_a_clear_error():
    with pytest.raises(ViewerError, match="invalid Meshcat server address"):
        live_viewer("not-a-zmq-address", timeout=0.5)


def test_speed_must_be_positive(viz_cbh, make_result):
    with pytest.raises(ValueError, match="speed"):
        play_live(make_result(viz_cbh, duration=0.1), speed=0.0)


class FakeScene:
    """Stands in for a ReplayScene; records the configurations shown."""

    def __init__(self, robot):
        self.robot = robot
        self.shown = []

    def display(self, q, qN=None):
        self.shown.append((q.copy(), qN.copy()))


class FakeClock:
    def __init__(self):
        self.now = 100.0

    def __call__(self):
        return self.now

    def sleep(self, seconds):
        assert seconds > 0
        self.now += seconds


@pytest.mark.parametrize("speed", [0.5, 1.0, 4.0])
def test_playback_runs_at_real_time_times_speed(viz_cbh, make_result, speed):
    result = make_result(viz_cbh, duration=2.0)
    scene, clock = FakeScene(viz_cbh), FakeClock()
    frames = play_scene(scene, result, speed=speed, fps=20.0, clock=clock, sleep=clock.sleep)
    wall = 2.0 / speed
    assert clock.now - 100.0 == pytest.approx(wall, abs=0.051)
    assert frames == len(scene.shown) == pytest.approx(wall * 20 + 1, abs=1)
    first, last = scene.shown[0], scene.shown[-1]
    assert (first[0] == result.q[0]).all() and (last[0] == result.q[-1]).all()
    assert (last[1] == result.qN[-1]).all()


CHILD = """
import sys
import adaptive_rfpt.visualization.server as server
from adaptive_rfpt.visualization import play_live

start = server.start_server

def spy(**kwargs):
    started = start(**kwargs)
    print("SERVER", started.process.pid, flush=True)
    return started

server.start_server = spy
play_live(sys.argv[1], loop=True, wait_for_browser=True,
          open_url_callback=lambda url: print("URL", url, flush=True))
print("CLEAN EXIT", flush=True)
"""


def process_gone(pid: int) -> bool:
    """Whether ``pid`` has ended (a zombie waiting to be reaped counts as ended)."""
    try:
        with open(f"/proc/{pid}/stat") as stat:
            return stat.read().rsplit(")", 1)[1].split()[0] in ("Z", "X")
    except FileNotFoundError:
        return True
    except OSError:
        pass
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    return False


@pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals")
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGKILL], ids=["ctrl-c", "killed"])
def test_no_server_outlives_an_interrupted_or_killed_replay(viz_cbh, make_result, tmp_path, sig):
    """Ctrl-C ends a live replay cleanly; if it is killed, its server ends itself."""
    npz = make_result(viz_cbh, duration=1.0).save(tmp_path / "run.npz")
    child = subprocess.Popen(
        [sys.executable, "-c", CHILD, str(npz)],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    try:
        lines = [child.stdout.readline() for _ in range(2)]
        server_pid = int(next(line.split()[1] for line in lines if line.startswith("SERVER")))
        assert any(line.startswith("URL http://127.0.0.1:") for line in lines), lines
        child.send_signal(sig)
        output = child.communicate(timeout=20)[0]
    finally:
        if child.poll() is None:
            child.kill()
            child.communicate()
    if sig == signal.SIGINT:
        assert child.returncode == 0 and "CLEAN EXIT" in output, output
        assert process_gone(server_pid)
    deadline = time.monotonic() + 5.0
    while not process_gone(server_pid) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert process_gone(server_pid), "the meshcat server outlived its replay"
