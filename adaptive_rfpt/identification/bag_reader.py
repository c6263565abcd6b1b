"""ROS bags as joint logs: a ``sensor_msgs/JointState`` topic of a ROS 1 bag
(``.bag``) or a ROS 2 bag (its folder, its ``.db3`` or ``.mcap`` file), read
without ROS by the ``rosbags`` package (``pip install adaptive_rfpt[rosbag]``).

Each message gives one sample: the header's stamp [s] (the bag's receive
time where the stamp is zero), and by joint name its position, velocity (when
every message has one per joint) and effort (the torque). Messages that lack
one of the robot's joints are an error naming the message and the joint.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from .log import JointLog, LogError

#: The message type read (ROS 1 and ROS 2 names).
JOINT_STATE = ("sensor_msgs/msg/JointState", "sensor_msgs/JointState")


def _bag_path(path: Path) -> Path:
    """The path ``rosbags`` opens: a ROS 2 bag is its folder."""
    if path.suffix.lower() in (".db3", ".mcap") and (path.parent / "metadata.yaml").is_file():
        return path.parent
    return path


def read_bag(path: str | os.PathLike, joint_names: Sequence[str], *,
             topic: str | None = None) -> JointLog:
    """The ``sensor_msgs/JointState`` messages of ``topic`` (default: the bag's only
    JointState topic) as a log in the order of ``joint_names``."""
    try:
        from rosbags.highlevel import AnyReader
    except ImportError:
        raise LogError("reading ROS bags needs the rosbags package: pip install "
                       "adaptive_rfpt[rosbag] (or pip install rosbags)") from None
    path = Path(path)
    try:
        reader = AnyReader([_bag_path(path)])
        reader.open()
    except Exception as exc:  # noqa: BLE001 - rosbags raises its own error types
        raise LogError(f"cannot read the bag {path}: {exc}") from None
    try:
        states = sorted({c.topic for c in reader.connections if c.msgtype in JOINT_STATE})
        if topic is None:
            if len(states) != 1:
                raise LogError(f"{path} has {len(states)} sensor_msgs/JointState topics "
                               f"({', '.join(states) or 'none'}): choose one with --topic")
            topic = states[0]
        elif topic not in states:
            others = sorted({c.topic for c in reader.connections})
            raise LogError(f"{path} has no sensor_msgs/JointState topic {topic!r} (its "
                           f"JointState topics: {', '.join(states) or 'none'}; all topics: "
                           f"{', '.join(others)})")
        connections = [c for c in reader.connections if c.topic == topic]
        times, q, dq, tau = [], [], [], []
        has_velocity = True
        for k, (connection, received, raw) in enumerate(reader.messages(connections)):
            msg = reader.deserialize(raw, connection.msgtype)
            index = {name: i for i, name in enumerate(msg.name)}
            missing = [j for j in joint_names if j not in index]
            if missing:
                raise LogError(f"{path}: message {k + 1} on {topic} has no joint {missing[0]!r} "
                               f"(it has {', '.join(msg.name)})")
            rows = [index[j] for j in joint_names]
            if len(msg.effort) != len(msg.name):
                raise LogError(f"{path}: message {k + 1} on {topic} has no effort per joint "
                               "(the torque identification needs)")
            stamp = msg.header.stamp
            t = stamp.sec + 1e-9 * stamp.nanosec if (stamp.sec or stamp.nanosec) \
                else 1e-9 * received
            times.append(t)
            q.append(np.asarray(msg.position, dtype=float)[rows])
            tau.append(np.asarray(msg.effort, dtype=float)[rows])
            if len(msg.velocity) == len(msg.name):
                dq.append(np.asarray(msg.velocity, dtype=float)[rows])
            else:
                has_velocity = False
    finally:
        reader.close()
    if not times:
        raise LogError(f"{path}: no messages on {topic}")
    t = np.array(times)
    ignored = [f"{topic}:{name}" for name in msg.name if name not in set(joint_names)]
    return JointLog(t - t[0], np.array(q), np.array(tau), list(joint_names),
                    dq=np.array(dq) if has_velocity else None, ignored=ignored,
                    source=f"{path} ({topic})")


__all__ = ["JOINT_STATE", "read_bag"]
