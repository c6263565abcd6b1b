"""Play a result in a live Meshcat viewer (a browser tab), in real time × speed."""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable

import numpy as np

from ..robots import Robot
from ..simulation.result import SimulationResult
from .camera import default_camera
from .frames import DEFAULT_FPS, check_fps, frame_indices, sample_at
from .replay_input import as_result, finite_configurations, robot_for_result
from .scene import ReplayScene
from .server import DEFAULT_TIMEOUT, live_viewer

#: Most frames per second of wall-clock time sent to a live viewer.
LIVE_FPS = 60.0


def load_replay_scene(
    visualizer, result: SimulationResult, robot: Robot, *, ghost: bool = True
) -> ReplayScene:
    """Replace the viewer's robots by ``robot`` (and its ghost), aim the camera at
    the logged motion and show the first logged sample."""
    visualizer["/meshcat"].delete()
    scene = ReplayScene(visualizer, robot, ghost=ghost)
    shown = frame_indices(result.t, DEFAULT_FPS)
    neutral = robot.neutral()
    q = finite_configurations(result.q[shown], neutral)
    qN = finite_configurations(result.qN[shown], neutral)
    scene.set_camera(default_camera(robot, q, qN) if ghost else default_camera(robot, q))
    scene.display(q[0], qN[0])
    return scene


def play_scene(
    scene: ReplayScene,
    result: SimulationResult,
    *,
    speed: float = 1.0,
    fps: float = LIVE_FPS,
    clock: Callable[[], float] = time.monotonic,
    sleep: Callable[[float], None] = time.sleep,
) -> int:
    """Play ``result`` once in ``scene``: simulated time runs ``speed`` times as
    fast as the wall clock, at most ``fps`` frames per wall-clock second (frames
    are skipped rather than the replay slowed down). Returns the frames shown."""
    fps = check_fps(fps)
    neutral = scene.robot.neutral()
    q = finite_configurations(result.q, neutral)
    qN = finite_configurations(result.qN, neutral)
    t = np.asarray(result.t, dtype=float)
    start = next_tick = clock()
    shown = 0
    while True:
        now = t[0] + speed * (clock() - start)
        k = int(sample_at(t, min(now, t[-1])))
        scene.display(q[k], qN[k])
        shown += 1
        if now >= t[-1]:
            return shown
        next_tick += 1.0 / fps
        delay = next_tick - clock()
        if delay > 0:
            sleep(delay)
        else:
            next_tick = clock()


def play_live(
    result: SimulationResult | str | os.PathLike,
    *,
    robot: Robot | None = None,
    zmq_url: str | None = None,
    speed: float = 1.0,
    loop: bool = False,
    ghost: bool = True,
    open_url_callback: Callable[[str], object] = print,
    web_port: int | None = None,
    wait_for_browser: bool = False,
    browser_timeout: float | None = None,
    timeout: float = DEFAULT_TIMEOUT,
) -> str:
    """Play ``result`` (or the ``.npz`` file it names) in a live Meshcat viewer.

    Starts a local Meshcat server (or uses the one at ``zmq_url``), passes the
    page's URL to ``open_url_callback`` (default: print it), with
    ``wait_for_browser`` waits until a browser shows the page (at most
    ``browser_timeout`` s, else a :class:`~.server.ViewerError`; default: no limit),
    then plays at real time × ``speed``, over and over with ``loop``. Ctrl-C
    ends the replay quietly. A server started here is stopped on return,
    however it returns. ``robot`` defaults to the one rebuilt from
    ``result.metadata["robot"]``; ``web_port`` fixes the page's port;
    ``timeout`` [s] bounds the server's start-up and each request. Returns the
    URL.
    """
    result = as_result(result)
    robot = robot_for_result(result, robot)
    speed = float(speed)
    if not math.isfinite(speed) or speed <= 0.0:
        raise ValueError(f"speed must be a positive finite factor, got {speed!r}")
    viewer = live_viewer(zmq_url, web_port=web_port, timeout=timeout)
    try:
        open_url_callback(viewer.url)
        scene = load_replay_scene(viewer.visualizer, result, robot, ghost=ghost)
        if wait_for_browser:
            viewer.window.wait_for_browser(browser_timeout)
        while True:
            play_scene(scene, result, speed=speed)
            if not loop:
                break
    except KeyboardInterrupt:
        pass
    finally:
        viewer.close()
    return viewer.url
