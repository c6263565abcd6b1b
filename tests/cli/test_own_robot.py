"""``adaptive-rfpt run`` and ``replay`` on robots users bring (the outside-style
robots of ``conftest.OutsideRobots``)."""

from __future__ import annotations

import json

import pytest

from adaptive_rfpt.cli import main
from adaptive_rfpt.simulation import SimulationResult

SHORT = ["--duration", "0.01", "--no-figures", "--no-progress"]


def run(capsys, *argv):
    code = main(["run", *argv])
    out, err = capsys.readouterr()
    return code, out, err


def test_lock_joints_from_the_command_line_is_applied_before_the_check(
        outside_robots, tmp_path, capsys):
    code, out, err = run(capsys, "--robot", str(outside_robots.urdf), *SHORT, "--no-replay",
                         "--set", 'robot.lock_joints=["J5"]', "--out", str(tmp_path / "a"))
    assert code == 0, err
    # The note counts the joints of the run, and the default scenario is not named.
    assert "note: robot outside_arm (2 joints)" in out
    assert "settings of" not in out
    assert "(2 joints, base parameter space" in out
    # Without the lock, the refusal says how to lock.
    code, _, err = run(capsys, "--robot", str(outside_robots.urdf), *SHORT,
                       "--out", str(tmp_path / "b"))
    assert code == 2
    assert "joint 'J5' moves nothing" in err and "lock_joints = ['J5']" in err


def test_a_named_scenario_still_says_whose_settings_it_has(outside_robots, tmp_path, capsys):
    code, out, err = run(capsys, "paper-lugre", "--robot", str(outside_robots.urdf), *SHORT,
                         "--no-replay", "--set", 'robot.lock_joints=["J5"]',
                         "--out", str(tmp_path / "a"))
    assert code == 0, err
    assert "(the settings of 'paper-lugre' are for cart_beam_hamper)" in out


def test_missing_meshes_are_named_once_and_package_path_finds_them(
        outside_robots, tmp_path, capsys):
    lock = ["--set", 'robot.lock_joints=["J5"]']
    code, _, err = run(capsys, "--robot", str(outside_robots.elsewhere), *SHORT, *lock,
                       "--out", str(tmp_path / "alone"))
    assert code == 0, err
    assert err.count("mesh files not found") == 1
    assert "2 mesh files not found (package://outside_arm/meshes/fore.obj, " \
           "package://outside_arm/meshes/upper.stl)" in err
    code, _, err = run(capsys, "--robot", str(outside_robots.elsewhere), *SHORT, *lock,
                       "--package-path", str(outside_robots.workspace),
                       "--out", str(tmp_path / "found"))
    assert code == 0, err
    assert "1 mesh file not found (package://outside_arm/meshes/fore.obj)" in err
    summary = json.loads((tmp_path / "found" / "summary.json").read_text())
    assert summary["scenario"]["robot"]["package_path"] == [
        str(outside_robots.workspace.resolve())]
    # replay: the result's own search folders, or more from --package-path.
    result = tmp_path / "alone" / "result.npz"
    assert main(["replay", str(result), "--html", str(tmp_path / "r.html")]) == 0
    assert "2 mesh files not found" in capsys.readouterr().err
    assert main(["replay", str(result), "--html", str(tmp_path / "r.html"),
                 "--package-path", str(outside_robots.workspace)]) == 0
    assert "1 mesh file not found" in capsys.readouterr().err


def test_a_scenario_file_takes_package_path_relative_to_itself(outside_robots, capsys):
    scenario = outside_robots.root / "mine.toml"
    scenario.write_text(
        'name = "mine"\nduration = 0.01\n[robot]\nname = "elsewhere.urdf"\n'
        'lock_joints = ["J5"]\npackage_path = ["workspace"]\nurdf_friction = true\n'
        '[trajectory]\ntype = "excitation"\n')
    out = outside_robots.root / "out"
    code, _, err = run(capsys, str(scenario), "--no-figures", "--no-progress", "--no-replay",
                       "--out", str(out))
    assert code == 0, err
    assert "1 mesh file not found" in err
    assert "joint damping or friction" not in err  # applied, so nothing is left out
    result = SimulationResult.load(out / "result.npz")
    assert result.metadata["robot"]["package_path"] == [
        str(outside_robots.workspace.resolve())]
    scenario.write_text(scenario.read_text().replace('"workspace"', '"nowhere"'))
    code, _, err = run(capsys, str(scenario), "--out", str(out))
    assert code == 2 and "robot.package_path[0]: names the folder 'nowhere'" in err


def test_a_xacro_robot_runs(outside_robots, tmp_path, capsys):
    pytest.importorskip("xacro")
    code, out, err = run(capsys, "--robot", str(outside_robots.xacro), *SHORT, "--no-replay",
                         "--out", str(tmp_path / "x"))
    assert code == 0, err
    assert "note: robot arm (2 joints)" in out


@pytest.mark.parametrize("value, message", [
    ("robot.fix_base=1", "robot.fix_base: must be true or false"),
    ("robot.root_pose=[0, 0, 1]", "robot.root_pose: applies only with fix_base = true"),
    ("robot.urdf_friction='yes'", "robot.urdf_friction: must be true or false"),
])
def test_bad_robot_keys_name_the_key(value, message, tmp_path, capsys):
    code, _, err = run(capsys, "--robot", "ur5", *SHORT, "--set", value,
                       "--out", str(tmp_path / "x"))
    assert code == 2 and message in err


def test_the_robots_table_shows_what_gravity_does_to_the_effort_limits(outside_robots):
    import warnings

    from adaptive_rfpt.cli.robots import gravity_load_text
    from adaptive_rfpt.robots import load_robot

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        robot = load_robot(outside_robots.urdf, lock_joints=["J5"])
        weak = load_robot(outside_robots.urdf.read_text().replace('effort="10"', 'effort="1"'),
                          lock_joints=["J5"])
    # J2 carries the forearm (1 kg at 0.15 m): 1.47 N m of its 10 N m at q = 0.
    assert gravity_load_text(robot) == "gravity at neutral: <= 15 % of the effort limits"
    assert gravity_load_text(weak) == "gravity beyond the effort limit of J2 (lock them)"
