"""Log readers: CSV columns by name, result files, and the bad input they refuse."""

from __future__ import annotations

import numpy as np
import pytest

from adaptive_rfpt.identification.log import JointLog, LogError
from adaptive_rfpt.identification.readers import read_csv, read_log, write_csv


def _small_log(names, rows=50):
    t = np.arange(rows) * 0.01
    q = np.sin(t[:, None] + np.arange(len(names)))
    return JointLog(t, q, 2.0 * q, list(names), dq=np.cos(t[:, None] + np.arange(len(names))))


def test_csv_round_trip_in_any_column_order_lists_ignored_columns(tmp_path):
    names = ["a", "b"]
    log = _small_log(names)
    path = tmp_path / "log.csv"
    header = ["b.tau", "t", "temperature", "a.q", "b.q", "a.tau", "b.dq", "a.dq"]
    columns = {"t": log.t, "temperature": np.full(len(log.t), 25.0)}
    for j, name in enumerate(names):
        columns |= {f"{name}.q": log.q[:, j], f"{name}.tau": log.tau[:, j],
                    f"{name}.dq": log.dq[:, j]}
    np.savetxt(path, np.column_stack([columns[h] for h in header]), delimiter=",",
               header=",".join(header), comments="")
    back = read_log(path, names)
    np.testing.assert_allclose(back.q, log.q, rtol=0, atol=1e-15)
    np.testing.assert_allclose(back.tau, log.tau, rtol=0, atol=1e-15)
    np.testing.assert_allclose(back.dq, log.dq, rtol=0, atol=1e-15)
    assert back.ddq is None
    assert back.ignored == ["temperature"]


def test_write_csv_reads_back(tmp_path):
    log = _small_log(["x", "y", "z"])
    back = read_csv(write_csv(log, tmp_path / "log.csv"), log.joint_names)
    np.testing.assert_allclose(back.q, log.q, rtol=1e-15, atol=0)
    np.testing.assert_allclose(back.t, log.t, rtol=1e-15, atol=0)


def _write(path, header, rows):
    path.write_text(",".join(header) + "\n" + "\n".join(",".join(str(x) for x in r)
                                                         for r in rows) + "\n")
    return path


def test_missing_joint_column_is_named(tmp_path):
    path = _write(tmp_path / "log.csv", ["t", "a.q", "a.tau", "b.q"], [[0, 0, 0, 0]])
    with pytest.raises(LogError, match=r"no column 'b\.tau'"):
        read_log(path, ["a", "b"])


@pytest.mark.parametrize(("times", "row", "what"), [
    ([0.0, 0.1, 0.1, 0.3], 3, "repeats"),
    ([0.0, 0.1, 0.05, 0.3], 3, "goes back"),
])
def test_bad_times_name_the_row(tmp_path, times, row, what):
    path = _write(tmp_path / "log.csv", ["t", "a.q", "a.tau"], [[t, 0, 0] for t in times])
    with pytest.raises(LogError, match=rf"row {row}: the time {what}"):
        read_log(path, ["a"])


def test_nan_row_names_row_and_column(tmp_path):
    rows = [[0.0, 0, 0], [0.1, 0.2, 1.0], [0.2, "nan", 1.0], [0.3, 0.1, 1.0]]
    path = _write(tmp_path / "log.csv", ["t", "a.q", "a.tau"], rows)
    with pytest.raises(LogError, match=r"row 3 has a non-finite value .* column a\.q"):
        read_log(path, ["a"])
    rows[2][1] = ""  # an empty field is missing too
    with pytest.raises(LogError, match=r"row 3 .* column a\.q"):
        read_log(_write(tmp_path / "empty.csv", ["t", "a.q", "a.tau"], rows), ["a"])


def test_velocities_for_some_joints_only_are_refused(tmp_path):
    path = _write(tmp_path / "log.csv", ["t", "a.q", "a.tau", "b.q", "b.tau", "a.dq"],
                  [[0, 0, 0, 0, 0, 0]])
    with pytest.raises(LogError, match=r"b\.dq is missing"):
        read_log(path, ["a", "b"])


def test_result_npz_of_another_robot_is_refused(tmp_path, cbh_robot):
    from adaptive_rfpt.scenarios import get_scenario

    result = get_scenario("paper-nominal-rfpt").replace(duration=0.01).build().run()
    path = result.save(tmp_path / "result.npz")
    log = read_log(path, cbh_robot.joint_names)
    np.testing.assert_array_equal(log.q, result.q)
    np.testing.assert_array_equal(log.ddq, result.ddq)
    with pytest.raises(LogError, match="has no joint 'shoulder_pan_joint'"):
        read_log(path, ["shoulder_pan_joint"])
