"""The replay scene: the robot at ``q`` and, optionally, a translucent ghost at ``qN``.

Both are drawn by Pinocchio's ``MeshcatVisualizer`` from the robot's own
visual geometry, under two Meshcat paths: ``/meshcat/robot`` (actual motion)
and ``/meshcat/nominal`` (the nominal trajectory, tinted and translucent). The
ghost leaves out geometry fixed to the world (it would coincide with the
robot's).
"""

from __future__ import annotations

import contextlib
import io
import warnings
from collections.abc import Sequence

import numpy as np
import pinocchio as pin
from meshcat.animation import Animation
from pinocchio.visualize import MeshcatVisualizer

from ..robots import Robot
from .camera import MESH_TYPES, CameraView, apply_camera

#: Meshcat path (below ``/meshcat``) of the robot following ``q``.
ACTUAL_NODE = "robot"
#: Meshcat path (below ``/meshcat``) of the ghost following ``qN``.
GHOST_NODE = "nominal"
#: Tint mixed into the ghost's colours (RGB in [0, 1]).
DEFAULT_GHOST_TINT = (0.2, 0.85, 0.35)
#: Opacity of the ghost (0 invisible .. 1 opaque).
DEFAULT_GHOST_OPACITY = 0.3


def _as_triangle_mesh(geom) -> None:
    """Make Pinocchio draw ``geom``'s mesh from its loaded triangles (binary
    vertices and faces, one material) instead of the mesh file (text, the file's
    own materials). The loaded triangles already carry the mesh scale."""
    if geom.meshPath and MESH_TYPES and isinstance(geom.geometry, MESH_TYPES):
        geom.meshPath = ""
        geom.meshScale = np.ones(3)


def scene_geometry(
    visual_model,
    *,
    moving_only: bool = False,
    tint: Sequence[float] | None = None,
    opacity: float = 1.0,
    triangle_meshes: bool = False,
) -> pin.GeometryModel:
    """A copy of ``visual_model`` prepared for the scene.

    ``moving_only`` leaves out geometry fixed to the world; ``tint`` (RGB) is
    mixed half-and-half into every colour and ``opacity`` in (0, 1] set, which
    also turns meshes into triangle meshes (a mesh file's own materials would
    ignore the colour); ``triangle_meshes`` does that for all meshes.
    """
    out = pin.GeometryModel()
    for original in visual_model.geometryObjects:
        if moving_only and original.parentJoint == 0:
            continue
        geom = original.copy()
        color = np.array(geom.meshColor, dtype=float)
        if tint is not None:
            color[:3] = np.clip(0.5 * color[:3] + 0.5 * np.asarray(tint, dtype=float), 0.0, 1.0)
        if tint is not None or opacity < 1.0:
            color[3] = opacity
            geom.meshColor = color
            geom.overrideMaterial = True
            _as_triangle_mesh(geom)
        if triangle_meshes:
            _as_triangle_mesh(geom)
        out.addGeometryObject(geom)
    return out


def _quiet(call, *args, **kwargs):
    """Run a Pinocchio visualizer call without its prints and unsupported-geometry warnings."""
    with warnings.catch_warnings(), contextlib.redirect_stdout(io.StringIO()):
        warnings.simplefilter("ignore", UserWarning)
        return call(*args, **kwargs)


class ReplayScene:
    """The robot (and its nominal ghost) loaded into one Meshcat viewer.

    ``viewer`` is a ``meshcat.Visualizer`` (a live server's or an in-memory
    recorder's). ``ghost_tint`` (RGB) is mixed half-and-half into the ghost's own
    colours; ``ghost_opacity`` in (0, 1]. ``compact_meshes`` sends the robot's
    meshes as binary triangle meshes (a few times smaller than mesh files, but
    one colour per mesh instead of the file's materials); the ghost always is.
    """

    def __init__(
        self,
        viewer,
        robot: Robot,
        *,
        ghost: bool = True,
        ghost_tint: Sequence[float] = DEFAULT_GHOST_TINT,
        ghost_opacity: float = DEFAULT_GHOST_OPACITY,
        compact_meshes: bool = False,
    ) -> None:
        if not 0.0 < float(ghost_opacity) <= 1.0:
            raise ValueError(f"ghost_opacity must lie in (0, 1], got {ghost_opacity!r}")
        self.viewer = viewer
        self.robot = robot
        actual = scene_geometry(robot.visual_model, triangle_meshes=compact_meshes)
        self.actual = self._load(actual, ACTUAL_NODE)
        self.ghost: MeshcatVisualizer | None = None
        if ghost:
            nominal = scene_geometry(
                robot.visual_model, moving_only=True, tint=ghost_tint, opacity=float(ghost_opacity)
            )
            self.ghost = self._load(nominal, GHOST_NODE)

    def _load(self, visual_model, node: str) -> MeshcatVisualizer:
        viz = MeshcatVisualizer(self.robot.model, None, visual_model)
        _quiet(viz.initViewer, viewer=self.viewer)
        _quiet(viz.loadViewerModel, rootNodeName=node)
        return viz

    @property
    def visualizers(self) -> list[MeshcatVisualizer]:
        """The Pinocchio visualizers: the robot's, then the ghost's if any."""
        return [self.actual] + ([self.ghost] if self.ghost is not None else [])

    def set_camera(self, view: CameraView) -> None:
        """Use ``view`` as the camera of the scene."""
        apply_camera(self.viewer, view)

    def display(self, q: np.ndarray, qN: np.ndarray | None = None) -> None:
        """Show the robot at ``q`` (n,) and the ghost at ``qN`` (n,)."""
        self.actual.display(np.asarray(q, dtype=float))
        if self.ghost is not None and qN is not None:
            self.ghost.display(np.asarray(qN, dtype=float))

    def animation(self, q_frames: np.ndarray, qN_frames: np.ndarray, fps: float) -> Animation:
        """A Meshcat animation with frame ``k`` (at ``k / fps`` s) showing the robot at
        ``q_frames[k]`` and the ghost at ``qN_frames[k]`` (both (F, n)).

        Tracks of geometry that never moves are left out: the scene already
        holds its pose.
        """
        anim = Animation(default_framerate=fps)
        for k in range(len(q_frames)):
            with anim.at_frame(self.viewer, k) as frame:
                self._display_into(self.actual, frame, q_frames[k])
                if self.ghost is not None:
                    self._display_into(self.ghost, frame, qN_frames[k])
        for path in [p for p, clip in anim.clips.items() if _is_static(clip)]:
            del anim.clips[path]
        return anim

    @staticmethod
    def _display_into(viz: MeshcatVisualizer, frame, q: np.ndarray) -> None:
        # Pinocchio's display() sends set_transform to viz.viewer; pointing that at
        # an animation frame records the placements as key frames instead.
        live = viz.viewer
        viz.viewer = frame
        try:
            viz.display(np.asarray(q, dtype=float))
        finally:
            viz.viewer = live


def _is_static(clip) -> bool:
    for track in clip.tracks.values():
        values = np.asarray(track.values, dtype=float)
        if len(values) and np.ptp(values, axis=0).max() > 1e-12:
            return False
    return True
