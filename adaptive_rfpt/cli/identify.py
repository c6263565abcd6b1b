"""``adaptive-rfpt identify``: a robot's parameters from a log of its joints
(docs/method.md §17; the pipeline is :mod:`adaptive_rfpt.identification`)."""

from __future__ import annotations

import argparse
import warnings

from .arguments import positive_float, robot_argument, subparser
from .errors import CLIError
from .exits import EXIT_OK
from .messages import print_warnings, say
from .overrides import parse_armature_joints, parse_joints
from .run_progress import StageProgress, progress_wanted


def add_parser(subs) -> argparse.ArgumentParser:
    from ..dynamics import SPACE_NAMES
    from ..identification.defaults import DEFAULT_CUTOFF, HOLDOUT

    p = subparser(
        subs, "identify", "identify a robot's parameters from a log of its joints",
        "examples:\n"
        "  adaptive-rfpt identify log.csv --robot ur5 --out ident/\n"
        "  adaptive-rfpt identify runs/ur5/result.npz --robot ur5 --out ident/\n"
        "  adaptive-rfpt identify arm.mcap --topic /joint_states --robot arm.urdf --out ident/\n\n"
        "LOG: a CSV with a header t, <joint>.q, <joint>.tau and optionally <joint>.dq,\n"
        "<joint>.ddq (any order; other columns are ignored); a result .npz of\n"
        "adaptive-rfpt run; a ROS 1/2 bag or MCAP file with a sensor_msgs/JointState\n"
        "topic (needs the rosbags package: pip install adaptive_rfpt[rosbag]).\n"
        "Missing velocities and accelerations come from zero-phase filtering and\n"
        "differentiation of the positions.\n\n"
        "writes into DIR: parameters.toml, report.md, torque.png, identified.urdf.\n"
        "A log that does not excite every parameter still gets its outputs (the\n"
        "identifiable part) and exits with 2 naming the poorly identified ones.")
    p.add_argument("log", metavar="LOG", help="the joint log (.csv, .npz, .bag, .db3, .mcap)")
    p.add_argument("--robot", required=True, type=robot_argument,
                   help="the robot: bundled or example-robot-data name, or URDF path")
    p.add_argument("--out", required=True, metavar="DIR", help="output folder")
    p.add_argument("--space", choices=list(SPACE_NAMES), default="base",
                   help="parameter space (default base)")
    p.add_argument("--armature", type=parse_armature_joints, default="auto", metavar="JOINTS",
                   help="rotor-armature columns: auto (default: the joints whose URDF has "
                        "armature), all, none, or comma-separated joints")
    p.add_argument("--friction-columns", type=parse_joints, default="all", metavar="JOINTS",
                   help="viscous and Coulomb friction columns at these joints (default all; "
                        "none, or comma-separated joints)")
    p.add_argument("--cutoff", type=positive_float, default=DEFAULT_CUTOFF, metavar="HZ",
                   help=f"cutoff of the position filter [Hz] (default {DEFAULT_CUTOFF:g})")
    p.add_argument("--logged-velocity", action="store_true",
                   help="filter and differentiate the logged velocities (<joint>.dq) "
                        "instead of differentiating the positions")
    p.add_argument("--holdout", type=positive_float, default=HOLDOUT, metavar="SHARE",
                   help=f"share of the log's end held out of the fit (default {HOLDOUT:g})")
    p.add_argument("--topic", help="the sensor_msgs/JointState topic of a ROS bag")
    p.add_argument("--no-physical", action="store_true",
                   help="skip the physically consistent fit (and identified.urdf)")
    p.add_argument("--no-figures", action="store_true", help="write no torque.png")
    p.add_argument("--no-progress", action="store_true",
                   help="no progress line (it is off anyway when stderr is not a terminal)")
    p.add_argument("--quiet", "-q", action="store_true",
                   help="print nothing but warnings and errors")
    p.set_defaults(func=command)
    return p


def command(args) -> int:
    from ..identification import IdentifySettings, identify, read_log
    from ..identification.outputs import write_outputs
    from ..output_folder import check_output_folder
    from ..robots import load_robot

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        robot = load_robot(args.robot)
    print_warnings(caught)
    if not 0.0 < args.holdout < 1.0:
        raise CLIError(f"--holdout must be between 0 and 1, got {args.holdout:g}")
    log = read_log(args.log, robot.joint_names, topic=args.topic)
    if log.ignored:
        shown = ", ".join(log.ignored[:8]) + (", ..." if len(log.ignored) > 8 else "")
        say(args, f"ignored {len(log.ignored)} columns of {args.log}: {shown}")
    check_output_folder(args.out)
    settings = IdentifySettings(space=args.space, armature=args.armature,
                                friction=args.friction_columns, cutoff=args.cutoff,
                                logged_velocity=args.logged_velocity, holdout=args.holdout,
                                physical=not args.no_physical)
    bar = StageProgress() if progress_wanted(args) else None
    try:
        ident = identify(log, robot, settings, progress=bar)
    finally:
        if bar:
            bar.close()
    written = write_outputs(ident, args.out, str(args.log), figure=not args.no_figures)
    say(args, f"{robot.name}: {ident.space.dim} parameters ({args.space}) from "
              f"{len(ident.states.t)} samples; condition number {ident.wls.condition:.4g}; "
              f"held-out torque RMS error " + ", ".join(f"{x:.3g}" for x in ident.held_rms)
              + " N m")
    say(args, f"wrote {args.out}: " + ", ".join(written))
    poorly = ident.poorly_identified()
    if poorly:
        worst = sorted(poorly, key=lambda p: -p[1])
        listed = "; ".join(f"{name} (relative std {rel:.3g} %)" for name, rel in worst[:4])
        more = f" and {len(worst) - 4} more" if len(worst) > 4 else ""
        fix = ("log a richer motion (adaptive-rfpt excite)" if args.space.startswith("base")
               else f"no motion identifies every parameter of the {args.space!r} space: use "
                    "--space base, or log a richer motion (adaptive-rfpt excite)")
        raise CLIError(f"the log does not excite {len(poorly)} of {ident.space.dim} parameters: "
                       f"{listed}{more}; the identifiable ones are written to {args.out} "
                       f"(report.md lists all); {fix}")
    return EXIT_OK
