"""A default camera that frames the robot over the whole logged motion.

The workspace is the axis-aligned box [m] around every visual geometry of the
robot at the shown configurations (forward kinematics of ``q`` and ``qN``);
the camera looks at its centre from a fixed 3/4 direction, far enough back
that the whole box fits Meshcat's default field of view.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..robots import Robot

try:  # Pinocchio's collision library (named hpp-fcl before Pinocchio 3.4)
    import coal

    #: Geometry types holding loaded mesh triangles (already scaled by ``meshScale``).
    MESH_TYPES: tuple[type, ...] = (coal.BVHModelBase, coal.ConvexBase)
except ImportError:  # pragma: no cover - without coal Pinocchio draws no primitives
    MESH_TYPES = ()

#: Meshcat's default camera: vertical field of view [deg].
MESHCAT_FOV_DEG = 75.0
#: Direction from the target to the camera (world frame, z up): in front of the
#: x-z plane (where the cart-beam-hamper moves), a little to the right and above.
DEFAULT_DIRECTION = (0.3, -1.0, 0.35)
#: Most configurations whose geometry is used to size the workspace.
MAX_SAMPLES = 200


@dataclass(frozen=True)
class CameraView:
    """Where the camera is and what it looks at (world frame [m], shape (3,) each)."""

    target: np.ndarray
    position: np.ndarray


def _local_boxes(robot: Robot) -> list[tuple[int, np.ndarray]]:
    """(geometry index, 8 corners (8, 3) of its scaled local bounding box) per geometry."""
    boxes = []
    for index, geom in enumerate(robot.visual_model.geometryObjects):
        lo = hi = np.zeros(3)
        shape = geom.geometry
        try:
            shape.computeLocalAABB()
            lo = np.array(shape.aabb_local.min_, dtype=float)
            hi = np.array(shape.aabb_local.max_, dtype=float)
        except Exception:  # a geometry without a box: count its origin only
            pass
        if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
            lo = hi = np.zeros(3)
        # Loaded mesh triangles are scaled already; primitives are not.
        is_mesh = bool(MESH_TYPES) and isinstance(shape, MESH_TYPES)
        scale = np.ones(3) if is_mesh else np.asarray(geom.meshScale, dtype=float)
        corners = (
            np.array(
                [[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])]
            )
            * scale
        )
        boxes.append((index, corners))
    return boxes


def workspace_bounds(robot: Robot, configurations: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper corners (3,) [m] of the box holding the robot's visual
    geometry at every configuration in ``configurations`` (M, n) (at most
    :data:`MAX_SAMPLES` of them, evenly spread, are used)."""
    configurations = np.atleast_2d(np.asarray(configurations, dtype=float))
    if len(configurations) > MAX_SAMPLES:
        pick = np.linspace(0, len(configurations) - 1, MAX_SAMPLES).round().astype(int)
        configurations = configurations[pick]
    model, visual = robot.model, robot.visual_model
    data, gdata = model.createData(), visual.createData()
    boxes = _local_boxes(robot)
    points = []
    for q in configurations:
        pin.forwardKinematics(model, data, q)
        pin.updateGeometryPlacements(model, data, visual, gdata)
        if not boxes:  # no visual geometry: use the joint origins
            points.extend(np.array(data.oMi[i].translation) for i in range(model.njoints))
        for index, corners in boxes:
            placement = gdata.oMg[index]
            points.append(corners @ np.array(placement.rotation).T + placement.translation)
    cloud = np.vstack([np.atleast_2d(p) for p in points])
    return cloud.min(axis=0), cloud.max(axis=0)


def frame_box(
    lower: np.ndarray,
    upper: np.ndarray,
    *,
    direction: tuple[float, float, float] | np.ndarray = DEFAULT_DIRECTION,
    fov_deg: float = MESHCAT_FOV_DEG,
    aspect: float = 4.0 / 3.0,
    margin: float = 1.1,
) -> CameraView:
    """The view from ``direction`` that fits the box ``[lower, upper]`` [m] into a
    perspective camera of vertical field of view ``fov_deg`` and width/height
    ``aspect``, with ``margin`` (> 1) to spare."""
    lower, upper = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
    target = 0.5 * (lower + upper)
    back = np.asarray(direction, dtype=float)
    back = back / np.linalg.norm(back)
    right = np.cross(-back, [0.0, 0.0, 1.0])
    right = right / np.linalg.norm(right)
    up = np.cross(right, -back)
    tan_v = np.tan(np.radians(fov_deg) / 2.0)
    tan_h = tan_v * aspect
    half = 0.5 * (upper - lower)
    corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) * half
    depth = corners @ back
    needed = np.maximum(np.abs(corners @ right) / tan_h, np.abs(corners @ up) / tan_v) + depth
    distance = max(float(needed.max()) * margin, 0.5)
    return CameraView(target=target, position=target + distance * back)


def default_camera(robot: Robot, *configuration_sets: np.ndarray) -> CameraView:
    """The default view of ``robot`` over all configurations in ``configuration_sets``
    (each (M, n), e.g. the shown ``q`` and ``qN``)."""
    stacked = np.vstack([np.atleast_2d(c) for c in configuration_sets])
    lower, upper = workspace_bounds(robot, stacked)
    return frame_box(lower, upper)


#: Scene paths that move together when the scene is re-centred: the robots
#: (Pinocchio draws below ``/meshcat``) and Meshcat's default grid and axes.
RECENTRED_PATHS = ("/meshcat", "/Grid", "/Axes")


def apply_camera(viewer, view: CameraView) -> None:
    """Show ``view`` in Meshcat's default camera, with Meshcat commands only.

    ``viewer`` is a ``meshcat.Visualizer``. Meshcat's orbit controls always aim
    at the world origin (moving the camera rig ``/Cameras/default`` moves the
    camera, not the point it looks at), so the scene is re-centred instead: the
    robots, grid and axes are shifted by ``-view.target``, which puts the
    target at the origin, the point the mouse orbits about. The camera's offset
    is set in its Y-up parent frame ``/Cameras/default/rotated``, where world
    ``(x, y, z)`` reads ``(x, z, -y)``.
    """
    shift = np.eye(4)
    shift[:3, 3] = -np.asarray(view.target, dtype=float)
    for path in RECENTRED_PATHS:
        viewer[path].set_transform(shift)
    dx, dy, dz = (np.asarray(view.position, dtype=float) - view.target).tolist()
    viewer["/Cameras/default/rotated/<object>"].set_property("position", [dx, dz, -dy])
