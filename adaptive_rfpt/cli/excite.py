"""``adaptive-rfpt excite``: design a Fourier-series excitation for identification
(docs/method.md §17; :mod:`adaptive_rfpt.identification.excitation`)."""

from __future__ import annotations

import argparse
import warnings

from .arguments import positive_float, robot_argument, subparser, whole_number
from .errors import CLIError
from .exits import EXIT_OK
from .messages import print_warnings, say
from .overrides import parse_joints


def add_parser(subs) -> argparse.ArgumentParser:
    from ..identification import defaults as d
    p = subparser(
        subs, "excite", "design an excitation trajectory for identification",
        "examples:\n"
        "  adaptive-rfpt excite --robot ur5 --out traj.toml\n"
        "  adaptive-rfpt excite --robot panda --out traj.toml --harmonics 4 --objective logdet\n\n"
        "A scenario runs it with trajectory = {type = \"fourier\", file = \"traj.toml\"}.\n"
        "The motion stays inside the URDF's position limits (with the default\n"
        "excitation's margins), 80 % of its velocity limits, an acceleration limit and,\n"
        "with the nominal model, 80 % of its effort limits.")
    p.add_argument("--robot", required=True, type=robot_argument,
                   help="bundled or example-robot-data name, or URDF path")
    p.add_argument("--out", required=True, metavar="FILE.toml", help="the trajectory file")
    p.add_argument("--duration", type=positive_float, default=d.EXCITATION_DURATION, metavar="S",
                   help=f"length of the log it is for [s] (default {d.EXCITATION_DURATION:g})")
    p.add_argument("--harmonics", type=whole_number(1, 20), default=d.EXCITATION_HARMONICS,
                   help=f"harmonics per joint (default {d.EXCITATION_HARMONICS})")
    p.add_argument("--base-frequency", type=positive_float, default=d.EXCITATION_BASE_FREQUENCY,
                   metavar="HZ",
                   help=f"base frequency [Hz] (default {d.EXCITATION_BASE_FREQUENCY:g})")
    p.add_argument("--objective", choices=list(d.OBJECTIVES), default=d.OBJECTIVES[0],
                   help="minimise the condition number (default) or maximise the "
                        "log-determinant of the stacked base regressor")
    p.add_argument("--max-acceleration", type=positive_float, default=d.DEFAULT_ACCELERATION,
                   metavar="A", help=f"acceleration limit [rad/s^2] (default "
                                     f"{d.DEFAULT_ACCELERATION:g}; URDFs have none)")
    p.add_argument("--friction-columns", type=parse_joints, default="all", metavar="JOINTS",
                   help="friction columns of the base space (default all, as identify)")
    p.add_argument("--starts", type=whole_number(1, 50), default=d.EXCITATION_STARTS,
                   help=f"seeded starts of the search (default {d.EXCITATION_STARTS})")
    p.add_argument("--iterations", type=whole_number(1, 10000), default=d.EXCITATION_ITERATIONS,
                   help=f"optimiser iterations per start (default {d.EXCITATION_ITERATIONS})")
    p.add_argument("--seed", type=whole_number(0), default=0, help="seed of the starts")
    p.add_argument("--quiet", "-q", action="store_true",
                   help="print nothing but warnings and errors")
    p.set_defaults(func=command)
    return p


def command(args) -> int:
    from ..identification.excitation import (
        ExcitationSettings,
        design_excitation,
        write_excitation,
    )
    from ..robots import load_robot

    if not str(args.out).lower().endswith(".toml"):
        raise CLIError(f"--out {args.out}: give a .toml file name")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        robot = load_robot(args.robot)
    print_warnings(caught)
    settings = ExcitationSettings(duration=args.duration, harmonics=args.harmonics,
                                  base_frequency=args.base_frequency, objective=args.objective,
                                  acceleration=args.max_acceleration, starts=args.starts,
                                  seed=args.seed, iterations=args.iterations)
    exc = design_excitation(robot, settings, friction=args.friction_columns)
    try:
        write_excitation(exc, args.out, robot.name)
    except OSError as exc_:
        raise CLIError(f"cannot write {args.out}: {exc_}") from None
    say(args, f"{robot.name}: condition number {exc.condition:.4g} (the default excitation: "
              f"{exc.default_condition:.4g}, {exc.default_condition / exc.condition:.3g} times "
              "higher)")
    say(args, "largest share of a limit: " + ", ".join(f"{k} {v:.2f}"
                                                      for k, v in exc.limit_use.items()))
    say(args, f"wrote {args.out}")
    return EXIT_OK
