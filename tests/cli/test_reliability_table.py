"""Reliability, round two: the classes of inputs that broke a promise,
one table of cases (exit 2, one line naming the file or key and the fix), then
the signals, concurrency and output cases one test each.

Each case is ``argv`` (``{tmp}`` is the fixture folder), the files to write
first (name -> text) and a fragment the error must hold. ``ur5.npz`` is a short
valid result; ``tampered-KIND.npz`` are copies of a cart-beam-hamper result
with one member broken (see :data:`TAMPERED`).
"""

from __future__ import annotations

import io
import json
import os
import signal
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import numpy as np
import pytest

from adaptive_rfpt.cli import main
from adaptive_rfpt.scenarios import get_scenario
from adaptive_rfpt.simulation import SimulationResult

QUICK = ["--no-figures", "--no-replay", "-q"]

SWEEP = '[sweep]\nbase = "paper-nominal-rfpt"\ntransient = 0.01\n[sweep.set]\nduration = 0.02\n'

#: Tampered results: kind -> (how, the fragment the error holds).
TAMPERED = {
    "metadata-not-object": ("metadata", "member 'metadata' must be a JSON object, got list"),
    "inner-metadata-list": ("inner", "metadata 'metadata' must be a JSON object, got list"),
    "joint-names-number": ("joint_names", "metadata 'joint_names' must be a list of names"),
    "huge-shape": ("huge", "member 'q' declares shape (100000000000, 3)"),
    "q-rank": ("q_rank", "member 'q' has shape (3,), expected (3, 3)"),
    "q-width": ("q_width", "member 'q' has shape (3, 2), expected (3, 3)"),
    "parameter-names-short": ("parameters", "metadata 'metadata.theta_true' must be 2 numbers "
                                            "(one per parameter)"),
    "theta-hat-width": ("theta_hat", "member 'theta_hat' has shape (3, 4), expected (3, 5)"),
    # round three: a string where a number belongs, a time that is not a time, not a zip
    "robot-gravity-string": ("gravity", "metadata 'metadata.robot.gravity' must be a number, "
                                        "got str"),
    "t-nan": ("t_nan", "member 't' must be finite and nondecreasing"),
    "t-backwards": ("t_backwards", "member 't' must be finite and nondecreasing"),
    "text-named-npz": ("text", "it is not an .npz archive (a zip file)"),
}
#: Commands that read a result.
READERS = {
    "plot": ["plot", "{file}", "--out", "{tmp}/figs"],
    "replay": ["replay", "{file}", "--html", "{tmp}/r.html"],
    "from-result": ["run", "--from-result", "{file}", *QUICK],
    "show": ["scenarios", "--show", "{file}"],
}

CASES = {
    # -- sizes that broke the run instead of the check --
    "duration 1e308": (["run", "--duration", "1e308"], None,
                       "duration: inf control cycles (duration 1e+308 s / dt 0.0001 s); the "
                       "limit is 1e+09: shorten the duration or raise dt"),
    "dt 1e-11": (["run", "--dt", "1e-11"], None, "duration: 2e+12 control cycles"),
    "toml duration 1e20": (["run", "{tmp}/s.toml"], {"s.toml": "duration = 1e20\n"},
                           "s.toml: duration: 1e+24 control cycles"),
    "sensor delay huge": (["run", "{tmp}/s.toml"],
                          {"s.toml": "duration = 0.01\n[sensor]\ndelay = 1000000000000\n"},
                          "sensor.delay: 1000000000000 cycles is longer than the run (100 "
                          "cycles)"),
    "log every beyond the run": (["run", "--duration", "0.01", "--log-every", "500"], None,
                                 "log_every: log_every = 500 leaves 1 logged row of the run's "
                                 "100 control cycles; a result needs two rows: log_every must "
                                 "be at most 99"),
    "log every equal to the run": (["run", "--duration", "0.01", "--log-every", "100"], None,
                                   "log_every must be at most 99"),
    "replay fps 1e12": (["replay", "{tmp}/ur5.npz", "--fps", "1e12"], None,
                        "fps = 1e+12 gives 1e+09 frames for the 0.001 s replay; the limit is "
                        "100000 frames: use fps <= 1e+08"),
    "sweep num 1e12": (["sweep", "{tmp}/w.toml", "--out", "{tmp}/w", "--dry-run"],
                       {"w.toml": SWEEP + '[sweep.grid]\n"gains.Lambda" = { start = 1.0, '
                                          'stop = 2.0, num = 1000000000000 }\n'},
                       'sweep.grid."gains.Lambda".num: must be <= 1000000'),
    "sweep samples 1e9": (["sweep", "{tmp}/w.toml", "--out", "{tmp}/w", "--dry-run"],
                          {"w.toml": SWEEP + '[sweep.random]\nsamples = 1000000000\n'
                                             '"gains.Lambda" = { distribution = "uniform", '
                                             'low = 1.0, high = 2.0 }\n'},
                          "sweep.random.samples: must be <= 10000000"),
    "sweep points product": (["sweep", "{tmp}/w.toml", "--out", "{tmp}/w", "--dry-run"],
                             {"w.toml": SWEEP + '[sweep.grid]\n"gains.Lambda" = { start = 1.0, '
                                                'stop = 2.0, num = 100000 }\n"gains.alpha" = '
                                                '{ start = 1.0, stop = 2.0, num = 1000 }\n'},
                             "sweep: has 1e+08 points (100000 x 1000); the limit is 1e+07"),
    # -- deeply nested TOML --
    "toml nested 5000 levels": (["run", "{tmp}/s.toml"],
                                {"s.toml": "x = " + "[" * 5000 + "]" * 5000 + "\n"},
                                "s.toml: invalid TOML: nested too deeply"),
    "sweep nested 5000 levels": (["sweep", "{tmp}/w.toml", "--out", "{tmp}/w", "--dry-run"],
                                 {"w.toml": "x = " + "[" * 5000 + "]" * 5000 + "\n"},
                                 "w.toml: invalid TOML: nested too deeply"),
    "toml nested 40 tables": (["run", "{tmp}/s.toml"],
                              {"s.toml": "[" + ".".join(["a"] * 40) + "]\nx = 1\n"},
                              "nested more than 32 levels deep"),
    # -- messages that named no key --
    "gains Lambda 1e308": (["run", "{tmp}/s.toml"], {"s.toml": "[gains]\nLambda = 1e308\n"},
                           "s.toml: gains.Lambda: must be at most 1e+12 in magnitude, got 1e+308"),
    "payload mass 1e308": (["run", "{tmp}/s.toml"],
                           {"s.toml": '[[events]]\ntype = "payload"\ntime = 1.0\n'
                                      "mass = 1e308\n"},
                           "s.toml: events[0].mass: must be at most 1e+12 in magnitude [kg]"),
    "ragged gain matrix": (["run", "{tmp}/s.toml"],
                           {"s.toml": "[gains]\nK_D = [[100.0, 0.0, 0.0], [0.0, 100.0]]\n"},
                           "s.toml: gains.K_D: is ragged: its rows have 2, 3 entries"),
    "gain vector of the wrong length": (["run", "{tmp}/s.toml"],
                                        {"s.toml": "duration = 0.01\n[gains]\n"
                                                   "K_D = [100.0, 100.0]\n"},
                                        "s.toml: gains: gain K_D as a vector needs 3 entries"),
    "ragged sines": (["run", "{tmp}/s.toml"],
                     {"s.toml": '[trajectory]\ntype = "sines"\n'
                                "amplitudes = [[0.1, 0.2], [0.3], [0.1, 0.0]]\n"
                                "frequencies = [[1.0, 2.0], [1.0], [1.0, 2.0]]\n"},
                     "s.toml: trajectory.amplitudes: is ragged"),
    "bad phases": (["run", "{tmp}/s.toml"],
                   {"s.toml": '[trajectory]\ntype = "sines"\n'
                              "amplitudes = [[0.1], [0.3], [0.1]]\n"
                              "frequencies = [[1.0], [1.0], [1.0]]\nphases = [0.0, 1.0]\n"},
                   "s.toml: trajectory.phases: has shape (2,), amplitudes (3, 1)"),
    "sines for the wrong number of joints": (["run", "{tmp}/s.toml"],
                                             {"s.toml": 'duration = 0.01\n[trajectory]\n'
                                                        'type = "sines"\n'
                                                        "amplitudes = [[0.1], [0.3]]\n"
                                                        "frequencies = [[1.0], [1.0]]\n"},
                                             "trajectory.amplitudes: has 2 rows (joints), the "
                                             "robot has 3 joints"),
    "sensor seed negative": (["run", "{tmp}/s.toml"], {"s.toml": "[sensor]\nseed = -1\n"},
                             "s.toml: sensor.seed: must be >= 0, got -1"),
    "perturbation seed fractional": (["run", "{tmp}/s.toml"],
                                     {"s.toml": '[robot]\nname = "ur5"\n[model.perturbation]\n'
                                                "seed = 1.5\n"},
                                     "model.perturbation.seed: must be a whole number"),
    # -- physically invalid URDFs: refused on load, naming the link (robots/validity.py) --
    "urdf mass nan": (["run", "--robot", "{tmp}/bad.urdf"],
                      {"bad.urdf": {"tool_inertial": {"mass": "nan"}}},
                      "mass [nan] is not a float"),
    "urdf leaf without inertial": (["run", "--robot", "{tmp}/bad.urdf"],
                                   {"bad.urdf": {"tool_inertial": ""}},
                                   "joint 'slide' moves nothing: its link has no mass and no "
                                   "inertia"),
    "urdf zero axis": (["run", "--robot", "{tmp}/bad.urdf"],
                       {"bad.urdf": {"axis": "0 0 0"}},
                       "joint 'shoulder' has the axis [0.0, 0.0, 0.0]"),
    "urdf negative mass": (["run", "--robot", "{tmp}/bad.urdf"],
                           {"bad.urdf": {"tool_inertial": {"mass": "-1"}}},
                           "link 'tool'"),
    # -- a scenario's name is a folder name: no path outside runs/ --
    "name with ..": (["run", "{tmp}/s.toml"], {"s.toml": 'name = "../../etc/evil"\n'},
                     "s.toml: name: is '../../etc/evil': a name may hold letters, digits"),
    "name absolute": (["run", "{tmp}/s.toml"], {"s.toml": 'name = "/tmp/evil"\n'},
                      "s.toml: name: is '/tmp/evil'"),
    "name set on the command line": (["run", "--set", 'name="../x"'], None, "name: is '../x'"),
    # -- ports --
    "replay port 99999": (["replay", "{tmp}/ur5.npz", "--live", "--port", "99999"], None,
                          "--port: must be <= 65535, got 99999"),
    "replay port 0": (["replay", "{tmp}/ur5.npz", "--port", "0"], None,
                      "--port: must be >= 1, got 0"),
    # -- one override mechanism: wrong paths and values of --set --
    "set unknown field": (["run", "--set", "gain.Lambda=5"], None,
                          "'gain.Lambda' does not start with a scenario field: 'gain' is "
                          "unknown (did you mean 'gains'?)"),
    "set unknown key": (["run", "--set", "gains.Lamda=5"], None,
                        "gains.Lamda: unknown key (did you mean 'gains.Lambda'?)"),
    "set bad value": (["run", "--set", "gains.Lambda=[1,"], None, "is not a TOML value"),
    "set without a value": (["run", "--set", "gains.Lambda"], None, "is not PATH=VALUE"),
    "set wrong type": (["run", "--set", "duration=true"], None,
                       "duration: must be a number [s], got the boolean true"),
    "set into a number": (["run", "--set", "duration.x=1"], None,
                          "duration is the number 20.0, not a table or an array"),
    # -- round three: where the input is at fault, exit 2 and the cause (not "internal") --
    "fault cycles a huge integer": (["run", "{tmp}/s.toml"],
                                    {"s.toml": "duration = 0.01\n[sensor]\n[[sensor.faults]]\n"
                                               'type = "nan"\nstart = 0.001\n'
                                               f"cycles = {10**29}\n"},
                                    "sensor.faults[0].cycles: must be <= 1000000000"),
    "log_every a huge integer": (["run", "{tmp}/s.toml"], {"s.toml": f"log_every = {10**40}\n"},
                                 "log_every: must be <= 2**62 (a 64-bit integer), got the "
                                 "number 1.000e+40"),
    "urdf a loop of symbolic links": (["run", "--robot", "{tmp}/loop1.urdf"], None,
                                      "--robot: cannot resolve the URDF path"),
    "urdf /dev/null": (["run", "--robot", "/dev/null"], None,
                       "/dev/null is a device or special file, not a URDF file"),
    "urdf /dev/zero": (["run", "--robot", "/dev/zero"], None,
                       "/dev/zero is a device or special file, not a URDF file"),
    "urdf a folder": (["run", "--robot", "{tmp}/csv-is-a-folder"], None,
                      "csv-is-a-folder is a folder, not a URDF file"),
    "robot empty": (["run", "--robot", ""], None, "--robot: is empty: give a robot name"),
    "urdf beyond the size limit": (["run", "--robot", "{tmp}/huge.urdf"], None,
                                   "has 68157440 bytes; the limit is 67108864 (64 MiB)"),
    "toml beyond the size limit": (["run", "{tmp}/huge.toml"], None,
                                   "has more than 16777216 bytes (the limit, 16 MiB)"),
    "scenario file a folder": (["run", "{tmp}/folder.toml"], None,
                               "folder.toml is not a file: give the path of a scenario file"),
    "urdf mass 1e300": (["run", "--robot", "{tmp}/bad.urdf"],
                        {"bad.urdf": {"tool_inertial": {"mass": "1e300"}}},
                        "has an absurd mass 1e+300 kg (the limits: mass 1e+12 kg"),
    "urdf centre of mass 1e9": (["run", "--robot", "{tmp}/bad.urdf"],
                                {"bad.urdf": {"tool_inertial": {"xyz": "1e9 0 0"}}},
                                "has an absurd centre of mass 1e+09 m"),
    "events beyond the limit": (["run", "{tmp}/s.toml"],
                                {"s.toml": "duration = 1.0\n" + '[[events]]\ntype = "payload"\n'
                                           "time = 0.5\nmass = 1.0\n" * 101},
                                "events: has 101 tables; the limit is 100 events"),
    "a value of 1 MB is not echoed whole": (["run", "{tmp}/s.toml"],
                                            {"s.toml": f'controller = "{"x" * 10**6}"\n'},
                                            "characters]...xxxx"),
    "out component longer than 255": (["run", "--duration", "0.01", "--out",
                                       "{tmp}/" + "a" * 300], None,
                                      "a name in the path is too long (at most 255 bytes)"),
    "set value spanning lines": (["run", "--set", "gains.Lambda=5\nfoo=3"], None,
                                 "is more than one TOML value (it goes on after a line break)"),
    "set value spanning a table": (["run", "--set", 'description="x"\n[gains]\nLambda=1'], None,
                                   "is more than one TOML value"),
    "replay speed huge": (["replay", "{tmp}/ur5.npz", "--speed", "1e9"], None,
                          "--speed: must be between 0.001 and 1000, got 1e9"),
    "replay speed tiny": (["replay", "{tmp}/ur5.npz", "--speed", "1e-9"], None,
                          "--speed: must be between 0.001 and 1000"),
    "replay html and live": (["replay", "{tmp}/ur5.npz", "--html", "{tmp}/r.html", "--live"],
                             None, "--html writes an offline file, --live a live replay"),
    "replay html and loop": (["replay", "{tmp}/ur5.npz", "--html", "{tmp}/r.html", "--loop"],
                             None, "--html writes an offline file, --loop a live replay"),
    "sweep out a file": (["sweep", "{tmp}/w.toml", "--out", "{tmp}/a_file"],
                         {"w.toml": SWEEP + '[sweep.grid]\n"gains.Lambda" = [5.0]\n'},
                         "a_file is a file, not a folder"),
    "sweep out under a file": (["sweep", "{tmp}/w.toml", "--out", "{tmp}/a_file/w"],
                               {"w.toml": SWEEP + '[sweep.grid]\n"gains.Lambda" = [5.0]\n'},
                               "a_file is a file, not a folder"),
    "sweep results.csv a folder": (["sweep", "{tmp}/w.toml", "--out", "{tmp}/csv-is-a-folder"],
                                   {"w.toml": SWEEP + '[sweep.grid]\n"gains.Lambda" = [5.0]\n'},
                                   "results.csv is not a file: a sweep writes its results.csv"),
    "sweep scheduler not an address": (["sweep", "{tmp}/w.toml", "--out", "{tmp}/w",
                                        "--scheduler", "not-an-address"],
                                       {"w.toml": SWEEP + '[sweep.grid]\n"gains.Lambda" = [5.0]\n'},
                                       "--scheduler: 'not-an-address' is not a scheduler address"),
    "sweep literal axis beyond the limit": (
        ["sweep", "{tmp}/w.toml", "--out", "{tmp}/w", "--dry-run"],
        {"w.toml": SWEEP + '[sweep.grid]\n"gains.Lambda" = [' + "1.0, " * 1_000_001 + "]\n"},
        'sweep.grid."gains.Lambda": has 1000001 values; the limit is 1e+06 per axis'),
}
for _kind, (_how, _fragment) in TAMPERED.items():
    for _reader, _argv in READERS.items():
        CASES[f"tampered {_kind} ({_reader})"] = (
            [a.replace("{file}", f"{{tmp}}/tampered-{_kind}.npz") for a in _argv], None,
            _fragment)


def _rewrite(src: Path, dst: Path, replace: dict[str, bytes]) -> None:
    """Copy the .npz ``src`` to ``dst`` with some members' bytes replaced."""
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w") as zout:
        for item in zin.infolist():
            name = item.filename.removesuffix(".npy")
            zout.writestr(item.filename, replace.get(name, zin.read(item.filename)))


def _npy(array: np.ndarray) -> bytes:
    buffer = io.BytesIO()
    np.save(buffer, array)
    return buffer.getvalue()


def _tamper(good: Path, dst: Path, how: str) -> None:
    result = SimulationResult.load(good)
    header = json.loads(str(np.load(good)["metadata"]))
    replace: dict[str, bytes] = {}
    if how == "metadata":
        replace["metadata"] = _npy(np.array(json.dumps([1, 2])))
    elif how == "inner":
        replace["metadata"] = _npy(np.array(json.dumps({**header, "metadata": [1]})))
    elif how == "joint_names":
        replace["metadata"] = _npy(np.array(json.dumps({**header, "joint_names": 5})))
    elif how == "parameters":
        replace["metadata"] = _npy(np.array(json.dumps(
            {**header, "parameter_names": header["parameter_names"][:2]})))
    elif how == "huge":
        buffer = io.BytesIO()
        np.lib.format.write_array_header_1_0(
            buffer, {"descr": "<f8", "fortran_order": False, "shape": (10**11, 3)})
        replace["q"] = buffer.getvalue() + b"\0" * 72
    elif how == "q_rank":
        replace["q"] = _npy(result.q[:, 0])
    elif how == "q_width":
        replace["q"] = _npy(result.q[:, :2])
    elif how == "theta_hat":
        replace["theta_hat"] = _npy(result.theta_hat[:, :4])
    elif how == "gravity":
        inner = {**header["metadata"], "robot": {**header["metadata"]["robot"], "gravity": "x"}}
        replace["metadata"] = _npy(np.array(json.dumps({**header, "metadata": inner})))
    elif how == "t_nan":
        replace["t"] = _npy(np.where(np.arange(len(result.t)) == 1, np.nan, result.t))
    elif how == "t_backwards":
        replace["t"] = _npy(result.t[::-1].copy())
    elif how == "text":
        dst.write_text("just some text, saved as .npz\n")
        return
    _rewrite(good, dst, replace)


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("reliability")
    get_scenario("ur5").run(duration=0.002).save(tmp / "ur5.npz")
    good = tmp / "good.npz"
    get_scenario("paper-nominal").run(duration=3e-4).save(good)
    for kind, (how, _) in TAMPERED.items():
        _tamper(good, tmp / f"tampered-{kind}.npz", how)
    (tmp / "a_file").write_text("not a folder")
    (tmp / "loop1.urdf").symlink_to(tmp / "loop2.urdf")
    (tmp / "loop2.urdf").symlink_to(tmp / "loop1.urdf")
    (tmp / "folder.toml").mkdir()
    (tmp / "csv-is-a-folder" / "results.csv").mkdir(parents=True)
    for name, size in (("huge.toml", 17 * 2**20), ("huge.urdf", 65 * 2**20)):
        with open(tmp / name, "wb") as handle:  # sparse: no disk space used
            handle.truncate(size)
    return tmp


def test_the_table_covers_every_class():
    """Every command that reads user input has cases, every tampered member is read
    by every reader, and no two cases are the same input."""
    assert len(CASES) >= 110
    assert {argv[0] for argv, _, _ in CASES.values()} >= {"run", "replay", "sweep", "plot",
                                                          "scenarios"}
    for kind in TAMPERED:
        readers = [case for case in CASES if case.startswith(f"tampered {kind} (")]
        assert len(readers) == len(READERS), kind
    inputs = [(tuple(argv), repr(texts)) for argv, texts, _ in CASES.values()]
    assert len(set(inputs)) == len(inputs)


@pytest.mark.parametrize("case", list(CASES))
def test_bad_inputs_exit_2_naming_the_key(case, files, tmp_path, monkeypatch, refuses_input,
                                          two_links):
    monkeypatch.chdir(tmp_path)
    argv, texts, fragment = CASES[case]
    for name, text in (texts or {}).items():  # a dict: the two-link URDF so changed
        (files / name).write_text(text if isinstance(text, str) else two_links(**text))
    argv = [a.replace("{tmp}", str(files)) for a in argv]
    if argv[0] == "run" and "-q" not in argv:
        argv += QUICK
    refuses_input(argv, fragment)
    assert not list(tmp_path.rglob("result.npz"))
    assert not list((files / "figs").glob("*.png"))


# -- one did-you-mean for a wrong path, on the command line and in a sweep file --------


def test_a_wrong_path_gets_the_same_message_in_the_cli_and_a_sweep(tmp_path, monkeypatch,
                                                                    capsys):
    monkeypatch.chdir(tmp_path)
    for path, message in (("gain.Lambda", "'gain.Lambda' does not start with a scenario "
                                          "field: 'gain' is unknown (did you mean 'gains'?)"),
                          ("gains.Lamda", "gains.Lamda: unknown key (did you mean "
                                          "'gains.Lambda'?)")):
        assert main(["run", "--set", f"{path}=5", *QUICK]) == 2
        cli = capsys.readouterr().err
        (tmp_path / "w.toml").write_text(SWEEP + f'[sweep.grid]\n"{path}" = [5]\n')
        assert main(["sweep", "w.toml", "--out", "w", "--dry-run"]) == 2
        sweep = capsys.readouterr().err
        assert message in cli and message in sweep, (cli, sweep)


def test_set_reaches_the_scenario_after_the_shorthands(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["run", "--duration", "0.02", "--set", "gains.Lambda=5", "--set",
                 "initial_state.q=[0, 0.1, 0]", "--set", "controller=slotine-li",
                 "--set", "duration=0.03", "--set", "gains.K_D={ relative = 50.0 }",
                 "--out", "o", *QUICK]) == 0
    s = json.loads((tmp_path / "o" / "summary.json").read_text())["scenario"]
    assert s["gains"]["Lambda"] == 5 and s["controller"] == "slotine-li"
    assert s["duration"] == 0.03  # --set applies after --duration
    assert s["initial_state"]["q"] == [0, 0.1, 0] and s["gains"]["K_D"] == {"relative": 50.0}
    result = SimulationResult.load(tmp_path / "o" / "result.npz")
    np.testing.assert_array_equal(result.q[0], [0.0, 0.1, 0.0])
    assert len(result.t) == 300


# -- a dry run of a million points builds only the points it shows ---------------------


def test_a_dry_run_of_a_million_points_builds_a_few(tmp_path, monkeypatch, capsys):
    from adaptive_rfpt.sweeps import spec as sweep_spec

    monkeypatch.chdir(tmp_path)
    (tmp_path / "w.toml").write_text(
        SWEEP + '[sweep.grid]\n"gains.Lambda" = { start = 1.0, stop = 20.0, num = 1000 }\n'
        '"gains.alpha" = { start = 0.5, stop = 2.0, num = 1000 }\n')
    built = []
    real = sweep_spec.point_scenario

    def counting(*args, **kwargs):
        built.append(1)
        return real(*args, **kwargs)

    monkeypatch.setattr(sweep_spec, "point_scenario", counting)
    assert main(["sweep", "w.toml", "--out", "w", "--dry-run"]) == 0
    out = capsys.readouterr().out
    assert "sweep 'w' of 'paper-nominal-rfpt', 1000000 points" in out
    assert out.count("  point ") == 50 and "... and 999950 more points" in out
    assert "1000 values [1, 1.019, 1.038, ..., 19.98, 20]" in out
    # the first point, each axis value on its own, and the points shown: not a million
    assert len(built) <= 1 + 2000 + 50
    assert not (tmp_path / "w").exists()


# -- an unexpected exception is an internal error, not bad usage ------------------------


def test_an_internal_error_exits_1_in_one_line(tmp_path, monkeypatch, capsys):
    from adaptive_rfpt.scenarios import builder

    monkeypatch.chdir(tmp_path)

    def broken(*args, **kwargs):
        raise ValueError("a bug in the library")

    monkeypatch.setattr(builder, "make_parameter_space", broken)
    assert main(["run", "--duration", "0.01", *QUICK]) == 2  # a ValueError there is input's
    capsys.readouterr()
    monkeypatch.setattr(builder, "make_parameter_space",
                        lambda *a, **k: (_ for _ in ()).throw(RuntimeError("boom")))
    assert main(["run", "--duration", "0.01", *QUICK]) == 1
    err = capsys.readouterr().err
    assert err == ("adaptive-rfpt: error: internal error: RuntimeError: boom (rerun with "
                   "--debug for the traceback)\n")
    assert main(["--debug", "run", "--duration", "0.01", *QUICK]) == 1
    err = capsys.readouterr().err
    assert "Traceback (most recent call last)" in err and "RuntimeError: boom" in err
    assert main(["run", "--duration", "0.01", "--debug", *QUICK]) == 1
    assert "Traceback" in capsys.readouterr().err


# -- outputs: one set per folder --------------------------------------------------------


def test_a_second_run_into_a_busy_folder_is_refused(tmp_path, monkeypatch, capsys):
    from adaptive_rfpt.atomic import folder_lock

    monkeypatch.chdir(tmp_path)
    code = subprocess.Popen([sys.executable, "-c",
                             "import sys, time\nfrom adaptive_rfpt.atomic import folder_lock\n"
                             "with folder_lock(sys.argv[1]):\n    print('locked', flush=True)\n"
                             "    time.sleep(30)\n", str(tmp_path / "o")],
                            stdout=subprocess.PIPE, text=True)
    try:
        assert code.stdout.readline().strip() == "locked"
        assert main(["run", "--duration", "0.01", "--out", "o", *QUICK]) == 2
        assert "another adaptive-rfpt run is writing into o" in capsys.readouterr().err
    finally:
        code.kill()
        code.wait()
    with folder_lock(tmp_path / "free"):  # our own lock is not held across processes
        pass
    assert main(["run", "--duration", "0.01", "--out", "o", *QUICK]) == 0


def test_a_re_run_replaces_the_earlier_set_as_a_whole(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "diverge.toml").write_text("duration = 0.5\n[gains]\nK_c = 1e7\n")
    assert main(["run", "diverge.toml", "--out", "o", *QUICK]) == 1
    assert sorted(p.name for p in (tmp_path / "o").iterdir()) == ["result.partial.npz"]
    capsys.readouterr()
    assert main(["run", "--duration", "0.05", "--no-replay", "--out", "o", "-q"]) == 0
    err = capsys.readouterr().err
    assert "removed o/result.partial.npz, the partial result of an earlier run" in err
    names = sorted(p.name for p in (tmp_path / "o").iterdir())
    assert "result.partial.npz" not in names and "tracking_error.png" in names
    first = SimulationResult.load(tmp_path / "o" / "result.npz")
    assert main(["run", "--duration", "0.03", "--out", "o", *QUICK]) == 0
    err = capsys.readouterr().err
    assert "replaced the earlier run's outputs in o: removed acceleration.png" in err
    assert sorted(p.name for p in (tmp_path / "o").iterdir()) == ["result.npz", "summary.json"]
    assert len(SimulationResult.load(tmp_path / "o" / "result.npz").t) != len(first.t)


def test_ctrl_c_while_writing_keeps_the_finished_result_as_one_set(tmp_path, monkeypatch,
                                                                    capsys):
    """The simulation had finished: its result and summary replace the earlier set
    as a whole (no file of the earlier run is left next to them), and the message
    names what is missing."""
    from adaptive_rfpt.cli import run as cli_run

    monkeypatch.chdir(tmp_path)
    assert main(["run", "--duration", "0.02", "--out", "o", "--no-figures", "-q"]) == 0
    assert (tmp_path / "o" / "replay.html").is_file()

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(cli_run, "_write_replay", interrupted)
    capsys.readouterr()
    assert main(["run", "--duration", "0.03", "--no-figures", "--out", "o", "-q"]) == 130
    err = capsys.readouterr().err
    assert "not written: replay.html" in err
    assert sorted(p.name for p in (tmp_path / "o").iterdir()) == ["result.npz", "summary.json"]
    assert len(SimulationResult.load(tmp_path / "o" / "result.npz").t) == 300  # the new run
    summary = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert summary["missing"] == {"replay.html": "interrupted by Ctrl-C"}


def test_plot_leaves_no_half_set_of_figures(tmp_path, monkeypatch, capsys):
    from matplotlib.figure import Figure

    monkeypatch.chdir(tmp_path)
    get_scenario("paper-nominal").run(duration=0.01).save(tmp_path / "r.npz")
    real, calls = Figure.savefig, []

    def third_fails(self, path, **kwargs):
        calls.append(path)
        if len(calls) == 3:
            raise OSError(28, "No space left on device")
        return real(self, path, **kwargs)

    monkeypatch.setattr(Figure, "savefig", third_fails)
    assert main(["plot", "r.npz", "--out", "figs"]) == 1  # a full disk is not bad input
    assert "none was written" in capsys.readouterr().err
    assert list((tmp_path / "figs").iterdir()) == []


def test_scenario_files_and_replays_follow_the_umask(tmp_path, monkeypatch):
    import stat

    from adaptive_rfpt.scenarios import save_scenario

    monkeypatch.chdir(tmp_path)
    old = os.umask(0o027)
    try:
        save_scenario(get_scenario("paper-nominal"), tmp_path / "s.toml")
        assert main(["run", "--duration", "0.01", "--no-figures", "--out", "o", "-q"]) == 0
        for path in (tmp_path / "s.toml", *(tmp_path / "o").iterdir()):
            assert stat.S_IMODE(path.stat().st_mode) == 0o640, path
    finally:
        os.umask(old)


# -- progress lines fit the terminal ----------------------------------------------------


def test_progress_lines_fit_the_terminal():
    from adaptive_rfpt.cli import ProgressBar
    from adaptive_rfpt.simulation import Progress
    from adaptive_rfpt.sweeps.sweep_progress import SweepProgress

    class Terminal(io.StringIO):
        def isatty(self):
            return True

    for columns in (40, 60, 80, 200):
        stream = io.StringIO()
        bar = ProgressBar(stream, columns=columns)
        bar(Progress(t=12.5, duration=200.0, cycles=1, wall_time=3.0, max_abs_error=1.5e-5))
        line = stream.getvalue().lstrip("\r")
        assert 10 <= len(line) <= columns - 1 and "6%" in line, (columns, line)
        assert ("max|e|" in line) == (columns >= 60), (columns, line)  # dropped when narrow
        tty = Terminal()
        progress = SweepProgress(1000, 10, 990, stream=tty, label="a-long-sweep-name",
                                 columns=columns)
        progress.update("completed")
        assert all(len(part) <= columns - 1 for part in tty.getvalue().split("\r"))


# -- signals ----------------------------------------------------------------------------


def _script() -> Path | None:
    candidate = Path(sys.executable).parent / "adaptive-rfpt"
    return candidate if candidate.exists() else None


posix_script = pytest.mark.skipif(_script() is None or os.name != "posix",
                                  reason="needs the installed script and POSIX signals")


@posix_script
@pytest.mark.parametrize("name", ["SIGTERM", "SIGHUP"])
def test_sigterm_and_sighup_save_the_partial_result(name, tmp_path):
    signum = getattr(signal, name)
    out = tmp_path / "run"
    process = subprocess.Popen([str(_script()), "run", "--duration", "20", "--no-replay",
                                "--no-figures", "--out", str(out)],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert "paper-nominal-rfpt" in process.stdout.readline()  # the simulation starts
        time.sleep(1.0)
        process.send_signal(signum)
        _, err = process.communicate(timeout=60)
    finally:
        if process.poll() is None:
            process.kill()
    assert process.returncode == 128 + signum, err
    assert "interrupted at t = " in err and "Traceback" not in err
    result = SimulationResult.load(out / "result.partial.npz")
    assert result.status == "interrupted" and 0 < len(result.t) < 200_000


@posix_script
def test_ctrl_c_during_start_up_prints_no_traceback():
    """SIGINT at several moments of the start-up (imports): never a traceback. The
    interpreter's own start-up (``site``, before any code of ours runs) is timed
    first and the signals come after it; on a loaded machine it can still outlast
    that, and such a sample (Python's "init_import_site" error) says nothing of
    our code: most samples must reach it."""
    start = time.perf_counter()
    subprocess.run([sys.executable, "-c", "import adaptive_rfpt.cli.entry"], check=True)
    floor = time.perf_counter() - start  # the interpreter, site and our entry module
    reached = 0
    for delay in (0.02, 0.05, 0.1, 0.15, 0.25, 0.45):
        process = subprocess.Popen([str(_script()), "robots"], stdout=subprocess.PIPE,
                                   stderr=subprocess.PIPE, text=True)
        time.sleep(floor + delay)
        process.send_signal(signal.SIGINT)
        _, err = process.communicate(timeout=60)
        if "init_import_site" in err:
            continue  # the interpreter had not started our code yet
        reached += 1
        assert "Traceback" not in err, (delay, err)
        assert process.returncode in (0, 130, -signal.SIGINT), (delay, process.returncode)
    assert reached >= 4, reached


def test_the_entry_point_guards_its_imports(monkeypatch, capsys):
    """Deterministically: Ctrl-C while the command line's modules are imported."""
    import builtins

    from adaptive_rfpt.cli import entry

    real = builtins.__import__

    def interrupting(name, *args, **kwargs):
        if name == "app" or name.endswith("cli.app"):
            raise KeyboardInterrupt
        return real(name, *args, **kwargs)

    monkeypatch.delitem(sys.modules, "adaptive_rfpt.cli.app", raising=False)
    monkeypatch.setattr(builtins, "__import__", interrupting)
    assert entry.main() == 130
    assert capsys.readouterr().err == "adaptive-rfpt: interrupted\n"


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc")
@pytest.mark.parametrize("name", ["SIGKILL", "SIGTERM"])
def test_a_killed_sweep_leaves_no_worker_behind(name, tmp_path, child_pids):
    sweep = tmp_path / "s.toml"
    sweep.write_text('[sweep]\nbase = "paper-nominal-rfpt"\ntransient = 0.1\n'
                     '[sweep.set]\nduration = 3.0\n'
                     '[sweep.grid]\n"gains.Lambda" = [4.0, 6.0, 8.0, 10.0]\n')
    process = subprocess.Popen([sys.executable, "-m", "adaptive_rfpt", "sweep", str(sweep),
                                "--out", str(tmp_path / "out"), "--workers", "2",
                                "--no-figure"], stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 60
    children: set[int] = set()
    while time.monotonic() < deadline and len(children) < 2:
        children |= child_pids(process.pid)
        time.sleep(0.1)
    assert len(children) >= 2, "the workers did not start"
    time.sleep(1.0)
    process.send_signal(getattr(signal, name))
    process.communicate(timeout=30)
    if name == "SIGTERM":
        assert process.returncode == 128 + signal.SIGTERM
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline and any(_alive(pid) for pid in children):
        time.sleep(0.2)
    assert not [pid for pid in children if _alive(pid)], "orphan workers left running"


@pytest.mark.slow
@posix_script
def test_sigterm_stops_paper_keeping_the_runs_that_finished(tmp_path):
    """``adaptive-rfpt paper`` runs its runs as sweep points: SIGTERM after the first
    one finished stops it with 143, the finished run kept, no figure written."""
    out = tmp_path / "paper"
    process = subprocess.Popen([str(_script()), "paper", "--out", str(out), "--duration", "6",
                                "--long-duration", "0", "--jobs", "1", "--no-results"],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert process.stdout.readline().startswith("running paper-nominal")
        first = process.stdout.readline()  # the first run finished
        assert first.strip().startswith("paper-nominal: completed"), first
        process.send_signal(signal.SIGTERM)
        _, err = process.communicate(timeout=60)
    finally:
        if process.poll() is None:
            process.kill()
    assert process.returncode == 128 + signal.SIGTERM, err
    assert "Traceback" not in err and "interrupted; no figures were written" in err
    kept = out / "results" / "paper-nominal.npz"
    assert str(kept) in err
    result = SimulationResult.load(kept)
    assert result.status == "completed" and 6.0 - 1e-3 < result.t[-1] <= 6.0
    assert sorted(p.name for p in (out / "results").iterdir()) == ["paper-nominal.npz"]
    assert not list(out.glob("*.png")) and not (out / "report.md").exists()


# -- a one-joint robot is a robot --------------------------------------------------------

@pytest.mark.parametrize("space", ["base", "full"])
def test_a_one_joint_robot_runs_from_the_command_line(space, tmp_path, monkeypatch,
                                                     pendulum_urdf):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "one.urdf").write_text(pendulum_urdf)
    (tmp_path / "locked.toml").write_text(
        'duration = 0.05\nparameter_space = "base"\n[robot]\nname = "cart_beam_hamper"\n'
        'lock_joints = ["beam", "hamper"]\n[trajectory]\ntype = "excitation"\n')
    assert main(["run", "--robot", "one.urdf", "--space", space, "--duration", "0.05",
                 "--out", "one", *QUICK]) == 0
    assert main(["run", "locked.toml", "--space", space, "--out", "locked", *QUICK]) == 0
    for folder in ("one", "locked"):
        summary = json.loads((tmp_path / folder / "summary.json").read_text())
        assert summary["status"] == "completed" and len(summary["joint_names"]) == 1
