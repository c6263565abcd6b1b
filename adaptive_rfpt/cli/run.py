"""``adaptive-rfpt run``: simulate one scenario and write its result, summary,
figures and replay (one set of files, see :mod:`.outputs`)."""

from __future__ import annotations

import argparse
import os
import sys
import warnings
from pathlib import Path

from .arguments import positive_float, subparser, whole_number
from .errors import CLIError
from .exits import EXIT_FAILED, EXIT_LOST_TRACKING, EXIT_OK
from .messages import error, note, print_warnings, say, warn
from .output_set import Extra, result_figures, signal_name, write_output_set
from .outputs import PARTIAL, REPLAY, RunFolder
from .overrides import (
    DEFAULT_SCENARIO,
    apply_command_line,
    parse_armature_joints,
    parse_friction,
    parse_joints,
    parse_set,
    resolve_scenario,
    scenario_of_result,
)
from .report import format_summary, reliability_lines
from .run_progress import ProgressBar, progress_wanted
from .signals import (
    holding_signals,
    interrupted_code,
    raise_if_stopped,
    stop_requested,
    stop_signal,
)

#: Where runs go without ``--out``: ``runs/NAME``.
RUNS = Path("runs")

FRICTION_HELP = """\
friction at some joints, replacing the scenario's disturbances (repeatable):
TYPE:JOINTS[:VALUES][:KEY=VALUE,...] with TYPE lugre or viscous and JOINTS
comma-separated names or model indices. Examples: lugre:cart (the paper's
LuGre values; on another robot values scaled to each joint's effort limit and
inertia), lugre:0:Fc=20,Fs=30, viscous:beam:2.5 (b = 2.5 N m s/rad),
viscous:0,1:1.0:coulomb=0.5; 'none' removes all disturbances. LuGre keys:
sigma0 sigma1 sigma2 Fc Fs vs, bristle=explicit (default exact over dt);
viscous keys: viscous coulomb v_eps"""

SET_HELP = """\
set any scenario setting (repeatable, applied after the other options):
PATH is a dotted scenario path as in a sweep file, VALUE a TOML value, e.g.
--set gains.Lambda=5 --set 'initial_state.q=[0, 0.1, 0]'
--set 'gains.K_D={ relative = 100 }' --set controller=slotine-li"""


def add_parser(subs) -> argparse.ArgumentParser:
    from ..controllers import CONTROLLERS
    from ..dynamics import SPACE_NAMES
    from ..simulation import INTEGRATORS

    run = subparser(
        subs, "run", "simulate one scenario and write its result, summary, figures and replay",
        "examples:\n"
        "  adaptive-rfpt run                       # paper-nominal-rfpt, the paper's plant\n"
        "  adaptive-rfpt run paper-lugre --duration 5 --out runs/lugre5\n"
        "  adaptive-rfpt run my.toml --no-replay\n"
        "  adaptive-rfpt run --robot ur5 --model-error 1.2 --friction viscous:0:2 "
        "--duration 2\n"
        "  adaptive-rfpt run --robot my_arm.urdf.xacro --package-path ~/ws/src\n"
        "  adaptive-rfpt run --robot so101 --fix-base --set 'robot.lock_joints=[\"gripper\"]'\n"
        "  adaptive-rfpt run --set gains.Lambda=5 --set 'initial_state.q=[0, 0.1, 0]'\n\n"
        "  adaptive-rfpt run --from-result runs/ur5/result.npz --duration 1\n\n"
        "writes into DIR: result.npz, summary.json, tracking_error.png, parameters.png,\n"
        "phase.png, tracking.png, acceleration.png, replay.html, as one set (a re-run\n"
        "replaces the earlier set). A diverging run saves DIR/result.partial.npz and\n"
        "exits with 1; Ctrl-C (130), SIGTERM (143) and SIGHUP (129) save it too. A run\n"
        "that completes but lost tracking (it ends farther from the nominal motion than\n"
        "the motion is large) writes everything, with status lost-tracking, and exits 3.")
    run.add_argument("scenario", nargs="?", metavar="NAME | FILE.toml",
                     help=f"built-in scenario (adaptive-rfpt scenarios) or scenario file; "
                          f"default {DEFAULT_SCENARIO}")
    run.add_argument("--robot", help="plant robot: bundled or example-robot-data name, or URDF "
                                     "path; another robot than the scenario's gets the plant's "
                                     "own model (see --model-error), the base space, the arm "
                                     "gains and the default excitation trajectory")
    run.add_argument("--package-path", action="append", metavar="DIR",
                     help="folder that package:// mesh URIs and xacro's $(find PKG) are "
                          "searched in: DIR/PKG or DIR named PKG (repeatable; = --set "
                          "robot.package_path=[...])")
    run.add_argument("--fix-base", action="store_const", const=True, default=None,
                     help="weld a floating-base robot's root to the world at the origin "
                          "(= --set robot.fix_base=true; robot.root_pose sets the pose)")
    run.add_argument("--urdf-friction", action="store_const", const=True, default=None,
                     help="the plant applies the URDF's joint <dynamics damping friction> as "
                          "viscous and Coulomb friction (= --set robot.urdf_friction=true)")
    run.add_argument("--controller", choices=list(CONTROLLERS))
    run.add_argument("--duration", type=positive_float, metavar="S", help="simulated time [s]")
    run.add_argument("--dt", type=positive_float, metavar="S",
                     help="control period and integration step [s]")
    run.add_argument("--integrator", choices=list(INTEGRATORS))
    run.add_argument("--friction", action="append", type=parse_friction, metavar="SPEC",
                     help=FRICTION_HELP)
    run.add_argument("--model-error", type=positive_float, metavar="FACTOR",
                     help="the controller's model: the plant with masses and inertias "
                          "scaled by FACTOR")
    run.add_argument("--model-parameters", metavar="FILE",
                     help="start the controller from an identified estimate: the "
                          "parameters.toml of adaptive-rfpt identify (= --set "
                          "'model={parameters=\"FILE\"}')")
    run.add_argument("--space", choices=[*SPACE_NAMES, "auto"],
                     help="parameter space (default: the scenario's; auto: paper for "
                          "cart_beam_hamper, base for other robots)")
    run.add_argument("--armature", type=parse_armature_joints, metavar="JOINTS",
                     help="rotor-armature columns of the parameter space: auto (default: "
                          "the joints whose URDF has armature), all, none, or comma-separated "
                          "joint names or indices (= --set parameter_space.armature=...)")
    run.add_argument("--friction-columns", type=parse_joints, metavar="JOINTS",
                     help="viscous and Coulomb friction columns of the parameter space at "
                          "these joints (all, none, or comma-separated names or indices); "
                          "their estimates start at 0 (= --set parameter_space.viscous=... "
                          "--set parameter_space.coulomb=...)")
    run.add_argument("--saturation", action=argparse.BooleanOptionalAction, default=None,
                     help="clip the torque to the URDF's effort limits (default: the "
                          "scenario's saturation, auto: on except for cart_beam_hamper)")
    run.add_argument("--set", action="append", type=parse_set, metavar="PATH=VALUE",
                     help=SET_HELP)
    run.add_argument("--from-result", metavar="RESULT.npz",
                     help="re-run the exact scenario stored in a saved result (other options "
                          "change it; default output folder runs/SCENARIO-rerun/)")
    run.add_argument("--out", metavar="DIR", help="output folder (default runs/SCENARIO/)")
    run.add_argument("--log-every", type=whole_number(1), metavar="N",
                     help="log one row every N control cycles")
    run.add_argument("--no-figures", action="store_true", help="write no PNG figures")
    run.add_argument("--no-replay", action="store_true", help="write no replay.html")
    run.add_argument("--no-progress", action="store_true",
                     help="no progress bar (it is off anyway when stderr is not a terminal)")
    run.add_argument("--quiet", "-q", action="store_true",
                     help="print nothing but warnings and errors")
    run.set_defaults(func=command)
    return run


def output_folder(scenario, args, rerun: bool) -> Path:
    """``--out``, or ``runs/NAME`` (``runs/NAME-rerun`` for ``--from-result``), which
    must stay inside ``runs/``."""
    if args.out:
        return Path(args.out)
    out = RUNS / (f"{scenario.name}-rerun" if rerun else scenario.name)
    if not out.resolve().is_relative_to(RUNS.resolve()) or out.resolve() == RUNS.resolve():
        raise CLIError(f"the scenario name {scenario.name!r} would write outside {RUNS}/: "
                       "give --out DIR")
    return out


def command(args) -> int:
    from ..output_folder import check_output_folder

    rerun = getattr(args, "from_result", None) is not None
    if rerun:
        if args.scenario is not None:
            raise CLIError(f"give a scenario ({args.scenario}) or --from-result RESULT.npz, "
                           "not both")
        scenario, where, warned = scenario_of_result(args.from_result)
        for line in warned:
            print(line, file=sys.stderr)
    else:
        scenario, where = resolve_scenario(args.scenario)
    with warnings.catch_warnings(record=True) as caught:  # e.g. a dubious --robot URDF
        warnings.simplefilter("always")
        scenario, source, notes = apply_command_line(scenario, where, args)
    printed: set[str] = set()
    print_warnings(caught, printed)
    for line in notes:
        say(args, line)
    out = output_folder(scenario, args, rerun)
    check_output_folder(out)  # before simulating: never lose a run to an unwritable folder
    with RunFolder(out) as folder:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            built = scenario.build()
        print_warnings(caught, printed)
        say(args, f"{scenario.name}: {scenario.controller} on {built.robot.name} "
                  f"({built.robot.n} joints, {describe_space(built.controller.space, scenario)}"
                  f"), {scenario.duration:g} s at dt = {scenario.dt:g} s ({scenario.integrator})")
        return _simulate_and_write(args, scenario, built, folder)


def describe_space(space, scenario) -> str:
    """``base parameter space, 49 parameters with joint columns: 6 armature``."""
    from ..dynamics.joint_columns import joint_column_counts

    kind = scenario.spec.parameter_space.kind
    counts = joint_column_counts(space.joint_columns)
    extra = ", ".join(f"{k} {column}" for column, k in counts.items())
    return (f"{kind} parameter space, {space.dim} parameters"
            + (f" with joint columns: {extra}" if extra else ""))


def _simulate_and_write(args, scenario, built, folder: RunFolder) -> int:
    from ..simulation import LOST_TRACKING, DivergenceError, SimulationInterrupted

    bar = ProgressBar(sys.stderr) if progress_wanted(args) else None
    # Held back, a stop signal ends the run at its next progress report (every 0.1 s):
    # inside the loop, so the partial result is always made and saved; after the loop
    # it leaves the finished result to be written. A partial result is saved in the
    # same hold: no signal can come between the run's end and the save.
    with holding_signals():
        try:
            result, stopped_early = built.run(progress=_checking_stops(bar)), None
        except (DivergenceError, SimulationInterrupted) as exc:
            result, stopped_early = None, exc
            if bar:
                bar.close()
            folder.write(PARTIAL, exc.result.save, required=True)
            folder.commit()
    if stopped_early is not None:
        exc = stopped_early
        _report_replaced(folder)
        path = folder.path / PARTIAL
        if isinstance(exc, DivergenceError):
            note(f"{scenario.name} {exc}; the partial result ({len(exc.result.t)} logged rows) "
                 f"is in {path}")
            for line in reliability_lines(exc.result)[1]:
                warn(line)
            return interrupted_code() if stop_requested() else EXIT_FAILED
        note(f"{exc}; the partial result ({len(exc.result.t)} logged rows) is in {path}")
        return interrupted_code()
    if bar:
        bar.close()
    stopped = _write_set(args, scenario, built, result, folder)
    if stopped:  # the simulation had finished: its result and summary are kept
        missing = ", ".join(folder.missing) or "none"
        note(f"stopped by {signal_name(stop_signal())} after the simulation finished: the "
             f"result and summary are in {folder.path}; not written: {missing}")
        return interrupted_code()
    say(args, format_summary(result, _transient(scenario)))
    info, warned = reliability_lines(result)
    for line in info:
        say(args, line)
    for line in warned:
        warn(line)
    if result.status == LOST_TRACKING:
        warn(f"{scenario.name} {result.message}")
    _report_replaced(folder)
    written = [name for name in folder.staged]
    say(args, f"wrote {folder.path}{os.sep}: " + ", ".join(written))
    if folder.missing:
        error("could not write " + "; ".join(f"{name} ({reason})" for name, reason in
                                               folder.missing.items())
              + f"; the result and summary are in {folder.path}")
        return EXIT_FAILED  # before lost tracking: the set is incomplete (summary.json has both)
    return EXIT_LOST_TRACKING if result.status == LOST_TRACKING else EXIT_OK


def _checking_stops(bar):
    """The run's progress callback: the bar (if any), and a stop signal (held back
    during the run, or swallowed while numba compiled) ends the run."""

    def report(progress) -> None:
        if progress.t < progress.duration:  # not the last call
            raise_if_stopped(holding_too=True)
        if bar is not None:
            bar(progress)

    return report


def _transient(scenario) -> float:
    from ..plotting import transient_time

    return transient_time(scenario.duration)


def _write_set(args, scenario, built, result, folder: RunFolder) -> bool:
    """The result, the figures and the replay, the summary last
    (:func:`~.output_set.write_output_set`); returns whether a stop signal (or
    Ctrl-C) came."""

    def summary_of() -> dict:
        summary = result.summary(transient=_transient(scenario))
        summary["scenario"] = scenario.to_dict()
        for key in ("saturation", "sensor_faults", "events", "rfpt_monitor", "rfpt_warnings",
                    "safeguard", "initial_state", "version"):
            if key in result.metadata:
                summary[key] = result.metadata[key]
        return summary

    extras = []
    if not args.no_figures and len(result.t) >= 2:
        extras.append(result_figures(result, folder))
    if not args.no_replay:
        extras.append(Extra((REPLAY,), lambda: _write_replay(result, built, folder)))
    return write_output_set(folder, result, summary_of, extras)


def _write_replay(result, built, folder: RunFolder) -> None:
    try:
        from ..visualization import write_replay_html
    except ImportError as exc:
        warn(f"no replay.html (visualization unavailable: {exc})")
        return
    try:
        folder.write(REPLAY, lambda p: write_replay_html(result, p, robot=built.robot))
    except Exception as exc:  # noqa: BLE001 - a replay is a bonus: the run itself succeeded
        warn(f"could not write replay.html: {type(exc).__name__}: {exc}")


def _report_replaced(folder: RunFolder) -> None:
    if PARTIAL in folder.replaced:
        note(f"removed {folder.path / PARTIAL}, the partial result of an earlier run in "
             "this folder")
    others = [name for name in folder.replaced if name != PARTIAL]
    if others:
        note(f"replaced the earlier run's outputs in {folder.path}: removed "
             + ", ".join(others))

