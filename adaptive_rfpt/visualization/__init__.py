"""Layer 6: Meshcat replays of simulation results.

* :func:`write_replay_html` — one self-contained, offline HTML file with
  Meshcat's animation player (play, pause, scrub).
* :func:`play_live` — play in a live Meshcat viewer (browser), real time × speed.
* :func:`robot_for_result` — the robot a result logged (from its metadata).

The robot follows the logged ``q``; a translucent ghost follows the nominal
``qN`` (``ghost=False`` hides it).
"""

from .camera import CameraView, default_camera, frame_box, workspace_bounds
from .frames import DEFAULT_FPS, MAX_FRAMES, ReplayError, check_frames, frame_indices
from .live import load_replay_scene, play_live, play_scene
from .recorder import SceneRecorder
from .replay_html import replay_commands, write_replay_html
from .replay_input import as_result, robot_for_result
from .scene import ACTUAL_NODE, GHOST_NODE, ReplayScene
from .server import (
    LiveViewer,
    MeshcatServer,
    PortError,
    ViewerError,
    ZmqWindow,
    check_port,
    live_viewer,
    start_server,
)

__all__ = [
    "ACTUAL_NODE",
    "DEFAULT_FPS",
    "MAX_FRAMES",
    "GHOST_NODE",
    "CameraView",
    "LiveViewer",
    "MeshcatServer",
    "PortError",
    "ReplayError",
    "ReplayScene",
    "SceneRecorder",
    "ViewerError",
    "ZmqWindow",
    "as_result",
    "check_frames",
    "check_port",
    "default_camera",
    "frame_box",
    "frame_indices",
    "live_viewer",
    "load_replay_scene",
    "play_live",
    "play_scene",
    "replay_commands",
    "robot_for_result",
    "start_server",
    "workspace_bounds",
    "write_replay_html",
]
