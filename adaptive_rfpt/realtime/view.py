"""A live Meshcat view of a paced run, at its own lower rate, never in the cycle's way.

The cycle writes ``t, q, qN`` into a preallocated shared block after each send
(:mod:`.state_buffer`: one compiled call, no allocation, no lock: the writer
never waits). A viewer reads the latest state at ``rate`` frames per second and
shows it (the robot at ``q``, its ghost at ``qN``) in a Meshcat viewer.

The viewer runs in a **separate process** by default. In a thread of the
loop's own process it would hold the interpreter's lock (the GIL) while it
serialises a frame, and a cycle that wakes up meanwhile waits for it (at most
the switch interval, 5 ms); a process has its own interpreter, so only the
CPU is shared (``benchmarks/realtime.py`` measures both). ``thread=True``
runs it in a thread, for measurement and for tests.

A viewer that fails (the Meshcat server cannot start, a frame is refused)
stops showing; the loop goes on and :meth:`LiveView.close` reports the error.
The viewer process ignores Ctrl-C (the terminal sends it to the whole process
group): the loop stops it when the run ends, however the run ends, and it ends
itself if the loop's process is gone.
"""

from __future__ import annotations

import math
import multiprocessing
import signal
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from .state_buffer import StateBuffer

#: Default frames per second of the live view.
VIEW_RATE = 30.0
#: How long [s] opening the view waits for the viewer's first page (the viewer
#: process imports Pinocchio and Meshcat, starts a server and loads the meshes).
OPEN_TIMEOUT = 60.0
#: How long [s] closing the view waits for the viewer to stop.
CLOSE_TIMEOUT = 10.0


class Sink(Protocol):
    """Where frames go: ``url`` (the page to open, or ""), ``display(q, qN)``, ``close()``."""

    url: str

    def display(self, q: np.ndarray, qN: np.ndarray) -> None: ...

    def close(self) -> None: ...


@dataclass
class MeshcatScene:
    """Opens the Meshcat view of ``robot`` (a :class:`~adaptive_rfpt.robots.Robot`,
    or its ``spec`` for a viewer process to load): a new local server on
    127.0.0.1 (page on ``web_port``, default the first free port from 7000) or
    the one at ``zmq_url``; the ghost at ``qN`` with ``ghost``; the camera aimed
    at the configurations ``framing`` (M, n), e.g. samples of the nominal motion."""

    robot: Any
    framing: np.ndarray
    ghost: bool = True
    zmq_url: str | None = None
    web_port: int | None = None

    def __call__(self) -> Sink:
        from ..robots import load_robot
        from ..visualization import ReplayScene, default_camera, live_viewer

        robot = load_robot(self.robot) if isinstance(self.robot, dict) else self.robot
        viewer = live_viewer(self.zmq_url, web_port=self.web_port)
        try:
            viewer.visualizer["/meshcat"].delete()
            scene = ReplayScene(viewer.visualizer, robot, ghost=self.ghost)
            scene.set_camera(default_camera(robot, self.framing))
            scene.display(self.framing[0], self.framing[0])
        except BaseException:
            viewer.close()
            raise
        return _MeshcatSink(viewer, scene)


class _MeshcatSink:
    def __init__(self, viewer, scene):
        self.viewer, self.scene, self.url = viewer, scene, viewer.url

    def display(self, q: np.ndarray, qN: np.ndarray) -> None:
        self.scene.display(q, qN)

    def close(self) -> None:
        self.viewer.close()


def push_frames(buffer: StateBuffer, display: Callable[[np.ndarray, np.ndarray], None],
                rate: float, wait: Callable[[float], bool],
                clock: Callable[[], float] = time.monotonic) -> tuple[int, str | None]:
    """Show the latest state of ``buffer`` at ``rate`` [frames/s] until ``wait(s)``
    (which waits at most ``s`` seconds) returns True; a state already shown is not
    sent again. Returns the frames shown and the error that stopped them (None)."""
    q, qN = np.zeros(buffer.n), np.zeros(buffer.n)
    shown, frames, tick = -1, 0, clock()
    while True:
        state = buffer.snapshot(q, qN)
        if state is not None and state[0] != shown:
            try:
                display(q, qN)
            except Exception as exc:  # the loop goes on without its view
                return frames, f"{type(exc).__name__}: {exc}"
            shown, frames = state[0], frames + 1
        tick += 1.0 / rate
        delay = tick - clock()
        if delay <= 0.0:  # a slow frame: the next one at once, no catching up
            tick, delay = clock(), 0.0
        if wait(delay):
            return frames, None


def _describe(exc: BaseException) -> str:
    return " ".join(f"{type(exc).__name__}: {exc}".split())


def _serve(conn, shared, n: int, rate: float, scene: Callable[[], Sink]) -> None:
    """The viewer process: open the sink, report its URL, push frames until the
    loop says stop (or its end of the pipe closes), report the frames."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the loop stops us
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
    try:
        sink = scene()
    except Exception as exc:
        conn.send(("error", _describe(exc)))
        return
    conn.send(("ready", sink.url))
    try:
        frames, error = push_frames(StateBuffer(n, shared), sink.display, rate, conn.poll)
    finally:
        sink.close()
    try:
        conn.send(("done", frames, error))
    except OSError:  # the loop's process is gone
        pass


@dataclass
class ViewReport:
    """What the view did: ``host`` (process or thread), ``rate_hz``, ``url``,
    ``frames`` shown and the ``error`` that stopped it (None)."""

    host: str
    rate_hz: float
    url: str | None = None
    frames: int = 0
    error: str | None = None

    def to_dict(self) -> dict:
        return {"host": self.host, "rate_hz": self.rate_hz, "url": self.url,
                "frames": self.frames, "error": self.error}


@dataclass
class LiveView:
    """The live view of a paced loop (give it to
    :class:`~adaptive_rfpt.realtime.RealtimeLoop` as ``view=``).

    ``scene``: opens the sink (default: a :class:`MeshcatScene`, see
    :meth:`meshcat`); ``n``: the joints; ``rate`` [frames/s]; ``thread``: run
    the viewer in a thread of this process instead of a process of its own;
    ``on_url``: called with the page's URL once the viewer is up; ``on_error``:
    called with the reason when it cannot start.

    State: ``buffer`` (the block the cycle writes) and, once closed, ``report``.
    """

    scene: Callable[[], Sink]
    n: int
    rate: float = VIEW_RATE
    thread: bool = False
    on_url: Callable[[str], object] | None = None
    on_error: Callable[[str], object] | None = None
    open_timeout: float = OPEN_TIMEOUT
    buffer: StateBuffer = field(init=False)
    report: ViewReport = field(init=False)

    def __post_init__(self):
        if not (math.isfinite(self.rate) and self.rate > 0.0):
            raise ValueError(f"the view's rate must be a positive number of frames per "
                             f"second, got {self.rate!r}")
        self.buffer = StateBuffer(self.n)
        self.report = ViewReport("thread" if self.thread else "process", float(self.rate))
        self._process = self._conn = self._thread = None
        self._stop = threading.Event()
        self._done: tuple[int, str | None] | None = None

    @classmethod
    def meshcat(cls, robot, framing: np.ndarray, *, ghost: bool = True,
                zmq_url: str | None = None, web_port: int | None = None,
                **options) -> LiveView:
        """The Meshcat view of ``robot`` (see :class:`MeshcatScene`); ``options``
        as for :class:`LiveView`. A viewer process gets the robot's spec."""
        thread = options.get("thread", False)
        framing = np.atleast_2d(np.asarray(framing, dtype=float))
        scene = MeshcatScene(robot if thread else robot.spec, framing, ghost, zmq_url, web_port)
        return cls(scene, robot.n, **options)

    @property
    def pid(self) -> int | None:
        """The viewer process's id (None: not started, closed, or a thread)."""
        return None if self._process is None else self._process.pid

    @property
    def running(self) -> bool:
        """Whether the viewer is up (opened, not failed at opening, not closed)."""
        return (self._process is not None or self._thread is not None) and \
            self.report.error is None

    def open(self) -> bool:
        """Start the viewer and wait until it shows the page (at most ``open_timeout``
        s). Returns whether it did; if not, ``report.error`` says why (the loop then
        runs without it). A view already open (or failed) is left as it is."""
        if self._process is not None or self._thread is not None or self.report.error:
            return self.running
        try:
            if self.thread:
                self._open_thread()
            else:
                self._open_process()
        except BaseException:  # Ctrl-C while the viewer starts: end it at once
            self._stop.set()
            if self._process is not None:
                self._process.terminate()
                self._end_process()
            raise
        if self.report.error is None and self.on_url is not None and self.report.url:
            self.on_url(self.report.url)
        if self.report.error is not None and self.on_error is not None:
            self.on_error(self.report.error)
        return self.report.error is None

    def _open_thread(self) -> None:
        ready = threading.Event()

        def run() -> None:
            try:
                sink = self.scene()
            except Exception as exc:
                self.report.error = _describe(exc)
                ready.set()
                return
            self.report.url = sink.url
            ready.set()
            try:
                self._done = push_frames(self.buffer, sink.display, self.rate, self._stop.wait)
            finally:
                sink.close()

        self._thread = threading.Thread(target=run, name="live-view", daemon=True)
        self._thread.start()
        if not ready.wait(self.open_timeout):
            self.report.error = f"the viewer did not start within {self.open_timeout:g} s"

    def _open_process(self) -> None:
        context = multiprocessing.get_context("spawn")  # no fork of a process with threads
        self._conn, child = context.Pipe()
        self._process = context.Process(
            target=_serve, name="live-view", daemon=True,
            args=(child, self.buffer.shared, self.n, self.rate, self.scene))
        # The child starts with Ctrl-C blocked (it inherits the mask) until it ignores it.
        previous = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
        try:
            self._process.start()
        finally:
            signal.pthread_sigmask(signal.SIG_SETMASK, previous)
        child.close()
        if not self._conn.poll(self.open_timeout):
            self.report.error = f"the viewer did not start within {self.open_timeout:g} s"
            self._end_process()
            return
        try:
            message = self._conn.recv()
        except EOFError:
            message = ("error", f"the viewer process exited with status "
                                f"{self._process.exitcode}")
        if message[0] == "ready":
            self.report.url = message[1]
        else:
            self.report.error = message[1]
            self._end_process()

    def close(self) -> ViewReport:
        """Stop the viewer (safe to call twice) and return its :attr:`report`."""
        if self._thread is not None:
            self._stop.set()
            self._thread.join(CLOSE_TIMEOUT)
            self._thread = None
        elif self._process is not None:
            try:
                self._conn.send("stop")
                if self._conn.poll(CLOSE_TIMEOUT):
                    message = self._conn.recv()
                    if message[0] == "done":
                        self._done = message[1:]
            except (OSError, EOFError):  # the process is gone
                pass
            if self._done is None and self.report.error is None:
                self._process.join(0.1)
                self.report.error = (f"the viewer process ended early (status "
                                     f"{self._process.exitcode})")
            self._end_process()
        if self._done is not None:
            self.report.frames, error = self._done
            self.report.error = self.report.error or error
            self._done = None
        return self.report

    def _end_process(self) -> None:
        process, self._process = self._process, None
        process.join(CLOSE_TIMEOUT)
        if process.is_alive():
            process.terminate()
            process.join(CLOSE_TIMEOUT)
        self._conn.close()


__all__ = ["OPEN_TIMEOUT", "VIEW_RATE", "LiveView", "MeshcatScene", "Sink", "ViewReport",
           "push_frames"]
