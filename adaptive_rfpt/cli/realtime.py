"""``adaptive-rfpt realtime``: one scenario's controller drives a MuJoCo-simulated
robot at wall-clock pace (:mod:`adaptive_rfpt.realtime`); writes the result, the
summary with the loop's timing, the figures and the latency histogram."""

from __future__ import annotations

import os
import platform
import sys
import warnings
from pathlib import Path

from .arguments import positive_float, subparser
from .exits import EXIT_FAILED, EXIT_LOST_TRACKING, EXIT_OK
from .messages import note, print_warnings, say, warn
from .output_set import Extra, result_figures, signal_name, write_output_set
from .outputs import RESULT, RunFolder
from .overrides import apply_command_line, parse_set, resolve_scenario
from .report import format_summary
from .run_progress import ProgressBar, progress_wanted
from .signals import interrupted_code, stop_signal

#: The scenario ``adaptive-rfpt realtime`` runs without an argument.
DEFAULT_REALTIME_SCENARIO = "ur5"
#: The latency histogram's file.
LATENCY = "latency.png"
#: Where runs go without ``--out``: ``runs/NAME-realtime``.
RUNS = Path("runs")


def add_parser(subs):
    p = subparser(
        subs, "realtime", "run a scenario's controller at wall-clock pace against a MuJoCo "
                          "robot and report the loop's latency",
        "examples:\n"
        "  adaptive-rfpt realtime                        # ur5 at 1 kHz, the scenario's 10 s\n"
        "  adaptive-rfpt realtime panda --duration 60 --out runs/panda-rt\n"
        "  adaptive-rfpt realtime --robot ur10 --rate 500 --duration 5\n\n"
        "writes into DIR: result.npz, summary.json (with latency_us and period_us: p50,\n"
        "p99, p999, max; deadline_misses), latency.png and the figures of 'run'.\n"
        "Ctrl-C stops the robot and writes the result so far (exit 130). The robot is\n"
        "MuJoCo's (the scenario's URDF, no disturbances, sensor model or events).")
    p.add_argument("scenario", nargs="?", metavar="NAME | FILE.toml",
                   help=f"built-in scenario or scenario file; default "
                        f"{DEFAULT_REALTIME_SCENARIO}")
    p.add_argument("--robot", help="robot: bundled or example-robot-data name, or URDF path "
                                   "(its own model, the arm gains, the default excitation)")
    p.add_argument("--rate", type=positive_float, default=1000.0, metavar="HZ",
                   help="control rate [Hz] (default 1000)")
    p.add_argument("--duration", type=positive_float, metavar="S",
                   help="wall-clock time [s] (default: the scenario's)")
    p.add_argument("--set", action="append", type=parse_set, metavar="PATH=VALUE",
                   help="set any scenario setting (as in 'run')")
    p.add_argument("--out", metavar="DIR", help="output folder (default runs/NAME-realtime/)")
    p.add_argument("--no-figures", action="store_true", help="write no PNG figures")
    p.add_argument("--no-progress", action="store_true",
                   help="no progress bar (it is off anyway when stderr is not a terminal)")
    p.add_argument("--quiet", "-q", action="store_true",
                   help="print nothing but warnings and errors")
    # What the scenario options of 'run' read and this command leaves alone.
    p.set_defaults(func=command, controller=None, model_error=None, space=None, friction=None,
                   armature=None, dt=None)
    return p


def command(args) -> int:
    from ..output_folder import check_output_folder

    args.dt = 1.0 / args.rate
    scenario, where = resolve_scenario(args.scenario or DEFAULT_REALTIME_SCENARIO)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        scenario, _, notes = apply_command_line(scenario, where, args)
    print_warnings(caught)
    for line in notes:
        say(args, line)
    out = Path(args.out) if args.out else RUNS / f"{scenario.name}-realtime"
    check_output_folder(out)
    with RunFolder(out) as folder:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            built = scenario.build()
        print_warnings(caught)
        spec = scenario.spec
        ignored = [name for name, present in (("disturbances", spec.disturbances),
                                              ("the sensor model", spec.sensor.settings),
                                              ("events", spec.events)) if present]
        if ignored:
            warn(f"the MuJoCo robot of 'realtime' has none of the scenario's "
                 f"{', '.join(ignored)}: use 'run' to simulate them")
        say(args, f"{scenario.name}: {scenario.controller} on {built.robot.name} "
                  f"({built.robot.n} joints, {built.controller.space.dim} parameters) at "
                  f"{args.rate:g} Hz for {scenario.duration:g} s of wall-clock time")
        run = _run(args, scenario, built)
        return _write(args, scenario, run, folder)


def _run(args, scenario, built):
    from ..realtime import RealtimeLoop
    from ..realtime.mujoco_robot import MuJoCoRobot

    period = 1.0 / args.rate
    robot = MuJoCoRobot(built.robot, period)
    qN, dqN, _ = built.trajectory(0.0)
    robot.reset(qN if built.q0 is None else built.q0, dqN if built.dq0 is None else built.dq0)
    loop = RealtimeLoop(robot, built.controller, built.trajectory, period=period,
                        torque_limit=built.plant.torque_limit)
    bar = ProgressBar(sys.stderr) if progress_wanted(args) else None
    try:
        return loop.run(scenario.duration, progress=bar, theta_true=built.theta_true,
                        metadata={"scenario": scenario.to_dict(), "robot": built.robot.spec,
                                  "machine": machine()})
    finally:
        if bar:
            bar.close()


def machine() -> dict:
    """The machine a run's timing was measured on: CPU, cores and load average."""
    load = os.getloadavg() if hasattr(os, "getloadavg") else None
    return {"platform": platform.platform(), "processor": platform.processor() or
            platform.machine(), "cpus": os.cpu_count(), "python": platform.python_version(),
            "load_average": None if load is None else [round(x, 2) for x in load]}


def _write(args, scenario, run, folder: RunFolder) -> int:
    """The output set of ``run`` (:func:`~.output_set.write_output_set`, as ``run``
    writes it: the result and summary with stop signals held back), its report and
    exit code."""
    from ..plotting import save_figure, transient_time

    result = run.result
    transient = transient_time(scenario.duration)

    def summary_of() -> dict:
        summary = result.summary(transient=transient) if len(result.t) else {
            "status": result.status, "message": result.message}
        summary.update(run.timing())
        summary["rate_hz"] = args.rate
        for key in ("scenario", "machine", "saturation"):
            if key in result.metadata:
                summary[key] = result.metadata[key]
        return summary

    extras = []
    if not args.no_figures and len(result.t) >= 2:
        from ..realtime.figure import latency_figure

        extras += [result_figures(result, folder), Extra((LATENCY,), lambda: folder.write(
            LATENCY, lambda p: save_figure(latency_figure(run, scenario.name), p)))]
    stopped = write_output_set(folder, result, summary_of, extras)
    if stopped:
        missing = ", ".join(folder.missing) or "none"
        note(f"stopped by {signal_name(stop_signal())} while writing: the result and summary "
             f"are in {folder.path}; not written: {missing}")
        return interrupted_code()
    t = run.timing()
    lat = t["latency_us"]
    if len(result.t):
        say(args, format_summary(result, transient))
    if lat["p50"] is not None:
        say(args, f"latency read -> send [us]: p50 {lat['p50']:.1f}, p99 {lat['p99']:.1f}, "
                  f"p99.9 {lat['p999']:.1f}, max {lat['max']:.1f}; deadline misses "
                  f"{t['deadline_misses']} of {t['cycles']} cycles")
    say(args, f"wrote {folder.path}{os.sep}: " + ", ".join(folder.staged))
    if run.interrupted:
        note(f"{result.message}; the result so far is in {folder.path / RESULT}")
        return interrupted_code()
    if result.status == "diverged":
        warn(f"{scenario.name}: {result.message}")
        return EXIT_FAILED
    if folder.missing:
        warn("could not write " + "; ".join(f"{n} ({r})" for n, r in folder.missing.items()))
        return EXIT_FAILED
    if result.status == "lost-tracking":
        warn(f"{scenario.name} {result.message}")
        return EXIT_LOST_TRACKING
    return EXIT_OK
