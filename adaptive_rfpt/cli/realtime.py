"""``adaptive-rfpt realtime``: one scenario's controller drives a MuJoCo-simulated
robot at wall-clock pace (:mod:`adaptive_rfpt.realtime`); writes the result, the
summary with the loop's timing, the figures and the latency histogram."""

from __future__ import annotations

import os
import platform
import sys
import warnings
from pathlib import Path

from .arguments import nonnegative_float, port, positive_float, subparser, whole_number
from .errors import CLIError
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
#: The defaults the help names (the library's own; tests/cli check that they agree):
#: the view's frames per second and the pacer's spin [µs].
HELP_VIEW_RATE, HELP_SPIN_US = 30, 200


def add_parser(subs):
    p = subparser(
        subs, "realtime", "run a scenario's controller at wall-clock pace against a MuJoCo "
                          "robot and report the loop's latency",
        "examples:\n"
        "  adaptive-rfpt realtime                        # ur5 at 1 kHz, the scenario's 10 s\n"
        "  adaptive-rfpt realtime panda --duration 60 --out runs/panda-rt\n"
        "  adaptive-rfpt realtime --robot ur10 --rate 500 --duration 5\n"
        "  adaptive-rfpt realtime panda --view           # watch it in a browser\n"
        "  adaptive-rfpt realtime --priority 80 --cpu 1  # SCHED_FIFO on cpu 1 (root)\n\n"
        "writes into DIR: result.npz, summary.json (with latency_us and period_us: p50,\n"
        "p99, p999, max; deadline_misses; parts_us: read, compute, send; scheduling;\n"
        "view), latency.png and the figures of 'run'. Ctrl-C stops the robot (and the\n"
        "view) and writes the result so far (exit 130). The robot is MuJoCo's (the\n"
        "scenario's URDF, no disturbances, sensor model or events).\n\n"
        "--view shows the run in a live Meshcat viewer (a server on 127.0.0.1; open the\n"
        "URL printed) from a process of its own at --view-rate; the cycle only writes\n"
        "the state into shared memory. A viewer that fails is reported; the run goes on.\n"
        "--priority runs the paced cycles with SCHED_FIFO and locks the memory\n"
        "(mlockall); it needs root or CAP_SYS_NICE.")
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
    view = p.add_argument_group("live view")
    view.add_argument("--view", action="store_true",
                      help="show the run in a live Meshcat viewer (browser)")
    view.add_argument("--view-rate", type=positive_float, metavar="HZ",
                      help=f"frames per second of the view (default {HELP_VIEW_RATE}; implies "
                           f"--view)")
    view.add_argument("--view-port", type=port, metavar="PORT",
                      help="web port of the viewer page (default: the first free from 7000; "
                           "implies --view)")
    timing = p.add_argument_group("scheduling for latency")
    timing.add_argument("--priority", type=whole_number(1, 99), metavar="N",
                        help="run the paced cycles with the real-time policy SCHED_FIFO at "
                             "priority N (1-99) and lock the memory (mlockall); needs root "
                             "or CAP_SYS_NICE")
    timing.add_argument("--cpu", type=whole_number(0), metavar="K",
                        help="run the paced cycles on CPU K only")
    timing.add_argument("--no-lock-memory", action="store_true",
                        help="with --priority: do not lock the memory")
    timing.add_argument("--spin", type=nonnegative_float, metavar="US",
                        help=f"busy wait before each release [µs] (default "
                             f"{HELP_SPIN_US}; the sleep before it may end late)")
    timing.add_argument("--spin-only", action="store_true",
                        help="never sleep: spin through each wait (a core busy all the time)")
    # What the scenario options of 'run' read and this command leaves alone.
    p.set_defaults(func=command, controller=None, model_error=None, space=None, friction=None,
                   armature=None, dt=None)
    return p


def command(args) -> int:
    from ..output_folder import check_output_folder

    args.dt = 1.0 / args.rate
    if args.spin_only and args.spin is not None:
        raise CLIError("--spin sets the busy wait after a sleep, --spin-only never sleeps: "
                       "give one of them")
    args.view = args.view or args.view_rate is not None or args.view_port is not None
    scheduling = _scheduling(args)  # a refused priority or cpu: exit 2 before anything starts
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
        run = _run(args, scenario, built, scheduling)
        return _write(args, scenario, run, folder)


def _scheduling(args):
    """The scheduling the options ask for (None: none), checked with the
    operating system."""
    from ..realtime.scheduling import Scheduling

    if args.priority is None and args.cpu is None:
        return None
    scheduling = Scheduling(args.priority, args.cpu,
                            lock_memory=False if args.no_lock_memory else None)
    scheduling.check()
    return scheduling


def _view(args, scenario, built):
    """The live view the options ask for (None: none)."""
    if not args.view:
        return None
    import numpy as np

    from ..realtime.view import LiveView

    framing = np.array([built.trajectory(t)[0]
                        for t in np.linspace(0.0, scenario.duration, 50)])
    say(args, "starting the live view ...")
    options = {} if args.view_rate is None else {"rate": args.view_rate}
    view = LiveView.meshcat(
        built.robot, framing, web_port=args.view_port,
        on_url=lambda url: say(args, f"live view: open {url} in a browser"),
        on_error=lambda error: warn(f"the live view cannot start ({error}); the run goes on "
                                    f"without it"), **options)
    view.open()  # before the robot: its URL (or why not) is said before the run starts
    return view


def _run(args, scenario, built, scheduling):
    import math

    from ..realtime import RealtimeLoop
    from ..realtime.mujoco_robot import MuJoCoRobot

    period = 1.0 / args.rate
    robot = MuJoCoRobot(built.robot, period)
    qN, dqN, _ = built.trajectory(0.0)
    robot.reset(qN if built.q0 is None else built.q0, dqN if built.dq0 is None else built.dq0)
    options = ({"spin": math.inf} if args.spin_only else {} if args.spin is None
               else {"spin": 1e-6 * args.spin})
    loop = RealtimeLoop(robot, built.controller, built.trajectory, period=period,
                        torque_limit=built.plant.torque_limit,
                        view=_view(args, scenario, built), scheduling=scheduling, **options)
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


def _report_settings(args, metadata: dict) -> None:
    """Say what scheduling was applied and what the view did (warn what failed)."""
    applied = metadata.get("scheduling")
    if applied is not None:
        say(args, f"scheduling: {applied['policy']}"
                  + (f" priority {applied['priority']}" if applied["priority"] else "")
                  + f", cpus {applied['cpus']}, memory "
                  + ("locked" if applied["memory_locked"] else "not locked"))
        if "memory_lock_error" in applied:
            warn(f"the memory was not locked: {applied['memory_lock_error']}")
    view = metadata.get("view")
    if view is not None:
        if view["error"] and view["url"] is None:
            pass  # it never started: said when it failed
        elif view["error"]:
            warn(f"the live view stopped after {view['frames']} frames ({view['error']}); "
                 f"the run went on without it")
        else:
            say(args, f"live view: {view['frames']} frames at {view['rate_hz']:g} Hz")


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
        for key in ("scenario", "machine", "saturation", "pacing", "scheduling", "view"):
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
    _report_settings(args, result.metadata)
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
