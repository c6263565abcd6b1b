"""The command line, through its real entry point ``main(argv)`` (and the
installed ``adaptive-rfpt`` script for a few cases)."""

from __future__ import annotations

import io
import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from matplotlib.image import imread

from adaptive_rfpt import __version__
from adaptive_rfpt.cli import ProgressBar, main, parse_friction
from adaptive_rfpt.cli import run as cli_run
from adaptive_rfpt.cli import run_progress as cli_progress
from adaptive_rfpt.plotting import COLUMN_WIDTH, DPI, PAIR_HEIGHT, SINGLE_HEIGHT
from adaptive_rfpt.robots import bundled_urdf_path
from adaptive_rfpt.scenarios import ARM_GAINS, BUILTIN_SCENARIOS, DEFAULT_SAFEGUARD, get_scenario
from adaptive_rfpt.simulation import ARRAYS, Progress, SimulationResult

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

SINGLE_PX = (round(SINGLE_HEIGHT * DPI), round(COLUMN_WIDTH * DPI))
PAIR_PX = (round(PAIR_HEIGHT * DPI), round(COLUMN_WIDTH * DPI))
FIGURES = ("tracking_error", "parameters", "phase", "tracking", "acceleration")
COMMANDS = ("run", "paper", "plot", "robots", "scenarios", "replay")


def _script() -> Path | None:
    candidate = Path(sys.executable).parent / "adaptive-rfpt"
    if candidate.exists():
        return candidate
    found = shutil.which("adaptive-rfpt")
    return Path(found) if found else None


def _visualization_available() -> bool:
    try:
        from adaptive_rfpt.visualization import write_replay_html  # noqa: F401
    except ImportError:
        return False
    return True


@pytest.fixture
def in_tmp(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    return tmp_path


@pytest.fixture(scope="module")
def saved_result(tmp_path_factory):
    """A short saved result (0.2 s of paper-lugre-rfpt)."""
    path = tmp_path_factory.mktemp("saved") / "result.npz"
    get_scenario("paper-lugre-rfpt").run(duration=0.2).save(path)
    return path


def _png(path: Path, shape):
    image = imread(path)
    assert image.shape[:2] == shape, path
    assert image[..., :3].std() > 0.05, path


# -- basics ------------------------------------------------------------------------


def test_version(capsys):
    assert main(["--version"]) == 0
    assert capsys.readouterr().out.strip() == f"adaptive-rfpt {__version__}"


@pytest.mark.parametrize("command", [None, *COMMANDS])
def test_help_everywhere_with_an_example(command, capsys):
    argv = ["--help"] if command is None else [command, "--help"]
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert "example" in out and "adaptive-rfpt" in out


def test_friction_help_documents_the_syntax(capsys):
    main(["run", "--help"])
    out = capsys.readouterr().out
    for fragment in ("lugre:cart", "viscous:beam:2.5", "none", "--model-error", "--space"):
        assert fragment in out


def test_no_command_is_usage_error(capsys):
    assert main([]) == 2
    assert "COMMAND" in capsys.readouterr().err


# -- run ---------------------------------------------------------------------------


def test_run_default_writes_result_summary_figures_and_replay(in_tmp, capsys):
    assert main(["run", "--duration", "0.3"]) == 0
    out_dir = in_tmp / "runs" / "paper-nominal-rfpt"
    result = SimulationResult.load(out_dir / "result.npz")
    assert result.metadata["scenario"]["name"] == "paper-nominal-rfpt"
    assert result.metadata["scenario"]["controller"] == "modified-slotine-li-rfpt"
    assert len(result.t) == 3000
    summary = json.loads((out_dir / "summary.json").read_text())
    assert summary["status"] == "completed"
    assert summary["scenario"]["duration"] == 0.3
    assert summary["transient"] == pytest.approx(0.03)
    assert {"max_abs_error", "rms_error", "parameter_error_final", "wall_time",
            "real_time_factor"} <= set(summary)
    for stem in FIGURES:
        _png(out_dir / f"{stem}.png", PAIR_PX if stem == "acceleration" else SINGLE_PX)
    if _visualization_available():
        assert "<html" in (out_dir / "replay.html").read_text()[:2000].lower()
    out = capsys.readouterr().out
    # the summary table: paper order, max and RMS error, parameter error, timing
    assert out.index("q1 beam [rad]") < out.index("q2 hamper [rad]") < out.index("q3 cart [m]")
    assert "max |e|" in out and "RMS e" in out and "real-time factor" in out
    assert "parameter error" in out and "t >= 0.03 s" in out
    assert str(Path("runs") / "paper-nominal-rfpt") in out


def test_run_options_reach_the_scenario(in_tmp, capsys):
    argv = ["run", "paper-lugre", "--controller", "modified-slotine-li-rfpt", "--duration",
            "0.2", "--dt", "2e-4", "--integrator", "rk4", "--friction", "lugre:cart:Fc=12",
            "--friction", "viscous:1,hamper:0.5", "--model-error", "1.5", "--log-every", "5",
            "--out", "o", "--no-figures", "--no-replay", "--quiet"]
    assert main(argv) == 0
    assert capsys.readouterr().out == ""
    s = json.loads((in_tmp / "o" / "summary.json").read_text())["scenario"]
    assert s["controller"] == "modified-slotine-li-rfpt"
    assert (s["dt"], s["integrator"], s["log_every"]) == (2e-4, "rk4", 5)
    assert s["model"] == {"mass_scale": 1.5}
    assert s["disturbances"] == [
        {"type": "lugre", "joints": ["cart"], "Fc": 12.0},
        {"type": "viscous-coulomb", "joints": [1, "hamper"], "viscous": 0.5},
    ]
    result = SimulationResult.load(in_tmp / "o" / "result.npz")
    assert len(result.t) == 200
    assert result.metadata["integrator"] == "rk4"
    assert sorted(p.name for p in (in_tmp / "o").iterdir()) == ["result.npz", "summary.json"]


def test_run_friction_none_removes_disturbances(in_tmp):
    assert main(["run", "paper-lugre", "--friction", "none", "--duration", "0.05", "--out", "o",
                 "--no-figures", "--no-replay", "-q"]) == 0
    assert json.loads((in_tmp / "o" / "summary.json").read_text())["scenario"][
        "disturbances"] == []


def test_run_another_robot(in_tmp, capsys):
    assert main(["run", "--robot", "double_pendulum", "--model-error", "1.3", "--duration",
                 "0.2", "--no-figures", "--no-replay"]) == 0
    out = capsys.readouterr().out
    assert "note: robot double_pendulum" in out and "joint1" in out
    out_dir = in_tmp / "runs" / "double_pendulum-modified-slotine-li-rfpt"
    s = json.loads((out_dir / "summary.json").read_text())["scenario"]
    assert s["robot"] == {"name": "double_pendulum"}
    assert s["parameter_space"] == "base" and s["trajectory"] == {"type": "excitation"}
    assert s["model"] == {"mass_scale": 1.3} and s["disturbances"] == []
    assert s["gains"] == ARM_GAINS and s["safeguard"] == DEFAULT_SAFEGUARD
    result = SimulationResult.load(out_dir / "result.npz")
    assert result.n == 2 and result.status == "completed"


def test_run_robot_from_urdf_path_and_space(in_tmp):
    shutil.copy(bundled_urdf_path("cart_beam_hamper"), in_tmp / "my_plant.urdf")
    assert main(["run", "--robot", "my_plant.urdf", "--space", "full", "--duration", "0.05",
                 "--out", "o", "--no-figures", "--no-replay", "-q"]) == 0
    s = json.loads((in_tmp / "o" / "summary.json").read_text())["scenario"]
    assert s["robot"]["name"] == str((in_tmp / "my_plant.urdf").resolve())
    assert s["parameter_space"] == "full"


def test_run_joint_column_options(in_tmp, capsys):
    """--friction-columns and --armature are shorthands for parameter_space paths
    (docs/method.md §15); --space then changes the kind and keeps them."""
    assert main(["run", "paper-lugre", "--friction-columns", "cart", "--armature", "none",
                 "--space", "paper", "--duration", "0.05", "--out", "o", "--no-figures",
                 "--no-replay"]) == 0
    assert "7 parameters with joint columns: 1 viscous, 1 coulomb" in capsys.readouterr().out
    s = json.loads((in_tmp / "o" / "summary.json").read_text())["scenario"]
    assert s["parameter_space"] == {"kind": "paper", "armature": "none", "viscous": ["cart"],
                                    "coulomb": ["cart"]}
    result = SimulationResult.load(in_tmp / "o" / "result.npz")
    assert result.parameter_names[5:] == ["cart.F_v", "cart.F_c"]
    np.testing.assert_allclose(result.theta_true[5:], [0.4, 10.0], rtol=1e-12)
    np.testing.assert_array_equal(result.theta_hat[0, 5:], 0.0)
    assert main(["run", "paper-lugre", "--friction-columns", "0,wheel", "--duration", "0.05",
                 "--out", "o", "-q"]) == 2
    assert "unknown joint 'wheel'" in capsys.readouterr().err


def test_a_run_that_loses_tracking_exits_3(in_tmp, capsys):
    """It completes and writes everything, but its status and exit code say that it
    ended farther from the motion than the motion is large (docs/method.md §15)."""
    from adaptive_rfpt.cli import EXIT_LOST_TRACKING

    assert main(["run", "paper-nominal", "--controller", "computed-torque", "--model-error",
                 "0.05", "--duration", "2", "--log-every", "10", "--out", "o", "--no-figures",
                 "--no-replay"]) == EXIT_LOST_TRACKING == 3
    captured = capsys.readouterr()
    assert "paper-nominal: lost-tracking" in captured.out
    assert "warning: paper-nominal lost tracking: over the last 10% of the run" in captured.err
    summary = json.loads((in_tmp / "o" / "summary.json").read_text())
    assert summary["status"] == "lost-tracking" and "beam" in summary["message"]
    assert SimulationResult.load(in_tmp / "o" / "result.npz").status == "lost-tracking"


def test_run_in_the_log_cholesky_space_with_the_natural_law(in_tmp, capsys):
    """docs/method.md §16 from the command line; the natural law in a space without
    links is a bad input (exit 2) that names the space to use."""
    assert main(["run", "ur5", "--space", "log-cholesky", "--controller", "natural-slotine-li",
                 "--duration", "0.05", "--out", "o", "--no-figures", "--no-replay", "-q"]) == 0
    s = json.loads((in_tmp / "o" / "summary.json").read_text())["scenario"]
    assert s["parameter_space"] == "log-cholesky" and s["controller"] == "natural-slotine-li"
    result = SimulationResult.load(in_tmp / "o" / "result.npz")
    assert result.metadata["physical_consistency"]["links_consistent"] is True
    assert main(["run", "ur5", "--controller", "natural-slotine-li", "--duration", "0.05",
                 "--out", "p", "--no-figures", "--no-replay", "-q"]) == 2
    assert "parameter_space = 'log-cholesky'" in capsys.readouterr().err


def test_progress_bar_draws_one_line():
    stream = io.StringIO()
    bar = ProgressBar(stream, width=10)
    bar(Progress(t=1.0, duration=4.0, cycles=10_000, wall_time=2.0, max_abs_error=1.5e-5))
    bar(Progress(t=4.0, duration=4.0, cycles=40_000, wall_time=4.0, max_abs_error=2e-6))
    bar.close()
    text = stream.getvalue()
    assert text.count("\r") == 2 and text.endswith("\n") and text.count("\n") == 1
    assert "[###.......]  25%" in text and "t = 1.00 / 4 s" in text
    assert "real-time x0.50" in text and "max|e| = 1.50e-05" in text
    assert "[##########] 100%" in text


def test_progress_only_on_a_terminal(monkeypatch):
    class Args:
        no_progress = False
        quiet = False

    class Tty(io.StringIO):
        def isatty(self):
            return True

    monkeypatch.setattr(sys, "stderr", io.StringIO())
    assert not cli_progress.progress_wanted(Args())
    monkeypatch.setattr(sys, "stderr", Tty())
    assert cli_progress.progress_wanted(Args())
    Args.no_progress = True
    assert not cli_progress.progress_wanted(Args())


@pytest.mark.parametrize("text, expected", [
    ("lugre:cart", [{"type": "lugre", "joints": ["cart"]}]),
    ("lugre:0", [{"type": "lugre", "joints": [0]}]),
    ("lugre:0,beam:Fc=20,Fs=30", [{"type": "lugre", "joints": [0, "beam"], "Fc": 20.0,
                                   "Fs": 30.0}]),
    ("viscous:beam:2.5", [{"type": "viscous-coulomb", "joints": ["beam"], "viscous": 2.5}]),
    ("viscous:1:2:0.5", [{"type": "viscous-coulomb", "joints": [1], "viscous": 2.0,
                          "coulomb": 0.5}]),
    ("viscous-coulomb:1:v_eps=0.01", [{"type": "viscous-coulomb", "joints": [1],
                                       "v_eps": 0.01}]),
    ("none", []),
])
def test_parse_friction(text, expected):
    assert parse_friction(text) == expected


@pytest.mark.parametrize("text, message", [
    ("coulomb:0", "unknown friction type"),
    ("lugre", "names no joint"),
    ("lugre:", "names no joint"),
    ("lugre:0:1.0", "too many values"),
    ("lugre:0:Fcc=1", "did you mean 'Fc'"),
    ("viscous:0:abc", "not a number"),
    ("viscous:0:-1", ">= 0"),
    ("lugre:a,,b", "empty joint"),
])
def test_parse_friction_errors(text, message):
    import argparse

    with pytest.raises(argparse.ArgumentTypeError, match=message):
        parse_friction(text)


# -- exit codes --------------------------------------------------------------------

USAGE_ERRORS = {
    "negative dt": (["run", "--dt", "-1"], "--dt"),
    "zero duration": (["run", "--duration", "0"], "--duration"),
    "nan duration": (["run", "--duration", "nan"], "--duration"),
    "dt longer than duration": (["run", "--dt", "2", "--duration", "1"],
                                "longer than the duration"),
    "log every zero": (["run", "--log-every", "0"], "--log-every"),
    "unknown scenario": (["run", "paper-nominl"], "did you mean 'paper-nominal'"),
    "missing toml": (["run", "missing.toml"], "scenario file not found"),
    "unknown robot": (["run", "--robot", "no_such_robot"], "unknown robot 'no_such_robot'"),
    "missing urdf": (["run", "--robot", "nothere.urdf"], "not found"),
    "unknown joint": (["run", "paper-lugre", "--friction", "lugre:wheel", "--duration", "0.1"],
                      "unknown joint 'wheel'"),
    "bad friction": (["run", "--friction", "dry:0"], "unknown friction type"),
    "unknown controller": (["run", "--controller", "pid"], "invalid choice"),
    "unknown integrator": (["run", "--integrator", "rk45"], "invalid choice"),
    "unknown space": (["run", "--space", "basic"], "invalid choice"),
    "bad model error": (["run", "--model-error", "-2"], "--model-error"),
    "plot missing": (["plot", "missing.npz"], "result file not found"),
    "replay missing": (["replay", "missing.npz"], "result file not found"),
    "show unknown": (["scenarios", "--show", "nope"], "unknown scenario 'nope'"),
    "unknown command": (["fly"], "invalid choice"),
    "paper bad duration": (["paper", "--duration", "-4"], "--duration"),
}


@pytest.mark.parametrize("case", sorted(USAGE_ERRORS))
def test_bad_usage_or_input_exits_2(case, in_tmp, capsys):
    argv, fragment = USAGE_ERRORS[case]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "error" in err and fragment in err, err
    assert not (in_tmp / "runs").exists() or not list((in_tmp / "runs").rglob("result.npz"))


def test_corrupt_result_exits_2(in_tmp, capsys):
    (in_tmp / "bad.npz").write_bytes(b"not a zip file")
    assert main(["plot", "bad.npz"]) == 2
    assert capsys.readouterr().err.startswith("adaptive-rfpt: error: cannot read result file")


def test_invalid_scenario_file_exits_2_naming_file_and_key(in_tmp, capsys):
    (in_tmp / "s.toml").write_text("[gains]\nK_d = 100.0\n")
    assert main(["run", "s.toml"]) == 2
    err = capsys.readouterr().err
    assert "s.toml: gains.K_d: unknown key (did you mean 'gains.K_D'?)" in err


def test_diverging_run_exits_1_with_partial_result(in_tmp, capsys):
    """The RFPT with the wrong sign of K_c diverges within 0.01 s."""
    assert main(["scenarios", "--show", "paper-nominal-rfpt"]) == 0
    text = capsys.readouterr().out.replace("K_c = -10000000.0", "K_c = 1e7")
    assert "K_c = 1e7" in text
    (in_tmp / "wrong-sign.toml").write_text(text)
    assert main(["run", "wrong-sign.toml", "--out", "div"]) == 1
    captured = capsys.readouterr()
    partial = in_tmp / "div" / "result.partial.npz"
    assert "diverged at t = " in captured.err and str(Path("div") / "result.partial.npz") in \
        captured.err
    result = SimulationResult.load(partial)
    assert result.status == "diverged" and 0 < len(result.t) < 1000
    assert not (in_tmp / "div" / "result.npz").exists()


def test_ctrl_c_saves_partial_result_and_exits_130(in_tmp, monkeypatch, capsys):
    def interrupt(self, progress):
        raise KeyboardInterrupt

    monkeypatch.setattr(cli_run, "progress_wanted", lambda args: True)
    monkeypatch.setattr(ProgressBar, "__call__", interrupt)
    assert main(["run", "--duration", "5", "--out", "int"]) == 130
    err = capsys.readouterr().err
    assert "interrupted at t = " in err and "result.partial.npz" in err
    result = SimulationResult.load(in_tmp / "int" / "result.partial.npz")
    assert result.status == "interrupted" and len(result.t) > 0


# -- TOML round trip through the CLI -----------------------------------------------


def test_show_prints_toml_of_every_builtin(capsys):
    for name, scenario in BUILTIN_SCENARIOS.items():
        assert main(["scenarios", "--show", name]) == 0
        data = tomllib.loads(capsys.readouterr().out)
        assert data == scenario.to_dict()


def test_scenarios_list(capsys):
    assert main(["scenarios"]) == 0
    out = capsys.readouterr().out
    for name, scenario in BUILTIN_SCENARIOS.items():
        assert name in out and scenario.description in out


def test_toml_written_by_show_reproduces_builtin_run_exactly(in_tmp, capsys):
    assert main(["scenarios", "--show", "paper-lugre-rfpt"]) == 0
    (in_tmp / "mine.toml").write_text(capsys.readouterr().out)
    common = ["--duration", "0.05", "--no-figures", "--no-replay", "-q"]
    assert main(["run", "mine.toml", "--out", "from_file", *common]) == 0
    assert main(["run", "paper-lugre-rfpt", "--out", "builtin", *common]) == 0
    a = SimulationResult.load(in_tmp / "from_file" / "result.npz")
    b = SimulationResult.load(in_tmp / "builtin" / "result.npz")
    for name in ARRAYS:
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)


# -- plot, robots, replay ----------------------------------------------------------


def test_plot_writes_figures(saved_result, in_tmp, capsys):
    assert main(["plot", str(saved_result), "--out", "figs"]) == 0
    out = capsys.readouterr().out
    for stem in FIGURES:
        path = in_tmp / "figs" / f"{stem}.png"
        assert str(path.relative_to(in_tmp)) in out
        _png(path, PAIR_PX if stem == "acceleration" else SINGLE_PX)


def test_robots_loads_only_the_bundled_robots_and_the_arms(capsys, monkeypatch):
    """Quick because it loads only its table's robots: the others are listed by name."""
    from adaptive_rfpt import robots as robots_package
    from adaptive_rfpt.robots import BUNDLED, STANDARD_ARMS

    loaded = []
    real = robots_package.load_robot

    def counting(name, **options):
        loaded.append(name)
        return real(name, **options)

    monkeypatch.setattr(robots_package, "load_robot", counting)
    assert main(["robots"]) == 0
    out = capsys.readouterr().out
    rows = {line.split()[0]: line.split() for line in out.splitlines() if line.strip()}
    assert rows["cart_beam_hamper"][1:3] == ["3", "yes"]
    assert rows["ur5"][1:3] == ["6", "yes"] and rows["panda"][1:3] == ["7", "yes"]
    assert "ur10," in out and "solo12" in out  # the others, by name
    assert "ur5" in loaded and set(loaded) <= {*BUNDLED, *STANDARD_ARMS}
    assert "solo12" not in loaded
    assert len(loaded) == len(set(loaded))  # each loaded once


def test_replay_writes_html(saved_result, in_tmp, capsys):
    pytest.importorskip("adaptive_rfpt.visualization")
    assert main(["replay", str(saved_result), "--html", "r.html", "--no-ghost", "--fps",
                 "10"]) == 0
    assert "<html" in (in_tmp / "r.html").read_text()[:2000].lower()
    assert "r.html" in capsys.readouterr().out
    copy = in_tmp / "result.npz"
    shutil.copy(saved_result, copy)
    assert main(["replay", str(copy), "-q"]) == 0  # default: replay.html next to the result
    assert (in_tmp / "replay.html").is_file()


def test_replay_live_passes_options(saved_result, monkeypatch, capsys):
    visualization = pytest.importorskip("adaptive_rfpt.visualization")
    calls = []

    def fake_play_live(result, **kwargs):
        calls.append((result, kwargs))
        kwargs["open_url_callback"]("http://127.0.0.1:7000/static/")
        return "http://127.0.0.1:7000/static/"

    monkeypatch.setattr(visualization, "play_live", fake_play_live)
    assert main(["replay", str(saved_result), "--zmq-url", "tcp://127.0.0.1:6000", "--speed",
                 "0.5", "--loop", "--no-ghost"]) == 0
    (result, kwargs), = calls
    assert isinstance(result, SimulationResult) and len(result.t) == 2000
    assert kwargs["zmq_url"] == "tcp://127.0.0.1:6000" and kwargs["speed"] == 0.5
    assert kwargs["loop"] is True and kwargs["ghost"] is False
    assert "http://127.0.0.1:7000/static/" in capsys.readouterr().out
    assert not (saved_result.parent / "replay.html").exists()  # live only
    assert main(["replay", str(saved_result), "--port", "7123", "-q"]) == 0
    assert calls[-1][1]["web_port"] == 7123 and calls[-1][1]["zmq_url"] is None
    assert main(["replay", str(saved_result), "--port", "7123", "--zmq-url", "tcp://x:1"]) == 2


def test_replay_unreachable_server_exits_2(saved_result, monkeypatch, capsys):
    visualization = pytest.importorskip("adaptive_rfpt.visualization")

    def unreachable(result, **kwargs):
        raise visualization.ViewerError("no Meshcat server answered at tcp://127.0.0.1:1")

    monkeypatch.setattr(visualization, "play_live", unreachable)
    assert main(["replay", str(saved_result), "--live", "--zmq-url", "tcp://127.0.0.1:1"]) == 2
    assert "no Meshcat server answered" in capsys.readouterr().err


# -- paper -------------------------------------------------------------------------


def test_paper_writes_seven_figures_and_the_claims_report(in_tmp, capsys):
    assert main(["paper", "--duration", "4", "--out", "paper", "--no-results"]) == 0
    out_dir = in_tmp / "paper"
    figures = sorted(out_dir.glob("fig[1-7]*.png"))
    assert [p.name[:4] for p in figures] == [f"fig{i}" for i in range(1, 8)]
    for path in figures:
        _png(path, PAIR_PX)
    # beyond the paper: the long runs of paper-lugre-rfpt and paper-lugre-friction
    extension = out_dir / "figE1_parameters_friction_columns.png"
    _png(extension, (round(1.5 * PAIR_HEIGHT * DPI), PAIR_PX[1]))
    report = (out_dir / "report.md").read_text(encoding="utf-8")
    assert "| # | Claim | Measured | Criterion | Holds |" in report
    cells = [[c.strip() for c in re.split(r"(?<!\\)\|", line)[1:-1]]
             for line in report.splitlines() if line.startswith("| ")]
    rows = [row for row in cells if row[0] in {"1", "2", "3", "4"}]
    assert [row[0] for row in rows] == ["1", "2", "3", "4"]
    for row in rows:
        assert len(row) == 5 and row[4].split(" ")[0] in {"yes", "no", "partly"}
    assert "RFPT makes tracking far more precise" in rows[0][1]
    # 4 s is enough for the tracking claims
    assert rows[0][4] == "yes" and rows[3][4] == "yes"
    for path in [*figures, extension]:
        assert f"]({path.name})" in report
    section = report[report.index("## Beyond the paper: friction in the parameter space"):]
    assert "| | paper-lugre-rfpt | paper-lugre-friction |" in section
    assert "cart.F_c = " in section and "(LuGre equivalent 10)" in section
    assert "max\\|e\\| over [2, 4] s" in section and "max\\|e\\| over [6, 12] s" in section
    out = capsys.readouterr().out
    assert "claim 1 holds: yes" in out and str(out_dir.relative_to(in_tmp) / "report.md") in out
    assert not (out_dir / "results").exists()


# -- the installed script ----------------------------------------------------------


@pytest.mark.skipif(_script() is None, reason="the adaptive-rfpt script is not installed")
def test_installed_script_runs(tmp_path):
    # The timeout only guards against a hang: with a cold kernel cache the script
    # compiles the whole cycle first (about 3 minutes on a loaded 2-core machine).
    done = subprocess.run([str(_script()), "run", "--duration", "0.05", "--out", "o",
                           "--no-figures", "--no-replay"], cwd=tmp_path, capture_output=True,
                          text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    assert "q1 beam" in done.stdout and (tmp_path / "o" / "result.npz").is_file()
    assert "\r" not in done.stderr  # no progress bar when stderr is not a terminal
    bad = subprocess.run([str(_script()), "run", "--dt", "0"], capture_output=True, text=True,
                         timeout=60)
    assert bad.returncode == 2 and "--dt" in bad.stderr
