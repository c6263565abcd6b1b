"""A live Meshcat viewer: the server process and a ZeroMQ connection with timeouts.

:func:`start_server` runs Meshcat's server (``ZMQWebSocketBridge``) in a child
process on localhost; :class:`ZmqWindow` talks to a server the way
``meshcat.visualizer.ViewerWindow`` does, but every request has a timeout, so a
port where no Meshcat server answers is an error instead of a hang;
:func:`live_viewer` combines them into a :class:`LiveViewer` that stops the
server it started when closed (also on Ctrl-C).
"""

from __future__ import annotations

import atexit
import collections
import os
import subprocess
import sys
import threading
import time
import weakref
from dataclasses import dataclass, field
from pathlib import Path

import meshcat
import umsgpack
import zmq

from ..errors import InputError

#: Seconds to wait for the server to start and for each reply [s].
DEFAULT_TIMEOUT = 10.0

_SERVER_SCRIPT = Path(__file__).with_name("_server_main.py")
_RUNNING: weakref.WeakSet[MeshcatServer] = weakref.WeakSet()


class PortError(InputError):
    """A port that is not a TCP port (1-65535)."""


class ViewerError(RuntimeError):
    """A live Meshcat viewer could not be started or reached."""


class _Lines(threading.Thread):
    """Collects the lines a child process writes to one pipe (and keeps the pipe drained)."""

    def __init__(self, stream) -> None:
        super().__init__(daemon=True)
        self.stream = stream
        self.lines: collections.deque[str] = collections.deque(maxlen=200)
        self.changed = threading.Condition()

    def run(self) -> None:
        try:
            for raw in iter(self.stream.readline, b""):
                with self.changed:
                    self.lines.append(raw.decode("utf-8", "replace").rstrip())
                    self.changed.notify_all()
        except (OSError, ValueError):  # the pipe was closed under us
            pass
        with self.changed:
            self.changed.notify_all()

    def value(self, key: str) -> str | None:
        """The text after ``key=`` on the first line that starts with it."""
        with self.changed:
            lines = list(self.lines)
        for line in lines:
            if line.startswith(key + "="):
                return line[len(key) + 1 :]
        return None


@dataclass(eq=False)
class MeshcatServer:
    """A Meshcat server child process and its addresses."""

    process: subprocess.Popen
    zmq_url: str
    web_url: str
    _threads: list[_Lines] = field(default_factory=list, repr=False)

    @property
    def running(self) -> bool:
        """Whether the process is still alive."""
        return self.process.poll() is None

    def stop(self, timeout: float = 5.0) -> None:
        """End the process (terminate, then kill after ``timeout`` s) and reap it."""
        if self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(timeout)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        for thread in self._threads:
            thread.join(timeout=1.0)
        for stream in (self.process.stdout, self.process.stderr):
            if stream is not None:
                stream.close()
        _RUNNING.discard(self)


def _await_addresses(process: subprocess.Popen, out: _Lines, timeout: float) -> str | None:
    """Wait until the server printed both addresses; else say what went wrong."""
    deadline = time.monotonic() + timeout
    with out.changed:
        while True:
            error = out.value("error")
            if error is not None:
                return error
            if out.value("zmq_url") and out.value("web_url"):
                return None
            if process.poll() is not None:
                return f"the server exited with status {process.returncode}"
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                return f"the server did not report its addresses within {timeout:g} s"
            out.changed.wait(min(remaining, 0.1))


def check_port(port) -> int:
    """``port`` as an int, or a :class:`PortError` unless it is a TCP port (1-65535)."""
    if isinstance(port, bool) or not isinstance(port, int) or not 1 <= port <= 65535:
        raise PortError(f"web_port must be a TCP port, a whole number from 1 to 65535, "
                        f"got {port!r}")
    return port


def start_server(
    *, web_port: int | None = None, zmq_url: str | None = None, timeout: float = DEFAULT_TIMEOUT
) -> MeshcatServer:
    """Start a Meshcat server on localhost and wait (at most ``timeout`` s) until it listens.

    ``web_port`` fixes the port of the viewer page (default: the first free one
    from 7000); ``zmq_url`` the address it takes commands on (default: the first
    free ``tcp://127.0.0.1:`` port from 6000). A taken port, a crash or a
    silent server is a :class:`ViewerError`; the process is not left behind.
    The server also ends itself when this process dies without stopping it.
    """
    # --parent-pid: the server ends itself if we die without stopping it
    args = [sys.executable, "-u", str(_SERVER_SCRIPT), "--parent-pid", str(os.getpid())]
    if web_port is not None:
        args += ["--web-port", str(check_port(web_port))]
    if zmq_url is not None:
        args += ["--zmq-url", zmq_url]
    process = subprocess.Popen(
        args,
        stdin=subprocess.DEVNULL,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        start_new_session=True,  # Ctrl-C reaches us; we stop the server ourselves
    )
    out, err = _Lines(process.stdout), _Lines(process.stderr)
    out.start()
    err.start()
    server = MeshcatServer(process, "", "", [out, err])
    try:
        problem = _await_addresses(process, out, timeout)
    except BaseException:  # Ctrl-C while waiting: leave no server behind
        server.stop(timeout=1.0)
        raise
    if problem is not None:
        server.stop(timeout=1.0)
        details = "\n".join(list(err.lines)[-10:])
        raise ViewerError(
            f"cannot start the Meshcat server: {problem}" + (f"\n{details}" if details else "")
        )
    server.zmq_url, server.web_url = out.value("zmq_url"), out.value("web_url")
    _RUNNING.add(server)
    return server


@atexit.register
def _stop_leftover_servers() -> None:
    for server in list(_RUNNING):
        server.stop(timeout=1.0)


class ZmqWindow:
    """Connection to a Meshcat server over ZeroMQ, usable as
    ``meshcat.Visualizer(window=...)``; each request waits at most ``timeout`` s."""

    def __init__(self, zmq_url: str, *, timeout: float = DEFAULT_TIMEOUT) -> None:
        self.zmq_url = zmq_url
        self.timeout = float(timeout)
        self._socket: zmq.Socket | None = None
        self._connect()
        reply = self._request(b"url").decode("utf-8", "replace")
        if not reply.startswith(("http://", "https://")):
            self.close()
            raise ViewerError(
                f"the server at {zmq_url} is not a Meshcat server (it answered {reply[:80]!r})"
            )
        self.web_url = reply
        # Like meshcat's own client: reconnect after asking for the URL, which
        # otherwise can stall the server's replies until the next connection.
        self._connect()

    def _connect(self) -> None:
        self.close()
        socket = zmq.Context.instance().socket(zmq.REQ)
        socket.setsockopt(zmq.LINGER, 0)
        socket.setsockopt(zmq.RCVTIMEO, int(self.timeout * 1000))
        socket.setsockopt(zmq.SNDTIMEO, int(self.timeout * 1000))
        try:
            socket.connect(self.zmq_url)
        except zmq.ZMQError as exc:
            socket.close()
            raise ViewerError(f"invalid Meshcat server address {self.zmq_url!r}: {exc}") from None
        self._socket = socket

    def _request(self, *frames: bytes) -> bytes:
        if self._socket is None:
            raise ViewerError(f"the connection to the Meshcat server at {self.zmq_url} is closed")
        try:
            self._socket.send_multipart(list(frames))
            return self._socket.recv()
        except zmq.Again:
            self.close()  # a REQ socket without its reply cannot be used again
            raise ViewerError(
                f"no Meshcat server answered at {self.zmq_url} within {self.timeout:g} s "
                "(is one running there? is another program using that port?)"
            ) from None

    def send(self, command) -> None:
        """Send one Meshcat command (an object with ``lower()``)."""
        data = command.lower()
        reply = self._request(
            data["type"].encode("utf-8"),
            data.get("path", "").encode("utf-8"),
            umsgpack.packb(data),
        )
        if reply != b"ok":
            raise ViewerError(f"the Meshcat server refused {data['type']}: {reply[:200]!r}")

    def get_scene(self) -> str:
        """The server's static HTML export of its current scene."""
        return self._request(b"get_scene").decode("utf-8")

    def wait_for_browser(self, timeout: float | None = None, poll: float = 0.2) -> None:
        """Block until a browser shows the viewer, at most ``timeout`` s (default:
        no limit; Ctrl-C interrupts)."""
        if self._socket is None:
            raise ViewerError(f"the connection to the Meshcat server at {self.zmq_url} is closed")
        self._socket.send(b"wait")
        deadline = None if timeout is None else time.monotonic() + timeout
        while not self._socket.poll(int(poll * 1000)):
            if deadline is not None and time.monotonic() > deadline:
                self.close()
                raise ViewerError(f"no browser opened the viewer within {timeout:g} s")
        self._socket.recv()
        # The server answers "wait" from outside its ZeroMQ event handler, after
        # which it may not notice the next request on this connection: reconnect.
        self._connect()

    def close(self) -> None:
        """Close the connection (the server keeps running)."""
        if self._socket is not None:
            self._socket.close(linger=0)
            self._socket = None


class LiveViewer:
    """A ``meshcat.Visualizer`` on a live server; closing it stops a server it started.

    Use as a context manager, or call :meth:`close`.
    """

    def __init__(self, window: ZmqWindow, server: MeshcatServer | None = None) -> None:
        self.window = window
        self.server = server
        self.visualizer = meshcat.Visualizer(window=window)

    @property
    def url(self) -> str:
        """Address of the viewer page, to open in a browser."""
        return self.window.web_url

    def close(self) -> None:
        """Disconnect, and stop the server if this viewer started it."""
        self.window.close()
        if self.server is not None:
            self.server.stop()

    def __enter__(self) -> LiveViewer:
        return self

    def __exit__(self, *exc_info) -> None:
        self.close()


def live_viewer(
    zmq_url: str | None = None, *, web_port: int | None = None, timeout: float = DEFAULT_TIMEOUT
) -> LiveViewer:
    """A live viewer: on the Meshcat server at ``zmq_url`` (e.g. one started with
    ``meshcat-server``), or on a new local server (page on ``web_port``, default
    the first free port from 7000) that closing the viewer stops.

    ``with live_viewer() as viewer: ... viewer.url ...``
    """
    if zmq_url is not None and web_port is not None:
        raise ValueError("web_port applies to a server started here, not to one at zmq_url")
    server = None if zmq_url is not None else start_server(web_port=web_port, timeout=timeout)
    try:
        window = ZmqWindow(zmq_url or server.zmq_url, timeout=timeout)
    except BaseException:
        if server is not None:
            server.stop()
        raise
    return LiveViewer(window, server)
