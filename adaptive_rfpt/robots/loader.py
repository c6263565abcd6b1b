"""Load a robot (bundled name, URDF path, URDF string or example-robot-data name).

The result is a :class:`Robot`: a Pinocchio model (fixed base, ``nq == nv``),
its visual geometry, the joint names in model order and a JSON-able
description (:attr:`Robot.spec`) from which :func:`load_robot` rebuilds it.

Joints are revolute, prismatic or continuous. A continuous joint (Pinocchio's
``(cos θ, sin θ)`` configuration) is loaded as a revolute joint without
position limits, so every quantity is one number per degree of freedom: the
state advances as ``pin.integrate`` would, errors are angle differences
(:mod:`~adaptive_rfpt.robots.continuous_joints`). Spherical, planar and
free-flyer joints are refused (lock them, or change them in the URDF); a
floating base (example-robot-data's free flyer) is welded to the world with
``fix_base``. A ``.xacro`` file is expanded first (the ``xacro`` package).
Visual meshes are found through ``package_path`` and stand-in shapes replace
those that are not (:mod:`~adaptive_rfpt.robots.meshes`); joints are locked
(:func:`reduced_geometry` keeps every visual) before the model is checked.

Every loaded model is checked (:mod:`~adaptive_rfpt.robots.validity`): a
physically invalid one (non-finite mass, a joint that moves nothing, a zero
axis) is a :class:`RobotLoadError` naming the link; a dubious one (negative
principal moments, the triangle inequality broken, lower > upper limits)
loads with a :class:`~adaptive_rfpt.robots.validity.PhysicallyDubiousWarning`.
URDF parser errors are reported in one line.
"""

from __future__ import annotations

import contextlib
import dataclasses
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
from .meshes import (
    MissingMesh,
    MissingMeshWarning,
    missing_mesh_message,
    search_folders,
    with_resolved_meshes,
)
from .urdf_limits import JointLimitWarning, zero_limit_message, zero_limits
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
    # The same arm on two vehicles (floating bases: --fix-base).
    "bluevolta_bravo7_gripper": ("bravo_finger1_joint", "bravo_finger2_joint"),
    "falcon_bravo7_gripper": ("bravo_finger1_joint", "bravo_finger2_joint"),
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
    #: Visual meshes that were not found (a stand-in shape shows each one).
    missing_meshes: list[MissingMesh] = field(default_factory=list)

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

    @property
    def velocity_limits(self) -> np.ndarray:
        """Velocity limits [rad/s or m/s], shape (n,) (0: none given)."""
        return np.array(self.model.velocityLimit)

    @property
    def joint_damping(self) -> np.ndarray:
        """The URDF's ``<dynamics damping>`` [N m s/rad or N s/m], shape (n,)."""
        return np.array(self.model.damping)

    @property
    def joint_friction(self) -> np.ndarray:
        """The URDF's ``<dynamics friction>`` (Coulomb level) [N m or N], shape (n,)."""
        return np.array(self.model.friction)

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


def floating_base_robots() -> list[str]:
    """The floating-base example-robot-data robots, sorted (41 with
    example-robot-data 5.0): those whose loader adds a free flyer. Each needs
    ``load_robot(name, fix_base=True)`` (``--fix-base``)."""
    from example_robot_data.robots_loader import ROBOTS

    return sorted(name for name, loader in ROBOTS.items()
                  if getattr(loader, "free_flyer", True))


def available_robots() -> list[str]:
    """Bundled names first, then the example-robot-data names."""
    return list(BUNDLED) + [n for n in example_robot_data_names() if n not in BUNDLED]


def load_robot(
    source: str | os.PathLike | dict,
    *,
    gravity: float | None = None,
    lock_joints: list[str] | tuple[str, ...] | None = None,
    package_path: list[str] | tuple[str, ...] | None = None,
    fix_base: bool = False,
    root_pose: list[float] | tuple[float, ...] | None = None,
    **plant_parameters: float,
) -> Robot:
    """Load a fixed-base robot.

    ``source`` is a bundled name (``"cart_beam_hamper"``), a URDF or xacro file
    path (``.xacro``: expanded with the ``xacro`` package, the ``[xacro]``
    extra), a URDF string (starting with ``<``), an example-robot-data name
    (``"ur5"``, ``"panda"``, ...) or a :attr:`Robot.spec` dictionary.
    ``gravity`` is the magnitude [m/s^2] along -z (10 for the paper plant, 9.81
    otherwise by default). ``lock_joints`` names joints fixed at the neutral
    position (default for ``panda``: its fingers); they are locked before the
    model is checked. ``package_path``: folders that ``package://`` mesh URIs
    and xacro's ``$(find PKG)`` are searched in (:mod:`.meshes`). ``fix_base``
    welds a floating base to the world at ``root_pose`` (``[x, y, z]`` [m] or
    ``[x, y, z, roll, pitch, yaw]`` [m, rad]; default the origin). Keyword
    ``plant_parameters`` (``M, m, theta, L, g``) build the cart-beam-hamper
    with other values.
    """
    if isinstance(source, dict):
        spec = dict(source)
        kind = spec.pop("kind", None)
        value = spec.pop("source", None)
        if kind is None or value is None:
            raise RobotLoadError(f"robot spec {source!r} needs the keys 'kind' and 'source'")
        gravity = spec.pop("gravity", gravity)
        lock_joints = spec.pop("lock_joints", lock_joints)
        package_path = spec.pop("package_path", package_path)
        fix_base = bool(spec.pop("fix_base", fix_base))
        root_pose = spec.pop("root_pose", root_pose)
        plant_parameters = {**spec.pop("parameters", {}), **plant_parameters}
        if spec:
            raise RobotLoadError(f"robot spec has unknown keys {sorted(spec)}")
        if kind == "urdf_string":
            options = LoadOptions(gravity, lock_joints, package_path, fix_base, root_pose)
            return _recorded(_from_urdf_string(value, "<string>", options), options)
        source = value
    options = LoadOptions(gravity, lock_joints, package_path, fix_base, root_pose)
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
        return _recorded(_bundled(text, options, plant_parameters), options)
    if text.lstrip().startswith("<"):
        return _recorded(_from_urdf_string(text, "<string>", options), options)
    path = Path(text).expanduser()
    if path.suffix.lower() in (".urdf", ".xacro") or os.sep in text or path.exists():
        return _recorded(_from_urdf_file(path, options), options)
    names = example_robot_data_names()
    if text in names:
        return _recorded(_from_example_robot_data(text, options), options)
    raise RobotLoadError(
        f"unknown robot {text!r}: give a URDF path or one of the names "
        f"{', '.join(available_robots())}"
    )


@dataclass(frozen=True)
class LoadOptions:
    """What :func:`load_robot` does to the robot besides reading it (see there)."""

    gravity: float | None = None
    lock_joints: list[str] | tuple[str, ...] | None = None
    package_path: list[str] | tuple[str, ...] | None = None
    fix_base: bool = False
    root_pose: list[float] | tuple[float, ...] | None = None


def _recorded(robot: Robot, options: LoadOptions) -> Robot:
    """``robot`` with the options that rebuild it in its spec."""
    if options.gravity is not None and "gravity" not in robot.spec:
        robot.spec["gravity"] = float(options.gravity)
    if options.lock_joints:
        robot.spec["lock_joints"] = list(options.lock_joints)
    if options.package_path:
        robot.spec["package_path"] = [str(Path(p).expanduser().resolve())
                                      for p in options.package_path]
    if options.fix_base:
        robot.spec["fix_base"] = True
        if options.root_pose is not None:
            robot.spec["root_pose"] = [float(x) for x in options.root_pose]
    return robot


def _gravity_vector(gravity: float | None, default: float) -> np.ndarray:
    value = default if gravity is None else float(gravity)
    if not np.isfinite(value):
        raise RobotLoadError(f"gravity must be finite, got {gravity!r}")
    return np.array([0.0, 0.0, -value])


def _bundled(name, options: LoadOptions, plant_parameters) -> Robot:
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
        g = params.g if options.gravity is None else options.gravity
        robot = _from_urdf_string(cart_beam_hamper_urdf(params), name,
                                  dataclasses.replace(options, gravity=g))
        robot.spec = {
            "kind": "bundled",
            "source": name,
            "gravity": float(g),
            "parameters": {k: float(v) for k, v in plant_parameters.items()},
        }
    else:
        path = bundled_urdf_path(name)
        g = default_gravity if options.gravity is None else options.gravity
        robot = _from_urdf_file(path, dataclasses.replace(options, gravity=g))
        robot.spec = {"kind": "bundled", "source": name, "gravity": float(g)}
    robot.name = name
    return robot


def _from_urdf_file(path: Path, options: LoadOptions) -> Robot:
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
        if path.suffix.lower() == ".xacro":
            text = expand_xacro(path, options.package_path or ())
        else:
            with open(path, "rb") as handle:  # read no more than the limit, whatever stat said
                raw = handle.read(MAX_URDF_BYTES + 1)
            if len(raw) > MAX_URDF_BYTES:
                raise RobotLoadError(f"URDF file {path} has more than {MAX_URDF_BYTES} bytes "
                                     f"(the limit, {MAX_URDF_BYTES // 2**20} MiB)")
            text = raw.decode("utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise RobotLoadError(f"cannot read URDF file {path}: {exc}") from None
    robot = _from_urdf_string(text, str(path), options, urdf_dir=path.parent)
    robot.name = path.name.removesuffix(".xacro").removesuffix(".urdf").removesuffix(".URDF")
    robot.spec = {"kind": "urdf_file", "source": str(path.resolve())}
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


def _from_urdf_string(text, where, options: LoadOptions, urdf_dir: Path | None = None) -> Robot:
    if not text.strip():
        raise RobotLoadError(f"URDF {where} is empty")
    mesh_dirs = [str(urdf_dir)] if urdf_dir is not None else []
    parser_output: list[str] = []
    try:
        with _native_stderr_captured(parser_output):
            model = pin.buildModelFromXML(text)
    except Exception as exc:  # Pinocchio raises ValueError/RuntimeError from C++
        errors = _parser_errors(parser_output)
        details = f"{'; '.join(errors)} " if errors else ""
        hint = (" (a xacro file? give it the name FILE.urdf.xacro)"
                if "xacro" in text[:2000] else "")
        raise RobotLoadError(
            f"malformed URDF {where}: {details}({str(exc).strip()}); fix the URDF{hint}"
        ) from None
    # urdfdom reports some errors (e.g. a mass "nan") and goes on without the
    # element: the model would silently lack it.
    errors = _parser_errors(parser_output)
    if errors:
        raise RobotLoadError(f"malformed URDF {where}: {'; '.join(errors)}; fix the URDF")
    visual_text, missing = with_resolved_meshes(text, urdf_dir, options.package_path or ())
    try:
        with _native_stderr_captured([]):  # the same parser messages again
            visual = pin.buildGeomFromUrdfString(
                model, visual_text, pin.GeometryType.VISUAL, None, mesh_dirs
            )
    except Exception as exc:  # noqa: BLE001 - e.g. a mesh file that cannot be read
        # The dynamics stay usable; the replay shows no robot, and says why.
        warnings.warn(f"{where}: no visual model ({str(exc).strip()}): the replay shows no "
                      "robot; check the URDF's <visual> elements", MissingMeshWarning,
                      stacklevel=4)
        visual = pin.GeometryModel()
    name = str(model.name) or "robot"
    robot = Robot(name=name, model=model, visual_model=visual, mesh_dirs=mesh_dirs,
                  missing_meshes=list(missing))
    robot = _finish(robot, where, options)
    if missing:  # (a refused robot says only why it is refused)
        warnings.warn(missing_mesh_message(where, missing), MissingMeshWarning, stacklevel=4)
    zero = zero_limit_message(where, zero_limits(text, robot.joint_names))
    if zero:
        warnings.warn(zero, JointLimitWarning, stacklevel=4)
    # Callers loading from a name or a file replace this spec with their own.
    robot.spec = {"kind": "urdf_string", "source": text}
    return robot


def expand_xacro(path: Path, package_path: list[str] | tuple[str, ...] = ()) -> str:
    """The URDF text of the xacro file ``path``, expanded by the ``xacro`` package;
    ``$(find PKG)`` is looked up in ``package_path`` (``DIR/PKG``, or ``DIR``
    itself when named ``PKG``), then ``ROS_PACKAGE_PATH``, then the file's
    folder and its parents."""
    try:
        import xacro
        import xacro.substitution_args as substitution
    except ImportError:
        raise RobotLoadError(
            f"{path} is a xacro file: expanding it needs the xacro package "
            "(pip install 'adaptive-rfpt[xacro]', or pip install xacro), or expand it "
            "yourself (xacro FILE > robot.urdf)") from None
    folders = [*search_folders(package_path), path.parent.resolve(), *path.parent.resolve().parents]

    unfound: list[str] = []

    def find(package: str) -> str:
        for folder in folders:
            for candidate in (folder / package, folder):
                if candidate.name == package and candidate.is_dir():
                    return str(candidate)
        unfound.append(package)
        raise LookupError(package)

    saved = substitution._eval_find
    substitution._eval_find = find  # xacro's own lookup needs a ROS installation
    output: list[str] = []
    try:
        with _native_stderr_captured(output), contextlib.redirect_stderr(io.StringIO()):
            document = xacro.process_file(str(path))
            return document.toprettyxml(indent="  ")
    except Exception as exc:  # noqa: BLE001 - xacro raises its own and XML errors
        if unfound:
            raise RobotLoadError(
                f"{path}: $(find {unfound[0]}) found no folder {unfound[0]!r}: give the "
                "folder that holds it with --package-path DIR (robot.package_path in a "
                "scenario file)") from None
        raise RobotLoadError(f"xacro could not expand {path}: {str(exc).strip() or exc!r}; "
                             "fix the xacro file") from None
    finally:
        substitution._eval_find = saved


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


def _from_example_robot_data(name, options: LoadOptions) -> Robot:
    import example_robot_data

    try:
        with contextlib.redirect_stdout(io.StringIO()):
            wrapper = example_robot_data.load(name)
    except Exception as exc:
        raise RobotLoadError(f"example-robot-data could not load {name!r}: {exc}") from None
    if options.lock_joints is None:
        options = dataclasses.replace(options, lock_joints=DEFAULT_LOCKED_JOINTS.get(name))
    mesh_dirs = []
    with contextlib.suppress(Exception):
        mesh_dirs = [str(Path(example_robot_data.getModelPath(name)).parent)]
    robot = Robot(name=name, model=wrapper.model, visual_model=wrapper.visual_model,
                  mesh_dirs=mesh_dirs)
    robot = _finish(robot, f"example-robot-data {name!r}", options)
    robot.spec = {"kind": "example_robot_data", "source": name, "gravity": -robot.gravity[2]}
    if options.lock_joints:
        robot.spec["lock_joints"] = list(options.lock_joints)
    return robot


def _finish(robot: Robot, where: str, options: LoadOptions) -> Robot:
    model = robot.model
    floating = model.njoints > 1 and "FreeFlyer" in model.joints[1].shortname()
    if floating and not options.fix_base:
        raise RobotLoadError(
            f"{where} has a floating base; adaptive_rfpt supports only fixed-base robots: "
            "weld its root to the world with --fix-base (robot.fix_base = true), or choose an arm "
            "such as ur5 or panda"
        )
    if floating or options.lock_joints:
        robot = _lock(robot, where, list(options.lock_joints or ()), floating,
                      options.root_pose)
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
    model.gravity.linear = _gravity_vector(options.gravity, DEFAULT_GRAVITY)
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


def _lock(robot: Robot, where: str, lock_joints: list[str], floating: bool = False,
          root_pose=None) -> Robot:
    """``robot`` with ``lock_joints`` fixed at the neutral position and, if
    ``floating``, its free-flyer root welded at ``root_pose``."""
    model = robot.model
    ids = [1] if floating else []
    for joint in lock_joints:
        if not model.existJointName(joint):
            raise RobotLoadError(
                f"cannot lock joint {joint!r}: {where} has the joints "
                f"{', '.join(robot.joint_names)}"
            )
        ids.append(model.getJointId(joint))
    q0 = pin.neutral(model)
    if floating:
        q0[:7] = _root_configuration(root_pose)
    reduced = _reduced_model(model, sorted(set(ids)), q0)
    visual = reduced_geometry(model, reduced, robot.visual_model)
    return Robot(name=robot.name, model=reduced, visual_model=visual, spec=robot.spec,
                 mesh_dirs=robot.mesh_dirs, missing_meshes=robot.missing_meshes)


def _root_configuration(root_pose) -> np.ndarray:
    """The free-flyer configuration ``[x, y, z, qx, qy, qz, qw]`` of a root pose
    ``[x, y, z]`` or ``[x, y, z, roll, pitch, yaw]`` (None: the origin)."""
    pose = np.zeros(6) if root_pose is None else np.asarray(root_pose, dtype=float).ravel()
    if pose.shape not in ((3,), (6,)) or not np.all(np.isfinite(pose)):
        raise RobotLoadError(f"root_pose must be [x, y, z] or [x, y, z, roll, pitch, yaw] "
                             f"(finite numbers, m and rad), got {root_pose!r}")
    rpy = pose[3:] if pose.size == 6 else np.zeros(3)
    quaternion = pin.Quaternion(pin.rpy.rpyToMatrix(*rpy)).coeffs()  # (x, y, z, w)
    return np.concatenate([pose[:3], quaternion])


#: Appended to a frame's name while Pinocchio reduces the model (see _reduced_model).
_CLASH_MARK = "\x00adaptive_rfpt:"


def _reduced_model(model, ids: list[int], q0: np.ndarray):
    """``pin.buildReducedModel(model, ids, q0)`` for a model in which frames of
    different types share a name (a fixed joint and a link "gripperStator" in
    b1_z1): Pinocchio's reduction looks some frames up by name alone and fails
    there, so such frames (other than joints' own) are renamed for the reduction
    and get their names back after it."""
    model = _ordered_limits(model)
    counts: dict[str, int] = {}
    for frame in model.frames:
        counts[str(frame.name)] = counts.get(str(frame.name), 0) + 1
    clashes = {name for name, k in counts.items() if k > 1}
    if not clashes:
        return pin.buildReducedModel(model, ids, q0)
    marked = pin.Model(model)
    for k, frame in enumerate(marked.frames):
        # A joint's own frame keeps its name: the reduction finds a locked joint by it.
        if str(frame.name) in clashes and frame.type != pin.FrameType.JOINT:
            frame.name = f"{frame.name}{_CLASH_MARK}{int(frame.type)}:{k}"
            marked.frames[k] = frame
    reduced = pin.buildReducedModel(marked, ids, q0)
    for k, frame in enumerate(reduced.frames):
        if _CLASH_MARK in str(frame.name):
            frame.name = str(frame.name).split(_CLASH_MARK)[0]
            reduced.frames[k] = frame
    return reduced


def _ordered_limits(model):
    """``model``, or a copy whose lower velocity and effort limits that exceed the
    upper ones are minus the upper ones. example-robot-data's talos_legs has every
    lower velocity limit at +1.8e308, and Pinocchio refuses to reduce such a model
    ("Some components of min_velocity are greater than max_velocity")."""
    pairs = [(lower, upper) for lower, upper in (("lowerVelocityLimit", "upperVelocityLimit"),
                                                 ("lowerEffortLimit", "upperEffortLimit"))
             if hasattr(model, lower) and hasattr(model, upper)]
    bad = [(lo, up) for lo, up in pairs
           if np.any(np.asarray(getattr(model, lo)) > np.asarray(getattr(model, up)))]
    if not bad:
        return model
    model = pin.Model(model)
    for lo, up in bad:
        lower, upper = np.array(getattr(model, lo)), np.array(getattr(model, up))
        setattr(model, lo, np.where(lower > upper, -upper, lower))
    return model


def reduced_geometry(model, reduced, geometry):
    """``geometry`` (of ``model``) attached to the frames of ``reduced``, a model
    that :func:`pinocchio.buildReducedModel` made from ``model`` at its neutral
    configuration. Frames are matched by name *and* type, so a joint and a link
    that share a name (a URDF may have both) are told apart, which Pinocchio's own
    geometry reduction does not do."""
    by_key = {(str(f.name), f.type): k for k, f in enumerate(reduced.frames)}
    out = pin.GeometryModel()
    for obj in geometry.geometryObjects:
        old = model.frames[int(obj.parentFrame)]
        k = by_key.get((str(old.name), old.type))
        if k is None:
            continue  # a frame the reduction dropped (none for a URDF's links)
        new = reduced.frames[k]
        copy = obj.copy()
        # Pose in the old joint's frame -> pose relative to the frame -> pose in the
        # new joint's frame (the locked joints sit at the neutral configuration).
        copy.placement = new.placement * old.placement.inverse() * obj.placement
        copy.parentFrame = k
        copy.parentJoint = int(new.parentJoint)
        out.addGeometryObject(copy)
    return out
