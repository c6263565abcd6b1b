"""Write a result's replay as one self-contained HTML file (Meshcat animation player)."""

from __future__ import annotations

import os
from pathlib import Path

import meshcat

from ..atomic import write_atomic
from ..robots import Robot
from ..simulation.result import SimulationResult
from .camera import default_camera
from .frames import DEFAULT_FPS, check_fps, frame_indices
from .recorder import SceneRecorder
from .replay_input import as_result, finite_configurations, robot_for_result
from .scene import ReplayScene
from .static_page import static_html


def replay_commands(
    result: SimulationResult,
    robot: Robot,
    *,
    ghost: bool = True,
    fps: float = DEFAULT_FPS,
    autoplay: bool = True,
    compact_meshes: bool = False,
) -> tuple[list[bytes], int]:
    """The Meshcat commands of the replay scene and its animation, and the
    number of animation frames (``fps`` per second of simulated time)."""
    fps = check_fps(fps)
    indices = frame_indices(result.t, fps)
    neutral = robot.neutral()
    q = finite_configurations(result.q[indices], neutral)
    qN = finite_configurations(result.qN[indices], neutral)
    recorder = SceneRecorder()
    viewer = meshcat.Visualizer(window=recorder)
    scene = ReplayScene(viewer, robot, ghost=ghost, compact_meshes=compact_meshes)
    scene.set_camera(default_camera(robot, q, qN) if ghost else default_camera(robot, q))
    scene.display(q[0], qN[0])
    viewer.set_animation(scene.animation(q, qN, fps), play=autoplay, repetitions=1)
    return recorder.commands(), len(indices)


def write_replay_html(
    result: SimulationResult | str | os.PathLike,
    path: str | os.PathLike,
    *,
    robot: Robot | None = None,
    ghost: bool = True,
    fps: float = DEFAULT_FPS,
    autoplay: bool = True,
    compact_meshes: bool = False,
) -> Path:
    """Write the replay of ``result`` (or of the ``.npz`` file it names) to ``path``.

    The file is one offline HTML page: Meshcat's viewer with the robot's own
    visual geometry following ``q`` and, with ``ghost``, a translucent tinted
    copy following the nominal ``qN``. Its animation holds ``fps`` frames per
    second of simulated time; Meshcat's controls (top right, "Animations") play,
    pause and scrub it, and ``file.html#t=5`` opens it paused at 5 s. ``robot``
    defaults to the one rebuilt from ``result.metadata["robot"]``. With
    ``autoplay`` the animation starts when the page opens. ``compact_meshes``
    embeds mesh robots as binary triangle meshes in one colour per part instead
    of their mesh files. Returns the path written (atomically, with the mode
    the umask gives).
    """
    result = as_result(result)
    robot = robot_for_result(result, robot)
    commands, frames = replay_commands(
        result, robot, ghost=ghost, fps=fps, autoplay=autoplay, compact_meshes=compact_meshes
    )
    legend = f"{robot.name}: solid = actual q(t)"
    if ghost:
        legend += ", translucent green = nominal qN(t)"
    legend += f"; {frames} frames at {fps:g} fps; player: Controls > Animations (top right)"
    page = static_html(commands, title=f"adaptive_rfpt replay: {robot.name}", legend=legend)
    return write_atomic(Path(path), page)
