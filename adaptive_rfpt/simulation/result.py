"""The result of a simulation: logged arrays in model joint order plus metadata.

Row ``k`` holds the state at ``t[k]`` (before that cycle's integration step)
and what that cycle computed from it (docs/method.md §12, logging convention).
"""

from __future__ import annotations

import json
import math
import os
import zipfile
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np

from ..atomic import atomic_path
from ..errors import InputError

#: How a run ended (``lost-tracking``: completed, but far off its motion at the end,
#: see :mod:`~.tracking`).
STATUSES = ("completed", "diverged", "interrupted", "lost-tracking")


class ResultFileError(InputError):
    """A result file is missing, corrupt or not a result."""


@dataclass
class SimulationResult:
    """Logged time series of one run.

    ``t`` (K,) [s]; per-joint arrays (K, n) named in :data:`JOINT_ARRAYS`
    (``a`` is the acceleration command the torque used, the RFPT's deformed
    ``r`` where the RFPT is on; ``tau`` the torque the plant received: the
    controller's, clipped to the effort limits when saturation is on;
    ``friction`` the disturbance force of the plant [N or N m]);
    ``theta_hat`` (K, p) the estimate the torque used.
    ``metadata`` holds the robot's spec, the scenario's settings, the true
    parameters where known, and the package version (``adaptive-rfpt run
    --from-result`` re-runs the scenario), plus the reports of the run's
    faults where they apply: ``saturation``, ``sensor_faults``, ``events``,
    ``rfpt_monitor`` and ``rfpt_warnings``.
    """

    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray
    qN: np.ndarray
    dqN: np.ndarray
    ddqN: np.ndarray
    e: np.ndarray
    S: np.ndarray
    tau: np.ndarray
    ddq_des: np.ndarray
    a: np.ndarray
    friction: np.ndarray
    theta_hat: np.ndarray
    joint_names: list[str]
    parameter_names: list[str]
    metadata: dict[str, Any] = field(default_factory=dict)
    status: str = "completed"
    message: str = ""

    # -- derived quantities -------------------------------------------------------
    @property
    def n(self) -> int:
        """Number of joints."""
        return len(self.joint_names)

    @property
    def dt(self) -> float:
        """Control period [s] of the run."""
        return float(self.metadata.get("dt", np.nan))

    @property
    def duration(self) -> float:
        """Simulated time covered by the log [s]."""
        return float(self.t[-1] - self.t[0]) if len(self.t) else 0.0

    @property
    def theta_true(self) -> np.ndarray | None:
        """The plant's Θ in the controller's parameter space, when known."""
        value = self.metadata.get("theta_true")
        return None if value is None else np.asarray(value, dtype=float)

    def window(self, start: float = 0.0, stop: float = np.inf) -> np.ndarray:
        """Boolean mask of the rows with ``start <= t <= stop``."""
        return (self.t >= start - 1e-12) & (self.t <= stop + 1e-12)

    def max_abs_error(self, start: float = 0.0, stop: float = np.inf) -> np.ndarray:
        """Per-joint max |e| over a time window, shape (n,)."""
        mask = self.window(start, stop)
        if not mask.any():
            return np.full(self.n, np.nan)
        return np.max(np.abs(self.e[mask]), axis=0)

    def rms_error(self, start: float = 0.0, stop: float = np.inf) -> np.ndarray:
        """Per-joint RMS of e over a time window, shape (n,)."""
        mask = self.window(start, stop)
        if not mask.any():
            return np.full(self.n, np.nan)
        return np.sqrt(np.mean(self.e[mask] ** 2, axis=0))

    def parameter_error(self) -> np.ndarray | None:
        """Relative parameter error ``‖Θ^(t) − Θ‖ / ‖Θ‖`` over time, (K,), when Θ is known."""
        true = self.theta_true
        if true is None:
            return None
        return np.linalg.norm(self.theta_hat - true, axis=1) / np.linalg.norm(true)

    def joint(self, name: str) -> int:
        """Column index of a joint by name."""
        try:
            return self.joint_names.index(name)
        except ValueError:
            raise KeyError(f"no joint {name!r}; joints are {self.joint_names}") from None

    # -- files --------------------------------------------------------------------
    def save(self, path: str | os.PathLike) -> Path:
        """Write one ``.npz`` (arrays by name plus ``metadata`` as JSON), atomically."""
        path = Path(path)
        header = {
            "joint_names": list(self.joint_names),
            "parameter_names": list(self.parameter_names),
            "status": self.status,
            "message": self.message,
            "metadata": self.metadata,
        }
        arrays = {name: getattr(self, name) for name in ARRAYS}
        arrays["metadata"] = np.array(json.dumps(header, default=_json_default))
        with atomic_path(path) as tmp:
            with open(tmp, "wb") as handle:
                _write_npz(handle, arrays)
        return path

    @classmethod
    def load(cls, path: str | os.PathLike, *, max_rows: int | None = None) -> SimulationResult:
        """Read a file written by :meth:`save`, checking it first: the members'
        shapes and dtypes (before reading them), the metadata's schema, a time
        vector that is finite and nondecreasing. ``max_rows``: refuse a result of
        more logged rows (before reading them). :class:`ResultFileError` names the
        member that is wrong."""
        path = Path(path)
        if not path.is_file():
            raise ResultFileError(f"result file not found: {path}")
        try:
            with open(path, "rb") as handle:
                magic = handle.read(4)
        except OSError as exc:
            raise ResultFileError(f"cannot read result file {path}: {exc}") from None
        if magic != b"PK\x03\x04":  # np.load would try to unpickle anything else
            raise ResultFileError(f"cannot read result file {path}: it is not an .npz archive "
                                  "(a zip file); give a result written by adaptive-rfpt")
        try:
            with np.load(path, allow_pickle=False) as data:
                missing = [name for name in (*ARRAYS, "metadata") if name not in data.files]
                if missing:
                    raise ResultFileError(
                        f"{path} is not an adaptive_rfpt result: it lacks {', '.join(missing)}"
                    )
                header = _header(path, data)
                n, p = len(header["joint_names"]), len(header["parameter_names"])
                shapes = {name: _member_shape(path, data, name) for name in ARRAYS}
                if len(shapes["t"]) != 1:
                    raise ResultFileError(f"{path}: member 't' has shape {shapes['t']}, "
                                          "expected 1-D (one time per logged row)")
                rows = shapes["t"][0]
                if max_rows is not None and rows > max_rows:
                    raise ResultFileError(
                        f"{path}: holds {rows} logged rows; the limit is {max_rows} rows: "
                        "re-run it with a larger log_every (--log-every N)")
                for name, shape in shapes.items():
                    if name == "t":
                        continue
                    width, what = (p, "parameter") if name == "theta_hat" else (n, "joint")
                    if shape != (rows, width):
                        raise ResultFileError(
                            f"{path}: member {name!r} has shape {shape}, expected "
                            f"({rows}, {width}): one row per time, one column per {what}")
                arrays = {name: data[name] for name in ARRAYS}
                t = arrays["t"]
                if not np.all(np.isfinite(t)) or np.any(np.diff(t) < 0):
                    raise ResultFileError(f"{path}: member 't' must be finite and "
                                          "nondecreasing (the time of each logged row)")
        except ResultFileError:
            raise
        except (OSError, ValueError, zipfile.BadZipFile, EOFError, KeyError,
                RecursionError, MemoryError) as exc:
            raise ResultFileError(f"cannot read result file {path}: {exc}") from None
        return cls(
            **arrays,
            joint_names=header["joint_names"],
            parameter_names=header["parameter_names"],
            metadata=header["metadata"],
            status=header["status"],
            message=header["message"],
        )

    def summary(self, transient: float = 2.0) -> dict[str, Any]:
        """Headline numbers: per-joint max and RMS |e| after ``transient`` [s],
        final parameter error, status and timing (JSON-able)."""
        start = min(transient, self.t[-1]) if len(self.t) else 0.0
        out: dict[str, Any] = {
            "status": self.status,
            "message": self.message,
            "simulated_time": float(self.t[-1]) if len(self.t) else 0.0,
            "transient": float(start),
            "joint_names": list(self.joint_names),
            "max_abs_error": self.max_abs_error(start).tolist(),
            "rms_error": self.rms_error(start).tolist(),
            "max_abs_error_transient": self.max_abs_error(0.0, start).tolist(),
            "theta_final": self.theta_hat[-1].tolist() if len(self.t) else [],
        }
        perr = self.parameter_error()
        if perr is not None and len(perr):
            out["parameter_error_initial"] = float(perr[0])
            out["parameter_error_final"] = float(perr[-1])
        for key in ("wall_time", "real_time_factor"):
            if key in self.metadata:
                out[key] = self.metadata[key]
        return out


#: All arrays saved to ``.npz``, in this order: the array fields of
#: :class:`SimulationResult` (the one list of them): ``t``, the per-joint arrays,
#: ``theta_hat``.
ARRAYS = tuple(f.name for f in fields(SimulationResult) if f.type == "np.ndarray")
#: Per-joint arrays (K, n) of a result, in this order: what a cycle logs per joint
#: (:class:`~.cycle_log.CycleLog`) and returns (:class:`~.closed_loop.CycleOutput`).
JOINT_ARRAYS = ARRAYS[1:-1]


def _write_npz(handle, arrays: dict[str, Any]) -> None:
    """What ``np.savez`` writes (one stored ``NAME.npy`` member per array); an array
    that is a memory map of a whole ``.npy`` file (a long run's log, see
    :mod:`~.cycle_log`) is copied from its file, not read into memory."""
    with zipfile.ZipFile(handle, "w", compression=zipfile.ZIP_STORED, allowZip64=True) as zf:
        for name, value in arrays.items():
            source = mapped_npy_file(value)
            if source is not None:
                zf.write(source, arcname=f"{name}.npy")
                continue
            with zf.open(f"{name}.npy", "w", force_zip64=True) as member:
                np.lib.format.write_array(member, np.asanyarray(value), allow_pickle=False)


def mapped_npy_file(value) -> str | None:
    """The ``.npy`` file that ``value`` (a read-only ``np.memmap``) maps in full,
    header included, else None."""
    if not isinstance(value, np.memmap) or not value.filename:
        return None
    try:
        with open(value.filename, "rb") as f:
            if np.lib.format.read_magic(f) != (1, 0):
                return None
            shape, fortran, dtype = np.lib.format.read_array_header_1_0(f)
            offset = f.tell()
            size = os.fstat(f.fileno()).st_size
    except (OSError, ValueError):
        return None
    if (fortran or dtype != value.dtype or shape != value.shape
            or offset != value.offset or size != offset + value.nbytes
            or not value.flags.c_contiguous):
        return None
    return value.filename


def _member_shape(path: Path, data, name: str) -> tuple[int, ...]:
    """The shape a member declares, checked against its dtype and its stored size
    before anything is read (a tampered header cannot make it allocate)."""
    member = f"{name}.npy"
    info = data.zip.getinfo(member)
    with data.zip.open(member) as handle:
        version = np.lib.format.read_magic(handle)
        read = (np.lib.format.read_array_header_1_0 if version == (1, 0)
                else np.lib.format.read_array_header_2_0)
        shape, _, dtype = read(handle)
        offset = handle.tell()
    if dtype.kind not in "fiu":
        raise ResultFileError(f"{path}: member {name!r} holds {dtype}, not numbers")
    size = math.prod(shape) * dtype.itemsize
    if size != info.file_size - offset:
        raise ResultFileError(f"{path}: member {name!r} declares shape {shape} ({size:.3g} "
                              f"bytes) but holds {info.file_size - offset} bytes")
    return tuple(int(x) for x in shape)


def _header(path: Path, data) -> dict[str, Any]:
    """The metadata member, checked: names, status, message and the inner metadata."""
    raw = data["metadata"]
    if raw.shape != () or raw.dtype.kind not in "US":
        raise ResultFileError(f"{path}: member 'metadata' must be one JSON string, got "
                              f"{raw.dtype} of shape {raw.shape}")
    try:
        header = json.loads(str(raw))
    except (json.JSONDecodeError, RecursionError) as exc:
        raise ResultFileError(f"{path}: member 'metadata' is not valid JSON: {exc}") from None
    if not isinstance(header, dict):
        raise ResultFileError(f"{path}: member 'metadata' must be a JSON object, got "
                              f"{type(header).__name__}")
    for key in ("joint_names", "parameter_names"):
        names = header.get(key)
        if not isinstance(names, list) or not all(isinstance(x, str) for x in names):
            raise ResultFileError(f"{path}: metadata {key!r} must be a list of names, got "
                                  f"{names!r}"[:300])
    header.setdefault("status", "completed")
    header.setdefault("message", "")
    header.setdefault("metadata", {})
    if header["status"] not in STATUSES:
        raise ResultFileError(f"{path}: metadata 'status' is {header['status']!r}: one of "
                              f"{', '.join(STATUSES)}")
    if not isinstance(header["message"], str):
        raise ResultFileError(f"{path}: metadata 'message' must be a string")
    inner = header["metadata"]
    if not isinstance(inner, dict):
        raise ResultFileError(f"{path}: metadata 'metadata' must be a JSON object, got "
                              f"{type(inner).__name__}")
    for key, kind in (("scenario", dict), ("robot", (dict, str)), ("version", str),
                      ("initial_state", dict)):
        if key in inner and not isinstance(inner[key], kind):
            raise ResultFileError(f"{path}: metadata 'metadata.{key}' has the wrong type "
                                  f"({type(inner[key]).__name__})")
    robot = inner.get("robot")
    if isinstance(robot, dict):
        for key, kind, what in (("kind", str, "a string"), ("source", str, "a string"),
                                ("gravity", (int, float), "a number")):
            value = robot.get(key)
            if key in robot and (isinstance(value, bool) or not isinstance(value, kind)):
                raise ResultFileError(f"{path}: metadata 'metadata.robot.{key}' must be {what}, "
                                      f"got {type(value).__name__}")
    for key in ("dt", "duration", "wall_time", "real_time_factor"):
        if key in inner and (isinstance(inner[key], bool)
                             or not isinstance(inner[key], (int, float))):
            raise ResultFileError(f"{path}: metadata 'metadata.{key}' must be a number")
    theta = inner.get("theta_true")
    if theta is not None and (not isinstance(theta, list)
                              or len(theta) != len(header["parameter_names"])
                              or not all(isinstance(x, (int, float)) for x in theta)):
        raise ResultFileError(f"{path}: metadata 'metadata.theta_true' must be "
                              f"{len(header['parameter_names'])} numbers (one per parameter)")
    return header


def _json_default(value: Any) -> Any:
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, Path):
        return str(value)
    raise TypeError(f"cannot store {type(value).__name__} in result metadata")
