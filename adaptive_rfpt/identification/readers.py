"""Readers of joint logs: a CSV with a header, a result ``.npz`` of this project,
a ROS bag or MCAP file (:mod:`.bag_reader`, the optional ``rosbags`` package).

CSV columns: ``t`` [s], then per joint ``<joint>.q``, ``<joint>.tau`` and
optionally ``<joint>.dq`` and ``<joint>.ddq``, in any order; other columns are
ignored (and listed in :attr:`JointLog.ignored`).
"""

from __future__ import annotations

import csv
import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ..simulation.result import SimulationResult
from .log import JointLog, LogError

#: The quantities a CSV may give per joint; ``q`` and ``tau`` are required.
QUANTITIES = ("q", "dq", "ddq", "tau")
REQUIRED = ("q", "tau")
#: File suffixes of ROS bags (ROS 1 ``.bag``, ROS 2 ``.db3`` or a bag folder, ``.mcap``).
BAG_SUFFIXES = (".bag", ".db3", ".mcap")


def read_log(path: str | os.PathLike, joint_names: Sequence[str], *,
             topic: str | None = None) -> JointLog:
    """The log at ``path`` in the order of ``joint_names`` (checked: finite values,
    strictly increasing times). The kind comes from the suffix: ``.csv``,
    ``.npz``, a ROS bag (``.bag``, ``.db3``, ``.mcap`` or a ROS 2 bag folder)."""
    path = Path(path)
    if not path.exists():
        raise LogError(f"log not found: {path}")
    suffix = path.suffix.lower()
    if suffix == ".npz":
        log = read_result_npz(path, joint_names)
    elif suffix in BAG_SUFFIXES or path.is_dir():
        from .bag_reader import read_bag

        log = read_bag(path, joint_names, topic=topic)
    else:
        log = read_csv(path, joint_names)
    log.check()
    return log


def read_csv(path: str | os.PathLike, joint_names: Sequence[str]) -> JointLog:
    """A CSV log (see the module documentation)."""
    path = Path(path)
    try:
        with open(path, newline="") as handle:
            header = next(csv.reader(handle), None)
    except (OSError, UnicodeDecodeError) as exc:
        raise LogError(f"cannot read {path}: {exc}") from None
    if not header:
        raise LogError(f"{path} is empty: give a header row t, <joint>.q, <joint>.tau, ...")
    header = [h.strip() for h in header]
    index = {name: i for i, name in enumerate(header)}
    if "t" not in index:
        raise LogError(f"{path}: no column 't' (the time in s) in the header")
    wanted = ["t"]
    for quantity in QUANTITIES:
        for joint in joint_names:
            name = f"{joint}.{quantity}"
            if name in index:
                wanted.append(name)
            elif quantity in REQUIRED:
                raise LogError(f"{path}: no column {name!r} (the log needs <joint>.q and "
                               f"<joint>.tau for every joint of the robot: "
                               f"{', '.join(joint_names)})")
    for quantity in ("dq", "ddq"):
        given = [f"{j}.{quantity}" in index for j in joint_names]
        if any(given) and not all(given):
            missing = joint_names[given.index(False)]
            raise LogError(f"{path}: column {missing}.{quantity} is missing while other joints "
                           f"have .{quantity}: give it for every joint or for none")
    try:
        data = np.genfromtxt(path, delimiter=",", skip_header=1, dtype=float,
                             usecols=[index[w] for w in wanted], ndmin=2, invalid_raise=True)
    except ValueError as exc:
        raise LogError(f"{path}: {exc}") from None
    if data.shape[0] == 0:
        raise LogError(f"{path} has a header but no data rows")
    column = {name: data[:, k] for k, name in enumerate(wanted)}

    def block(quantity):
        names = [f"{j}.{quantity}" for j in joint_names]
        if names[0] not in column:
            return None
        return np.column_stack([column[name] for name in names])

    ignored = [h for h in header if h not in set(wanted)]
    return JointLog(t=column["t"].copy(), q=block("q"), tau=block("tau"),
                    joint_names=list(joint_names), dq=block("dq"), ddq=block("ddq"),
                    ignored=ignored, source=str(path))


def read_result_npz(path: str | os.PathLike, joint_names: Sequence[str]) -> JointLog:
    """The plant's state, acceleration and applied torque of a saved result
    (:class:`~adaptive_rfpt.simulation.result.SimulationResult`)."""
    result = SimulationResult.load(path)
    names = list(result.joint_names)
    missing = [j for j in joint_names if j not in names]
    if missing:
        raise LogError(f"{path}: the result has no joint {missing[0]!r} (its joints: "
                       f"{', '.join(names)}): give the robot the run used")
    order = [names.index(j) for j in joint_names]
    ignored = [f"{j}.*" for j in names if j not in joint_names]
    return JointLog(t=np.asarray(result.t, dtype=float), q=result.q[:, order],
                    tau=result.tau[:, order], joint_names=list(joint_names),
                    dq=result.dq[:, order], ddq=result.ddq[:, order], ignored=ignored,
                    source=str(path))


def write_csv(log: JointLog, path: str | os.PathLike) -> Path:
    """Write ``log`` as a CSV that :func:`read_csv` reads back."""
    path = Path(path)
    names, blocks = ["t"], [log.t[:, None]]
    for quantity in QUANTITIES:
        values = getattr(log, quantity)
        if values is not None:
            names += [f"{j}.{quantity}" for j in log.joint_names]
            blocks.append(values)
    np.savetxt(path, np.hstack(blocks), delimiter=",", header=",".join(names), comments="",
               fmt="%.17g")
    return path


__all__ = ["BAG_SUFFIXES", "QUANTITIES", "read_csv", "read_log", "read_result_npz", "write_csv"]
