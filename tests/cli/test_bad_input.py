"""Bad input to ``adaptive-rfpt``: every case exits with 2 and a message that names
the problem. Each case is ``argv`` (with ``{tmp}`` for the test's folder)
plus optional files to create first, and a fragment the error message must hold.

Files: ``s.toml`` holds the case's TOML snippet (``"toml"``); ``empty.urdf``,
``garbage.urdf``, ``empty.npz``, ``garbage.npz``, ``other.npz`` (an .npz that is
not a result), ``plain.npz`` (a result without a scenario), ``a_file`` (a plain
file) and ``bad-utf8.toml`` always exist; ``ur5.npz`` is a short ur5 result.
"""

from __future__ import annotations

import numpy as np
import pytest

from adaptive_rfpt.cli import main
from adaptive_rfpt.scenarios import get_scenario
from adaptive_rfpt.simulation import simulate

#: Options that keep a case that should fail from ever running long.
QUICK = ["--no-figures", "--no-replay", "-q"]

CASES = {
    # -- command line options --
    "unknown scenario": (["run", "paper-nominl"], None, "did you mean 'paper-nominal'"),
    "unknown option": (["run", "--frobnicate"], None, "unrecognized arguments: --frobnicate"),
    "unknown controller": (["run", "--controller", "pid"], None, "invalid choice: 'pid'"),
    "duration not a number": (["run", "--duration", "abc"], None,
                              "--duration: expected a number, got 'abc'"),
    "duration nan": (["run", "--duration", "nan"], None, "must be a positive finite number"),
    "duration infinite": (["run", "--duration", "1e400"], None,
                          "must be a positive finite number"),
    "dt zero": (["run", "--dt", "0"], None, "--dt: must be a positive finite number"),
    "dt negative": (["run", "--dt", "-1e-4"], None, "--dt: must be a positive finite number"),
    "dt infinite": (["run", "--dt", "inf"], None, "--dt: must be a positive finite number"),
    "dt longer than duration": (["run", "--dt", "0.5", "--duration", "0.1"], None,
                                "dt: 0.5 s is longer than the duration 0.1 s"),
    "log every fractional": (["run", "--log-every", "1.5"], None,
                             "--log-every: expected a whole number"),
    "model error nan": (["run", "--model-error", "nan"], None, "--model-error"),
    "friction unknown joint": (["run", "paper-lugre", "--friction", "lugre:wheel",
                                "--duration", "0.01"], None, "unknown joint 'wheel'"),
    "friction infinite value": (["run", "--friction", "lugre:cart:Fc=inf"], None,
                                "Fc = inf in 'lugre:cart:Fc=inf' must be finite"),
    "friction index out of range": (["run", "paper-lugre", "--friction", "lugre:7",
                                     "--duration", "0.01"], None, "joint index 7 is out of range"),
    "robot unknown": (["run", "--robot", "no_such_robot"], None,
                      "unknown robot 'no_such_robot'"),
    "robot urdf missing": (["run", "--robot", "{tmp}/nothere.urdf"], None,
                           "URDF file not found"),
    "robot urdf empty": (["run", "--robot", "{tmp}/empty.urdf"], None, "is empty"),
    "robot urdf corrupt": (["run", "--robot", "{tmp}/garbage.urdf"], None, "malformed URDF"),
    "robot floating base": (["run", "--robot", "solo12"], None, "floating base"),
    "output folder not creatable": (["run", "--duration", "0.01", "--out", "/proc/x"], None,
                                    "cannot create the output folder /proc/x"),
    "output folder under a file": (["run", "--duration", "0.01", "--out", "{tmp}/a_file/run"],
                                   None, "is a file, not a folder"),
    "from-result and scenario": (["run", "paper-nominal", "--from-result", "{tmp}/ur5.npz"],
                                 None, "not both"),
    "from-result missing": (["run", "--from-result", "{tmp}/missing.npz"], None,
                            "result file not found"),
    "from-result not a result": (["run", "--from-result", "{tmp}/other.npz"], None,
                                 "is not an adaptive_rfpt result"),
    "from-result without scenario": (["run", "--from-result", "{tmp}/plain.npz"], None,
                                     "stores no scenario in its metadata"),
    "plot empty npz": (["plot", "{tmp}/empty.npz"], None, "cannot read result file"),
    "replay corrupt npz": (["replay", "{tmp}/garbage.npz"], None, "cannot read result file"),
    "plot npz not a result": (["plot", "{tmp}/other.npz"], None,
                              "is not an adaptive_rfpt result: it lacks"),
    "replay on the wrong robot": (["replay", "{tmp}/ur5.npz", "--robot", "cart_beam_hamper"],
                                  None, "does not match"),
    "replay fps zero": (["replay", "{tmp}/ur5.npz", "--fps", "0"], None, "--fps"),
    "paper jobs zero": (["paper", "--jobs", "0"], None, "--jobs: must be >= 1"),
    "scenario file not utf-8": (["run", "{tmp}/bad-utf8.toml"], None,
                                "cannot read scenario file"),
    "friction columns auto": (["run", "--friction-columns", "auto"], None,
                              "'auto' is for --armature only"),
    # -- scenario keys (s.toml) --
    "joint columns without brackets": (
        ["run", "{tmp}/s.toml"], 'parameter_space = { kind = "paper", viscous = "cart" }\n',
        "parameter_space.viscous: is 'cart': give 'all', 'none' or an array of joint names "
        "or model indices, e.g. viscous = ['cart']"),
    "toml syntax": (["run", "{tmp}/s.toml"], "duration = \n", "invalid TOML"),
    "toml unknown key": (["run", "{tmp}/s.toml"], "durtion = 1.0\n",
                         "durtion: unknown key (did you mean 'duration'?)"),
    "toml wrong type": (["run", "{tmp}/s.toml"], 'duration = "long"\n',
                        "duration: must be a number [s], got the string 'long'"),
    "toml nan": (["run", "{tmp}/s.toml"], "duration = nan\n", "duration: must be finite"),
    "toml infinite dt": (["run", "{tmp}/s.toml"], "dt = inf\n", "dt: must be finite"),
    "toml zero dt": (["run", "{tmp}/s.toml"], "dt = 0.0\n", "dt: must be > 0 [s]"),
    "toml dt longer than duration": (["run", "{tmp}/s.toml"], "duration = 0.1\ndt = 0.5\n",
                                     "dt: 0.5 s is longer than the duration 0.1 s"),
    "toml log_every zero": (["run", "{tmp}/s.toml"], "log_every = 0\n",
                            "log_every: must be >= 1"),
    "toml unknown robot": (["run", "{tmp}/s.toml"], '[robot]\nname = "ur6"\n',
                           "robot.name: is 'ur6' (did you mean 'ur5'?)"),
    "toml negative gain": (["run", "{tmp}/s.toml"], "[gains]\nK_D = -5.0\n",
                           "gains.K_D: must be > 0"),
    "toml theta wrong length": (["run", "{tmp}/s.toml"],
                                "duration = 0.05\n[model]\ntheta = [1.0, 2.0]\n",
                                "model.theta: has 2 values, the 'paper' space needs 5"),
    "toml saturation wrong type": (["run", "{tmp}/s.toml"], 'saturation = "yes"\n',
                                   "saturation: is 'yes': choose one of true, false, \"auto\""),
    "toml unknown event": (["run", "{tmp}/s.toml"],
                           '[[events]]\ntype = "explosion"\ntime = 1.0\nmass = 1.0\n',
                           "events[0].type: is 'explosion'"),
    "toml event after the end": (["run", "{tmp}/s.toml"],
                                 'duration = 1.0\n[[events]]\ntype = "payload"\ntime = 2.0\n'
                                 'mass = 1.0\n', "would never happen"),
    "toml event zero mass": (["run", "{tmp}/s.toml"],
                             '[[events]]\ntype = "payload"\ntime = 1.0\nmass = 0.0\n',
                             "events[0].mass: must not be 0"),
    "toml event non-physical": (["run", "{tmp}/s.toml"],
                                'duration = 0.05\n[[events]]\ntype = "payload"\ntime = 0.01\n'
                                'mass = -100.0\n', "non-physical link"),
    "toml rfpt fallback unknown": (["run", "{tmp}/s.toml"], '[rfpt_monitor]\nfallback = "panic"\n',
                                   "rfpt_monitor.fallback: is 'panic'"),
    "toml sensor fault type": (["run", "{tmp}/s.toml"],
                               '[sensor]\n[[sensor.faults]]\ntype = "glitch"\nstart = 0.1\n',
                               "sensor.faults[0].type: is 'glitch'"),
    "toml sensor fault joint": (["run", "{tmp}/s.toml"],
                                'duration = 0.05\n[sensor]\n[[sensor.faults]]\ntype = "nan"\n'
                                'start = 0.01\njoints = ["wheel"]\n', "unknown joint 'wheel'"),
    "toml initial state wrong length": (["run", "{tmp}/s.toml"],
                                        "duration = 0.05\n[initial_state]\nq = [0.0, 0.0]\n",
                                        "initial_state.q: has 2 values but the robot has 3 "
                                        "joints (model order: cart, beam, hamper)"),
    "toml initial state not finite": (["run", "{tmp}/s.toml"],
                                      "[initial_state]\nq = [0.0, nan, 0.0]\n",
                                      "initial_state.q[1]: must be finite"),
    "toml initial state unknown joint": (["run", "{tmp}/s.toml"],
                                         "duration = 0.05\n[initial_state]\n"
                                         "q = { cart = 0.1, wheel = 1.0 }\n",
                                         "initial_state.q: names the joint 'wheel'"),
    "toml initial state unknown word": (["run", "{tmp}/s.toml"], 'initial_state = "rest"\n',
                                        "initial_state: must be \"reference\""),
    "toml initial state unknown key": (["run", "{tmp}/s.toml"],
                                       "[initial_state]\nq = [0.0, 0.0, 0.0]\nddq = [0.0]\n",
                                       "initial_state.ddq: unknown key"),
    "toml initial state without q": (["run", "{tmp}/s.toml"],
                                     "[initial_state]\ndq = [0.0, 0.0, 0.0]\n",
                                     "initial_state.q: is missing"),
    "toml disturbance joint out of range": (["run", "{tmp}/s.toml"],
                                            'duration = 0.05\n[[disturbances]]\n'
                                            'type = "lugre"\njoints = [7]\n',
                                            "joint index 7 is out of range"),
    # -- the other commands that read a file or a value --
    "scenarios: unknown name": (["scenarios", "--show", "nope"], None,
                                "unknown scenario 'nope': give a .toml file or one of"),
    "sweep: file not found": (["sweep", "{tmp}/no-sweep.toml", "--out", "sw"], None,
                              "sweep file not found"),
    "identify: log not found": (["identify", "{tmp}/no-log.csv", "--robot", "ur5", "--out",
                                 "id"], None, "log not found"),
    "excite: unknown robot": (["excite", "--robot", "nosuchbot", "--out", "e.toml"], None,
                              "unknown robot 'nosuchbot': give a URDF path or one of"),
    "realtime: rate zero": (["realtime", "--rate", "0"], None,
                            "argument --rate: must be a positive finite number"),
    "robots: unknown option": (["robots", "--frob"], None, "unrecognized arguments: --frob"),
}


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("bad_input")
    (tmp / "empty.urdf").write_text("")
    (tmp / "garbage.urdf").write_text("<robot name='x'><link name='a'><joint></robot")
    (tmp / "empty.npz").write_bytes(b"")
    (tmp / "garbage.npz").write_bytes(b"PK\x03\x04 this is not a zip archive")
    np.savez(tmp / "other.npz", x=np.zeros(3))
    (tmp / "a_file").write_text("not a folder")
    (tmp / "bad-utf8.toml").write_bytes(b"name = \"\xff\xfe\"\n")
    built = get_scenario("paper-nominal").replace(duration=0.01).build()
    simulate(built.plant, built.controller, built.trajectory, duration=0.01).save(
        tmp / "plain.npz")
    get_scenario("ur5").run(duration=0.002).save(tmp / "ur5.npz")
    return tmp


def test_the_table_covers_every_command_that_reads_input():
    """Cases for every command of the command line, none repeated."""
    from adaptive_rfpt.cli.app import COMMANDS

    commands = {module.__name__.rsplit(".", 1)[1] for module in COMMANDS}
    assert {argv[0] for argv, _, _ in CASES.values()} == commands
    inputs = [(tuple(argv), toml) for argv, toml, _ in CASES.values()]
    assert len(set(inputs)) == len(inputs)


@pytest.mark.parametrize("case", list(CASES))
def test_bad_input_exits_2_with_a_clear_message(case, files, tmp_path, monkeypatch,
                                                refuses_input):
    monkeypatch.chdir(tmp_path)
    argv, toml, fragment = CASES[case]
    if toml is not None:
        (files / "s.toml").write_text(toml)
    argv = [a.replace("{tmp}", str(files)) for a in argv]
    if argv[0] == "run":
        argv += QUICK
    refuses_input(argv, fragment)
    assert not list(tmp_path.rglob("result.npz")), "a bad input must not produce a result"


def test_trajectory_outside_the_joint_limits_warns_but_runs(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "far.toml").write_text(
        'duration = 0.05\n[trajectory]\ntype = "sines"\n'
        "amplitudes = [[6.0], [0.3], [0.2]]\nfrequencies = [[40.0], [1.0], [1.0]]\n")
    assert main(["run", "far.toml", "--out", "o", *QUICK]) == 0
    err = capsys.readouterr().err
    assert "adaptive-rfpt: warning: the trajectory leaves the limits of joint 'cart'" in err
    assert (tmp_path / "o" / "result.npz").is_file()


def test_initial_state_outside_the_joint_limits_warns_but_runs(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "far.toml").write_text("duration = 0.02\n[initial_state]\nq = [7.0, 0.0, 0.0]\n")
    assert main(["run", "far.toml", "--out", "o", *QUICK]) == 0
    err = capsys.readouterr().err
    assert "warning: initial_state.q puts joint 'cart' at 7, outside its limits [-5, 5]" in err
    assert (tmp_path / "o" / "result.npz").is_file()


def test_trajectory_limit_warning_from_python():
    from adaptive_rfpt.trajectory_limits import TrajectoryLimitWarning

    far = get_scenario("paper-nominal").replace(
        duration=1.0,
        trajectory={"type": "sines", "amplitudes": [[6.0], [0.3], [0.2]],
                    "frequencies": [[2.0], [1.0], [1.0]]})
    with pytest.warns(TrajectoryLimitWarning, match="qN reaches"):
        far.build()
