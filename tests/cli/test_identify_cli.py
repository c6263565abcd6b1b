"""``adaptive-rfpt identify``: outputs, and bad logs refused with exit 2 and one line."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

try:
    import tomllib
except ImportError:  # Python 3.10
    import tomli as tomllib

from adaptive_rfpt.cli.app import main
from adaptive_rfpt.identification.readers import write_csv


@pytest.fixture(scope="module")
def csv_log(tmp_path_factory, ur5_clean_log):
    """The perturbed ur5's clean log as a CSV, without accelerations (filtered)."""
    log = ur5_clean_log.slice(slice(None))
    log.ddq = None
    log.dq = None
    return write_csv(log, tmp_path_factory.mktemp("logs") / "ur5.csv")


def _error_line(capsys) -> str:
    lines = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    assert len(lines) == 1, lines
    assert lines[0].startswith("adaptive-rfpt: error: ")
    return lines[0]


def test_identify_writes_every_output(csv_log, tmp_path, capsys, plant_friction):
    out = tmp_path / "ident"
    code = main(["identify", str(csv_log), "--robot", "ur5", "--out", str(out),
                 "--no-progress"])
    assert code == 0, capsys.readouterr().err
    for name in ("parameters.toml", "report.md", "torque.png", "identified.urdf"):
        assert (out / name).is_file(), name
    data = tomllib.loads((out / "parameters.toml").read_text())
    viscous = data["parameters"]["elbow_joint.F_v"]
    assert abs(viscous["value"] - plant_friction[0]) < 5 * viscous["std"] + 1e-3
    assert data["joints"]["elbow_joint"]["F_c"] >= 0.0
    assert set(data["links"]) == {"shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint",
                                  "wrist_1_joint", "wrist_2_joint", "wrist_3_joint"}
    report = (out / "report.md").read_text()
    assert "condition number" in report and "Physically consistent fit" in report


def _rewrite(path: Path, dest: Path, edit) -> Path:
    lines = path.read_text().splitlines()
    dest.write_text("\n".join(edit(lines)) + "\n")
    return dest


def _replace_row(lines, index, make):
    out = list(lines)
    out[index] = make(out[index].split(","), out)
    return out


CASES = {
    "missing column": (lambda lines: [",".join(c for c in line.split(",")[:-1])
                                      for line in lines], r"no column 'wrist_3_joint\.tau'"),
    "duplicated time": (lambda lines: _replace_row(
        lines, 6, lambda cells, out: ",".join([out[5].split(",")[0], *cells[1:]])),
        r"row 6: the time repeats"),
    "non-monotonic time": (lambda lines: _replace_row(
        lines, 9, lambda cells, out: ",".join(["0.001", *cells[1:]])), r"row 9: the time goes"),
    "NaN row": (lambda lines: _replace_row(
        lines, 12, lambda cells, out: ",".join([cells[0], "nan", *cells[2:]])),
        r"row 12 .* column shoulder_pan_joint\.q"),
    "shorter than the filter": (lambda lines: lines[:150], r"shorter than the filter needs"),
}


@pytest.mark.parametrize("case", list(CASES))
def test_bad_log_exits_2_with_one_line(case, csv_log, tmp_path, capsys):
    edit, pattern = CASES[case]
    bad = _rewrite(csv_log, tmp_path / "bad.csv", edit)
    code = main(["identify", str(bad), "--robot", "ur5", "--out", str(tmp_path / "o"),
                 "--no-progress"])
    assert code == 2
    assert re.search(pattern, _error_line(capsys))


def test_log_that_does_not_excite_every_parameter(ur5_one_joint_log, tmp_path, capsys,
                                                   plant_friction):
    path = write_csv(ur5_one_joint_log, tmp_path / "still.csv")
    out = tmp_path / "o"
    code = main(["identify", str(path), "--robot", "ur5", "--out", str(out), "--no-progress",
                 "--no-figures"])
    assert code == 2
    line = _error_line(capsys)
    assert "the log does not excite" in line and "relative std" in line
    data = tomllib.loads((out / "parameters.toml").read_text())
    first = data["parameters"]["shoulder_pan_joint.F_v"]
    assert "identifiable" not in first
    np.testing.assert_allclose(first["value"], plant_friction[0], rtol=1e-6)
    assert data["parameters"]["wrist_3_joint.F_v"]["identifiable"] is False
