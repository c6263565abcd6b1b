"""The log of a run: one row every ``every`` cycles, written by the compiled cycle.

Row ``k`` holds the state at ``t_k`` (before that cycle's integration step)
and what cycle ``k`` computed from it (docs/method.md §12). The cycle writes
rows into a small chunk (:data:`JOINT_LOG` per joint, plus ``t`` and Θ^) with
:func:`log_row`; :meth:`CycleLog.flush` copies full chunks into the final
arrays, one contiguous (rows, n) array per name of ``JOINT_ARRAYS``. The
arrays are preallocated to exactly the rows asked for, zero-filled lazily by
the operating system, so a field that stays zero (the friction of a plant
without friction) costs no memory.

A log larger than :data:`SPILL_BYTES` (a 600 s run logged every millisecond
holds 200 MB) is written to temporary ``.npy`` files instead
(:class:`SpillFiles`, in the folder ``tempfile`` chooses: ``TMPDIR``), chunk by
chunk, so the run's memory does not grow with its length; the result's arrays
are then read-only memory maps of those files, which
:meth:`~.result.SimulationResult.save` copies into the ``.npz`` without
reading them into memory. The files are removed when the result is garbage
collected (or at exit), and on every error path with the log itself. Their
folder is named after the process (``adaptive_rfpt-log-<pid>-*``): a process
that was killed (SIGKILL) cannot remove its own, so every new spill first
removes the folders of processes that no longer run (:func:`reap_stale_logs`).
"""

from __future__ import annotations

import os
import re
import shutil
import struct
import tempfile
import weakref
from pathlib import Path
from typing import Any

import numpy as np

from ..kernels import kernel, named_struct, record, struct_values
from .result import JOINT_ARRAYS, SimulationResult

#: Rows of the chunk the cycle writes into before a flush.
CHUNK_ROWS = 1024
#: A log of more bytes than this goes to temporary files (module docstring).
SPILL_BYTES = 128 * 2**20
#: Length of the ``.npy`` header of a spill file (format 1.0, padded): fixed, so
#: the row count can be rewritten when a run stops early.
NPY_HEADER_BYTES = 128
#: One logged row of one joint: the fields of ``JOINT_ARRAYS``.
JOINT_LOG = np.dtype([(name, np.float64) for name in JOINT_ARRAYS])
#: Settings and state of the log: a row every ``every`` cycles, ``countdown``
#: cycles to the next, ``row`` rows in the chunk.
LOG = np.dtype([("every", np.int64), ("countdown", np.int64), ("row", np.int64)])


#: A log's arrays by name (:attr:`CycleLog.kernel_data`): ``record`` (:data:`LOG`), the
#: ``chunk`` (rows, n) :data:`JOINT_LOG`, its ``times`` (rows,) and ``thetas`` (rows, p).
LogArrays = named_struct("LogArrays", ("record", "chunk", "times", "thetas"), __name__)


@kernel
def _new_arrays(*values):
    return LogArrays(*values)


@kernel
def log_row(log, t, q, dq, ddq, qN, dqN, ddqN, S, tau, ddq_des, a, friction, theta):
    """Write this cycle's row when one is due (``e = qN − q``); returns whether the
    chunk is full (flush it before the next row).

    ``log``: the log's :data:`LogArrays` (:attr:`CycleLog.kernel_data`).
    """
    rec, chunk, times, thetas = log.record, log.chunk, log.times, log.thetas
    s = rec[0]
    if s["countdown"] > 0:
        s["countdown"] -= 1
        return False
    s["countdown"] = s["every"] - 1
    r = s["row"]
    row = chunk[r]
    times[r] = t
    for i in range(q.shape[0]):
        x = row[i]
        x["q"] = q[i]
        x["dq"] = dq[i]
        x["ddq"] = ddq[i]
        x["qN"] = qN[i]
        x["dqN"] = dqN[i]
        x["ddqN"] = ddqN[i]
        x["e"] = qN[i] - q[i]
        x["S"] = S[i]
        x["tau"] = tau[i]
        x["ddq_des"] = ddq_des[i]
        x["a"] = a[i]
        x["friction"] = friction[i]
    for k in range(theta.shape[0]):
        thetas[r, k] = theta[k]
    s["row"] = r + 1
    return r + 1 == chunk.shape[0]


@kernel
def log_response(log, ddq):
    """The response ``ddq`` (n,) of the row written last, for a loop that learns a
    cycle's response one cycle later (the paced loop, docs/method.md §12): its
    rows are written by :func:`log_row` with a placeholder ``ddq``."""
    r = log.record[0]["row"]
    if r > 0:
        row = log.chunk[r - 1]
        for i in range(ddq.shape[0]):
            row[i]["ddq"] = ddq[i]


class CycleLog:
    """Preallocated log rows for ``cycles`` cycles, one every ``every`` cycles, of a
    robot with ``n`` joints and ``p`` parameters; ``zero_fields``: names of
    ``JOINT_ARRAYS`` known to stay zero (not copied); a log of more than
    ``spill_bytes`` bytes (default :data:`SPILL_BYTES`) is kept in temporary files
    (module docstring)."""

    def __init__(self, cycles: int, every: int, n: int, p: int, *, chunk: int = CHUNK_ROWS,
                 zero_fields=(), spill_bytes: int | None = None):
        capacity = (cycles - 1) // every + 1 if cycles > 0 else 0
        self.every = every
        self.rows = 0
        self._capacity = capacity
        self._widths = {"t": None, **dict.fromkeys(JOINT_ARRAYS, n), "theta_hat": p}
        size_bytes = capacity * (1 + len(JOINT_ARRAYS) * n + p) * 8
        limit = SPILL_BYTES if spill_bytes is None else spill_bytes
        #: Where the rows go: temporary files for a large log, else arrays.
        self.spill = SpillFiles(capacity, self._widths) if size_bytes > limit else None
        if self.spill is None:
            self.t = np.zeros(capacity)
            self.joint = {name: np.zeros((capacity, n)) for name in JOINT_ARRAYS}
            self.theta_hat = np.zeros((capacity, p))
        self._copied = [name for name in JOINT_ARRAYS if name not in set(zero_fields)]
        size = max(1, min(chunk, capacity))
        self.record = record(LOG)
        self.record[0]["every"] = every
        self.chunk = np.zeros((size, n), dtype=JOINT_LOG)
        self.times = np.zeros(size)
        self.thetas = np.zeros((size, p))

    @property
    def capacity(self) -> int:
        """Rows preallocated."""
        return self._capacity

    @property
    def kernel_data(self) -> LogArrays:
        """A :data:`LogArrays` of ``record``, ``chunk``, ``times``, ``thetas``: what
        :func:`log_row` takes."""
        return _new_arrays(*struct_values(LogArrays, {
            "record": self.record, "chunk": self.chunk, "times": self.times,
            "thetas": self.thetas}))

    @property
    def written(self) -> int:
        """Rows written so far: flushed and in the chunk."""
        return self.rows + int(self.record[0]["row"])

    def keep(self, rows: int) -> None:
        """Keep the first ``rows`` rows written and forget the rest of the chunk (the
        paced loop drops a row whose response never came); flushed rows stay."""
        if not self.rows <= rows <= self.written:
            raise ValueError(f"can keep between {self.rows} and {self.written} rows, "
                             f"not {rows}")
        self.record[0]["row"] = rows - self.rows
        self.record[0]["countdown"] = 0

    def flush(self) -> None:
        """Move the chunk's rows into the arrays (or the files)."""
        s = self.record[0]
        count = int(s["row"])
        if count == 0:
            return
        r = self.rows
        if r + count > self.capacity:
            raise RuntimeError(f"log full: {self.capacity} rows preallocated, "
                               f"{r + count} written")
        blocks = {"t": self.times[:count], "theta_hat": self.thetas[:count]}
        for name in self._copied:
            blocks[name] = self.chunk[name][:count]
        if self.spill is not None:
            for name, block in blocks.items():
                self.spill.write(name, r, block)
        else:
            self.t[r:r + count] = blocks.pop("t")
            self.theta_hat[r:r + count] = blocks.pop("theta_hat")
            for name, block in blocks.items():
                self.joint[name][r:r + count] = block
        self.rows = r + count
        s["row"] = 0

    def result(self, **kwargs: Any) -> SimulationResult:
        """The rows written so far (flushed); a full log hands over its arrays
        without a copy; a spilled log hands over memory maps of its files."""
        self.flush()
        r = self.rows
        if self.spill is not None:
            arrays = self.spill.arrays(r)
            result = SimulationResult(**arrays, **kwargs)
            self.spill.remove_with(result)
            return result

        def rows(arr: np.ndarray) -> np.ndarray:
            return arr if r == len(arr) else arr[:r].copy()

        arrays = {name: rows(arr) for name, arr in self.joint.items()}
        return SimulationResult(t=rows(self.t), theta_hat=rows(self.theta_hat), **arrays, **kwargs)


def npy_header(shape: tuple[int, ...], dtype=np.float64, length: int = NPY_HEADER_BYTES) -> bytes:
    """A ``.npy`` (format 1.0) header of exactly ``length`` bytes for a C-order array."""
    text = (f"{{'descr': {np.lib.format.dtype_to_descr(np.dtype(dtype))!r}, "
            f"'fortran_order': False, 'shape': {tuple(int(x) for x in shape)!r}, }}")
    body = length - 10
    if len(text) + 1 > body:
        raise ValueError(f"a .npy header for shape {shape} needs more than {length} bytes")
    return b"\x93NUMPY\x01\x00" + struct.pack("<H", body) + (
        text + " " * (body - len(text) - 1) + "\n").encode("latin1")


#: Prefix of a spill folder: ``adaptive_rfpt-log-<pid>-<random>``.
SPILL_PREFIX = "adaptive_rfpt-log-"
_SPILL_NAME = re.compile(re.escape(SPILL_PREFIX) + r"(\d+)-")


def _running(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OverflowError):
        return True  # another user's process (or not a pid): not ours to judge
    return True


def reap_stale_logs(folder: str | os.PathLike | None = None) -> list[Path]:
    """Remove the spill folders in ``folder`` (default: ``tempfile``'s) of processes
    that no longer run; returns the folders removed."""
    root = Path(folder if folder is not None else tempfile.gettempdir())
    removed = []
    try:
        entries = list(root.iterdir())
    except OSError:
        return removed
    for entry in entries:
        match = _SPILL_NAME.match(entry.name)
        if match is None or int(match.group(1)) == os.getpid() or _running(int(match.group(1))):
            continue
        try:
            if entry.is_dir() and not entry.is_symlink() and entry.stat().st_uid == os.getuid():
                shutil.rmtree(entry, ignore_errors=True)
                removed.append(entry)
        except OSError:
            continue
    return removed


class SpillFiles:
    """One ``.npy`` file per logged array in a temporary folder: ``capacity`` rows of
    ``widths[name]`` columns (None: one value per row), written row block by row
    block; files start sparse (zeros) at their full size. The folder goes with
    this object (garbage collected, or at exit) until :meth:`remove_with` hands
    it to the result."""

    def __init__(self, capacity: int, widths: dict[str, int | None]):
        reap_stale_logs()
        self.folder = Path(tempfile.mkdtemp(prefix=f"{SPILL_PREFIX}{os.getpid()}-"))
        self._finalizer = weakref.finalize(self, shutil.rmtree, str(self.folder),
                                           ignore_errors=True)
        self.capacity = capacity
        self.widths = dict(widths)
        self._files = {}
        try:
            for name in self.widths:
                handle = open(self.folder / f"{name}.npy", "w+b")  # noqa: SIM115 (kept open)
                self._files[name] = handle
                handle.write(npy_header(self._shape(name, capacity)))
                handle.truncate(NPY_HEADER_BYTES + capacity * self._row_bytes(name))
        except BaseException:
            self.close()
            self._finalizer()
            raise

    def _shape(self, name: str, rows: int) -> tuple[int, ...]:
        width = self.widths[name]
        return (rows,) if width is None else (rows, width)

    def _row_bytes(self, name: str) -> int:
        width = self.widths[name]
        return 8 * (1 if width is None else width)

    def write(self, name: str, row: int, block: np.ndarray) -> None:
        """Rows ``row ...`` of ``name`` from ``block`` (float64)."""
        handle = self._files[name]
        try:
            handle.seek(NPY_HEADER_BYTES + row * self._row_bytes(name))
            handle.write(np.ascontiguousarray(block, dtype=np.float64).tobytes())
        except OSError as exc:
            raise OSError(exc.errno, f"{exc.strerror or exc} (a long run's log goes to "
                                     f"{self.folder.parent}: free space there or set TMPDIR "
                                     "to a larger disk)", str(self.folder / f"{name}.npy")
                          ) from None

    def arrays(self, rows: int) -> dict[str, np.ndarray]:
        """Read-only memory maps of the first ``rows`` rows of every array (the files
        are cut to them and closed)."""
        out = {}
        for name, handle in self._files.items():
            shape = self._shape(name, rows)
            handle.seek(0)
            handle.write(npy_header(shape))
            handle.truncate(NPY_HEADER_BYTES + rows * self._row_bytes(name))
            handle.flush()
        self.close()
        for name in self.widths:
            shape = self._shape(name, rows)
            if rows == 0:
                out[name] = np.zeros(shape)
            else:
                out[name] = np.memmap(self.folder / f"{name}.npy", dtype=np.float64, mode="r",
                                      offset=NPY_HEADER_BYTES, shape=shape)
        return out

    def close(self) -> None:
        for handle in self._files.values():
            handle.close()
        self._files = {}

    def remove_with(self, owner) -> None:
        """Remove the folder when ``owner`` is garbage collected (or at exit), no
        longer with this object."""
        self._finalizer.detach()
        weakref.finalize(owner, shutil.rmtree, str(self.folder), ignore_errors=True)


__all__ = ["CHUNK_ROWS", "JOINT_LOG", "LOG", "SPILL_BYTES", "SPILL_PREFIX", "CycleLog",
           "SpillFiles", "log_row", "npy_header", "reap_stale_logs"]
