"""Load a robot (bundled name, URDF path, URDF string or example-robot-data name).

The result is a :class:`Robot`: a Pinocchio model (fixed base, ``nq == nv``),
its visual geometry, the joint names in model order and a JSON-able
description (:attr:`Robot.spec`) from which :func:`load_robot` rebuilds it.

Joints are revolute, prismatic or continuous. A continuous joint (Pinocchio's
``(cos θ, sin θ)`` configuration) is loaded as a revolute joint without
position limits, so every quantity is one number per degree of freedom: the
state advances as ``pin.integrate`` would, errors are angle differences
(:mod:`~adaptive_rfpt.robots.continuous_joints`). Spherical, planar and
free-flyer joints are refused (lock them, or change them in the URDF).

Every loaded model is checked (:mod:`~adaptive_rfpt.robots.validity`): a
physically invalid one (non-finite mass, a joint that moves nothing, a zero
axis) is a :class:`RobotLoadError` naming the link; a dubious one (negative
principal moments, the triangle inequality broken, lower > upper limits)
loads with a :class:`~adaptive_rfpt.robots.validity.PhysicallyDubiousWarning`.
URDF parser errors are reported in one line.
"""

from __future__ import annotations

import contextlib
import io
import os
import sys
import tempfile
import warnings
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from ..errors import InputError
from .cart_beam_hamper import CartBeamHamperParameters, cart_beam_hamper_urdf
from .continuous_joints import ONE_COORDINATE, UNBOUNDED_REVOLUTE, with_revolute_joints
from .validity import PhysicallyDubiousWarning, model_problems

#: Gravity of robots other than the paper plant [m/s^2].
DEFAULT_GRAVITY = 9.81

#: Bundled robots: name -> (URDF file, default gravity [m/s^2]).
BUNDLED = {"cart_beam_hamper": ("cart_beam_hamper.urdf", 10.0)}

#: Fixed-base example-robot-data arms, as named by ``example_robot_data``.
STANDARD_ARMS = ("ur5", "panda", "double_pendulum", "talos_arm", "z1", "xarm7")

#: The joints of TIAGo++'s mobile base: four caster swivels and wheels, the drive
#: wheels and their suspension.
TIAGO_DUAL_BASE = (
    *(f"caster_{side}_{k}_joint" for side in ("back_left", "back_right", "front_left",
                                             "front_right") for k in (1, 2)),
    "suspension_left_joint", "wheel_left_joint", "suspension_right_joint", "wheel_right_joint",
)

#: example-robot-data robots whose loader needs joints locked to make a
#: controllable fixed-base arm: name -> joints locked at the neutral position.
#: bravo7_gripper's finger links have no <inertial>: their joints would move
#: nothing (a singular H), so they are locked. tiago_dual's mobile base is
#: locked: with the base fixed, its two suspension joints carry the whole robot
#: (a gravity load beyond their effort limits, so they sag and the run loses
#: tracking), and its casters and wheels roll on no floor.
DEFAULT_LOCKED_JOINTS = {
    "panda": ("panda_finger_joint1", "panda_finger_joint2"),
    "bravo7_gripper": ("bravo_finger1_joint", "bravo_finger2_joint"),
    "tiago_dual": TIAGO_DUAL_BASE,
}


class RobotLoadError(InputError):
    """A robot could not be loaded; the message names the input and the fix."""


@dataclass
class Robot:
    """A fixed-base robot model with its visual geometry.

    ``model`` is a ``pinocchio.Model`` whose gravity is set; ``visual_model`` a
    ``pinocchio.GeometryModel`` (may be empty); ``spec`` the JSON-able
    description that :func:`load_robot` accepts to build the same robot again.
    """

    name: str
    model: Any
    visual_model: Any
    spec: dict[str, Any] = field(default_factory=dict)
    mesh_dirs: list[str] = field(default_factory=list)
    #: Joints that the URDF declares continuous, loaded as revolute joints
    #: without position limits (:mod:`~adaptive_rfpt.robots.continuous_joints`).
    continuous_joints: list[str] = field(default_factory=list)

    @property
    def n(self) -> int:
        """Number of joints (``nq == nv``)."""
        return int(self.model.nv)

    @property
    def joint_names(self) -> list[str]:
        """Joint names in model order (universe excluded)."""
        return [str(self.model.names[i]) for i in range(1, self.model.njoints)]

    @property
    def gravity(self) -> np.ndarray:
        """Gravity vector of the model [m/s^2], shape (3,)."""
        return np.array(self.model.gravity.linear)

    @property
    def lower_limits(self) -> np.ndarray:
        """Lower position limits, shape (n,)."""
        return np.array(self.model.lowerPositionLimit)

    @property
    def upper_limits(self) -> np.ndarray:
        """Upper position limits, shape (n,)."""
        return np.array(self.model.upperPositionLimit)

    @property
    def effort_limits(self) -> np.ndarray:
        """Effort limits [N or N m], shape (n,)."""
        return np.array(self.model.effortLimit)

    def neutral(self) -> np.ndarray:
        """Neutral configuration, shape (n,)."""
        return np.array(pin.neutral(self.model))


def bundled_urdf_path(name: str) -> Path:
    """Path of a bundled URDF file (works from a checkout and from a wheel)."""
    filename, _ = BUNDLED[name]
    try:
        path = Path(str(resources.files("adaptive_rfpt._robot_files").joinpath(filename)))
    except ModuleNotFoundError:
        # The source tree shadows the installed package (e.g. running from the
        # repository root): the files are in the top-level robots/ folder.
        path = Path(__file__).resolve().parents[2] / "robots" / filename
    return path


def example_robot_data_names() -> list[str]:
    """Names that ``example_robot_data.load`` knows."""
    import example_robot_data

    return sorted(example_robot_data.ROBOTS.keys())


def fixed_base_robots() -> list[str]:
    """The fixed-base example-robot-data robots, sorted (31 with
    example-robot-data 5.0): those whose loader adds no free flyer
    (``free_flyer = False``). Each loads with :func:`load_robot`; the
    floating-base ones (legged robots, humanoids, drones) are refused."""
    from example_robot_data.robots_loader import ROBOTS

    return sorted(name for name, loader in ROBOTS.items()
                  if not getattr(loader, "free_flyer", True))


def available_robots() -> list[str]:
    """Bundled names first, then the example-robot-data names."""
    return list(BUNDLED) + [n for n in example_robot_data_names() if n not in BUNDLED]


def load_robot(
    source: str | os.PathLike | dict,
    *,
    gravity: float | None = None,
    lock_joints: list[str] | tuple[str, ...] | None = None,
    **plant_parameters: float,
) -> Robot:
    """Load a fixed-base robot.

    ``source`` is a bundled name (``"cart_beam_hamper"``), a URDF file path, a
    URDF string (starting with ``<``), an example-robot-data name (``"ur5"``,
    ``"panda"``, ...) or a :attr:`Robot.spec` dictionary. ``gravity`` is the
    magnitude [m/s^2] along -z (10 for the paper plant, 9.81 otherwise by
    default). ``lock_joints`` names joints fixed at the neutral position
    (default for ``panda``: its fingers). Keyword ``plant_parameters``
    (``M, m, theta, L, g``) build the cart-beam-hamper with other values.
    """
    if isinstance(source, dict):
        spec = dict(source)
        kind = spec.pop("kind", None)
        value = spec.pop("source", None)
        if kind is None or value is None:
            raise RobotLoadError(f"robot spec {source!r} needs the keys 'kind' and 'source'")
        gravity = spec.pop("gravity", gravity)
        lock_joints = spec.pop("lock_joints", lock_joints)
        plant_parameters = {**spec.pop("parameters", {}), **plant_parameters}
        if spec:
            raise RobotLoadError(f"robot spec has unknown keys {sorted(spec)}")
        if kind == "urdf_string":
            return _from_urdf_string(value, "<string>", gravity, lock_joints)
        source = value
    if not isinstance(source, (str, os.PathLike)):
        raise RobotLoadError(
            f"a robot is a name, a URDF path or a URDF string, not {type(source).__name__}"
        )
    text = os.fspath(source)
    if not text.strip():
        raise RobotLoadError(
            "the robot source is empty: give a bundled or example-robot-data name, "
            "a URDF path or a URDF string"
        )
    if plant_parameters and text != "cart_beam_hamper":
        raise RobotLoadError(
            f"plant parameters {sorted(plant_parameters)} apply only to 'cart_beam_hamper'"
        )
    if text in BUNDLED:
        return _bundled(text, gravity, lock_joints, plant_parameters)
    if text.lstrip().startswith("<"):
        return _from_urdf_string(text, "<string>", gravity, lock_joints)
    path = Path(text).expanduser()
    if path.suffix.lower() == ".urdf" or os.sep in text or path.exists():
        return _from_urdf_file(path, gravity, lock_joints)
    names = example_robot_data_names()
    if text in names:
        return _from_example_robot_data(text, gravity, lock_joints)
    raise RobotLoadError(
        f"unknown robot {text!r}: give a URDF path or one of the names "
        f"{', '.join(available_robots())}"
    )


def _gravity_vector(gravity: float | None, default: float) -> np.ndarray:
    value = default if gravity is None else float(gravity)
    if not np.isfinite(value):
        raise RobotLoadError(f"gravity must be finite, got {gravity!r}")
    return np.array([0.0, 0.0, -value])


def _bundled(name, gravity, lock_joints, plant_parameters) -> Robot:
    _, default_gravity = BUNDLED[name]
    if plant_parameters:
        try:
            params = CartBeamHamperParameters(**{k: float(v) for k, v in plant_parameters.items()})
        except TypeError as exc:
            raise RobotLoadError(
                f"cart_beam_hamper takes the parameters M, m, theta, L, g: {exc}"
            ) from None
        except ValueError as exc:
            raise RobotLoadError(str(exc)) from None
        g = params.g if gravity is None else gravity
        robot = _from_urdf_string(cart_beam_hamper_urdf(params), name, g, lock_joints)
        robot.spec = {
            "kind": "bundled",
            "source": name,
            "gravity": float(g),
            "parameters": {k: float(v) for k, v in plant_parameters.items()},
        }
    else:
        path = bundled_urdf_path(name)
        g = default_gravity if gravity is None else gravity
        robot = _from_urdf_file(path, g, lock_joints)
        robot.spec = {"kind": "bundled", "source": name, "gravity": float(g)}
    robot.name = name
    if lock_joints:
        robot.spec["lock_joints"] = list(lock_joints)
    return robot


def _from_urdf_file(path: Path, gravity, lock_joints) -> Robot:
    try:
        kind = _not_a_urdf_file(path)
    except (OSError, RuntimeError) as exc:  # a loop of symbolic links, a name too long
        raise RobotLoadError(f"cannot read URDF file {path}: {exc}") from None
    if kind is not None:
        raise RobotLoadError(f"{path} is {kind}, not a URDF file: give the path of a .urdf "
                             "file")
    if not path.is_file():
        raise RobotLoadError(f"URDF file not found: {path}")
    try:
        size = path.stat().st_size
        if size > MAX_URDF_BYTES:
            raise RobotLoadError(f"URDF file {path} has {size} bytes; the limit is "
                                 f"{MAX_URDF_BYTES} ({MAX_URDF_BYTES // 2**20} MiB)")
        with open(path, "rb") as handle:  # read no more than the limit, whatever stat said
            raw = handle.read(MAX_URDF_BYTES + 1)
        if len(raw) > MAX_URDF_BYTES:
            raise RobotLoadError(f"URDF file {path} has more than {MAX_URDF_BYTES} bytes "
                                 f"(the limit, {MAX_URDF_BYTES // 2**20} MiB)")
        text = raw.decode("utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise RobotLoadError(f"cannot read URDF file {path}: {exc}") from None
    robot = _from_urdf_string(text, str(path), gravity, lock_joints, mesh_dirs=[str(path.parent)])
    robot.name = path.stem
    robot.spec = {"kind": "urdf_file", "source": str(path.resolve())}
    if gravity is not None:
        robot.spec["gravity"] = float(gravity)
    if lock_joints:
        robot.spec["lock_joints"] = list(lock_joints)
    return robot


#: The largest URDF file read [bytes] (the biggest example-robot-data URDF has 0.2 MB).
MAX_URDF_BYTES = 64 * 2**20


def _not_a_urdf_file(path: Path) -> str | None:
    """What ``path`` is when it exists but is no regular file (a folder, a device),
    else None."""
    import stat

    if not path.exists():
        return None
    mode = path.stat().st_mode
    if stat.S_ISDIR(mode):
        return "a folder"
    if not stat.S_ISREG(mode):
        return "a device or special file"
    return None


def _from_urdf_string(text, where, gravity, lock_joints, mesh_dirs=None) -> Robot:
    if not text.strip():
        raise RobotLoadError(f"URDF {where} is empty")
    mesh_dirs = list(mesh_dirs or [])
    parser_output: list[str] = []
    try:
        with _native_stderr_captured(parser_output):
            model = pin.buildModelFromXML(text)
    except Exception as exc:  # Pinocchio raises ValueError/RuntimeError from C++
        errors = _parser_errors(parser_output)
        details = f"{'; '.join(errors)} " if errors else ""
        raise RobotLoadError(
            f"malformed URDF {where}: {details}({str(exc).strip()}); fix the URDF"
        ) from None
    # urdfdom reports some errors (e.g. a mass "nan") and goes on without the
    # element: the model would silently lack it.
    errors = _parser_errors(parser_output)
    if errors:
        raise RobotLoadError(f"malformed URDF {where}: {'; '.join(errors)}; fix the URDF")
    try:
        with _native_stderr_captured([]):  # the same parser messages again
            visual = pin.buildGeomFromUrdfString(
                model, text, pin.GeometryType.VISUAL, None, mesh_dirs
            )
    except Exception:
        # Meshes that cannot be found make the visual model empty, not the
        # dynamics unusable.
        visual = pin.GeometryModel()
    name = str(model.name) or "robot"
    robot = Robot(name=name, model=model, visual_model=visual, mesh_dirs=mesh_dirs)
    robot = _finish(robot, where, gravity, lock_joints)
    # Callers loading from a name or a file replace this spec with their own.
    robot.spec = {"kind": "urdf_string", "source": text}
    if gravity is not None:
        robot.spec["gravity"] = float(gravity)
    if lock_joints:
        robot.spec["lock_joints"] = list(lock_joints)
    return robot


def _parser_errors(output: list[str]) -> list[str]:
    """The error messages of urdfdom's output, one string each (without the
    "Error:" prefix and the source line urdfdom adds)."""
    errors = []
    for line in "".join(output).splitlines():
        line = line.strip()
        if line.startswith("Error:"):
            errors.append(line.removeprefix("Error:").strip())
    return errors


@contextlib.contextmanager
def _native_stderr_captured(sink: list[str]):
    """Collect into ``sink`` what C++ code (urdfdom's parser) writes to file
    descriptor 2; ``contextlib.redirect_stderr`` only sees Python writes."""
    try:
        saved = os.dup(2)
    except OSError:  # no file descriptor 2: nothing to capture
        yield
        return
    with tempfile.TemporaryFile() as tmp:
        with contextlib.suppress(Exception):
            sys.stderr.flush()
        os.dup2(tmp.fileno(), 2)
        try:
            yield
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            tmp.seek(0)
            sink.append(tmp.read().decode("utf-8", errors="replace"))


def _from_example_robot_data(name, gravity, lock_joints) -> Robot:
    import example_robot_data

    try:
        with contextlib.redirect_stdout(io.StringIO()):
            wrapper = example_robot_data.load(name)
    except Exception as exc:
        raise RobotLoadError(f"example-robot-data could not load {name!r}: {exc}") from None
    if lock_joints is None:
        lock_joints = DEFAULT_LOCKED_JOINTS.get(name)
    mesh_dirs = []
    with contextlib.suppress(Exception):
        mesh_dirs = [str(Path(example_robot_data.getModelPath(name)).parent)]
    robot = Robot(name=name, model=wrapper.model, visual_model=wrapper.visual_model,
                  mesh_dirs=mesh_dirs)
    robot = _finish(robot, f"example-robot-data {name!r}", gravity, lock_joints)
    robot.spec = {"kind": "example_robot_data", "source": name, "gravity": -robot.gravity[2]}
    if lock_joints:
        robot.spec["lock_joints"] = list(lock_joints)
    return robot


def _finish(robot: Robot, where: str, gravity, lock_joints) -> Robot:
    model = robot.model
    if model.njoints > 1 and "FreeFlyer" in model.joints[1].shortname():
        raise RobotLoadError(
            f"{where} has a floating base; adaptive_rfpt supports only fixed-base robots "
            "(fix the base in the URDF, or choose an arm such as ur5 or panda)"
        )
    if lock_joints:
        robot = _lock(robot, where, lock_joints)
        model = robot.model
    odd = [
        f"{model.names[i]}: {_joint_kind(model.joints[i].shortname())}"
        for i in range(1, model.njoints)
        if model.joints[i].shortname() not in ONE_COORDINATE | UNBOUNDED_REVOLUTE
    ]
    if odd:
        raise RobotLoadError(
            f"{where} has joints that are neither revolute, prismatic nor continuous "
            f"({', '.join(odd)}); adaptive_rfpt needs one coordinate per degree of freedom: "
            "make them revolute, prismatic or continuous joints in the URDF, or lock them "
            "with lock_joints"
        )
    if model.nv == 0:
        raise RobotLoadError(f"{where} has no moving joint")
    model, robot.continuous_joints = with_revolute_joints(model)
    robot.model = model
    invalid, dubious = model_problems(model)
    if invalid:
        raise RobotLoadError(f"{where} is not a physical robot: {'; '.join(invalid)}")
    for message in dubious:
        warnings.warn(f"{where}: {message}", PhysicallyDubiousWarning, stacklevel=4)
    model.gravity.linear = _gravity_vector(gravity, DEFAULT_GRAVITY)
    return robot


#: Readable names of the joint types adaptive_rfpt refuses.
_JOINT_KINDS = {
    "JointModelSpherical": "spherical",
    "JointModelSphericalZYX": "spherical (ZYX)",
    "JointModelPlanar": "planar",
    "JointModelFreeFlyer": "free-flyer",
    "JointModelTranslation": "translation",
}


def _joint_kind(shortname: str) -> str:
    return _JOINT_KINDS.get(shortname, shortname.removeprefix("JointModel"))


def _lock(robot: Robot, where: str, lock_joints) -> Robot:
    model = robot.model
    ids = []
    for joint in lock_joints:
        if not model.existJointName(joint):
            raise RobotLoadError(
                f"cannot lock joint {joint!r}: {where} has the joints "
                f"{', '.join(robot.joint_names)}"
            )
        ids.append(model.getJointId(joint))
    q0 = pin.neutral(model)
    reduced, visual = pin.buildReducedModel(model, robot.visual_model, ids, q0)
    return Robot(name=robot.name, model=reduced, visual_model=visual, spec=robot.spec,
                 mesh_dirs=robot.mesh_dirs)
