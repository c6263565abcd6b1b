"""ROS 2 bags (written here with rosbags' writer) as joint logs."""

from __future__ import annotations

import numpy as np
import pytest

from adaptive_rfpt.cli.app import main
from adaptive_rfpt.identification.log import LogError
from adaptive_rfpt.identification.readers import read_log

rosbags = pytest.importorskip("rosbags")  # the [rosbag] extra; the test extra has it


def write_bag(path, log, topic="/joint_states", extra_joint=True):
    from rosbags.rosbag2 import Writer
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_HUMBLE)
    JointState = store.types["sensor_msgs/msg/JointState"]
    Header = store.types["std_msgs/msg/Header"]
    Time = store.types["builtin_interfaces/msg/Time"]
    names = [*log.joint_names, *(["gripper"] if extra_joint else [])]
    with Writer(path, version=8) as writer:
        connection = writer.add_connection(topic, JointState.__msgtype__, typestore=store)
        writer.add_connection("/other", "std_msgs/msg/String", typestore=store)
        for k, t in enumerate(log.t):
            stamp = 1_000_000_000 + int(round(t * 1e9))
            pad = [0.5] if extra_joint else []
            msg = JointState(header=Header(stamp=Time(sec=stamp // 10 ** 9,
                                                      nanosec=stamp % 10 ** 9), frame_id=""),
                             name=names,
                             position=np.array([*log.q[k], *pad]),
                             velocity=np.array([*log.dq[k], *pad]),
                             effort=np.array([*log.tau[k], *pad]))
            writer.write(connection, stamp, store.serialize_cdr(msg, JointState.__msgtype__))


def test_joint_states_of_a_ros2_bag(ur5_clean_log, tmp_path):
    log = ur5_clean_log.slice(slice(0, 400))
    write_bag(tmp_path / "bag", log)
    back = read_log(tmp_path / "bag", log.joint_names)
    np.testing.assert_allclose(back.t, log.t, rtol=0, atol=1e-9)
    np.testing.assert_array_equal(back.q, log.q)
    np.testing.assert_array_equal(back.tau, log.tau)
    np.testing.assert_array_equal(back.dq, log.dq)
    assert back.ddq is None and back.ignored == ["/joint_states:gripper"]


def test_unknown_topic_is_named(ur5_clean_log, tmp_path, capsys):
    write_bag(tmp_path / "bag", ur5_clean_log.slice(slice(0, 50)))
    with pytest.raises(LogError, match="no sensor_msgs/JointState topic '/arm'"):
        read_log(tmp_path / "bag", ur5_clean_log.joint_names, topic="/arm")
    code = main(["identify", str(tmp_path / "bag"), "--topic", "/arm", "--robot", "ur5",
                 "--out", str(tmp_path / "o")])
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "'/arm'" in err[0] and "/joint_states" in err[0]
