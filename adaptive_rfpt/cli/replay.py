"""``adaptive-rfpt replay``: a saved result in Meshcat, as an offline HTML file or live."""

from __future__ import annotations

import argparse
import warnings
from pathlib import Path

from .arguments import MAX_RESULT_ROWS, port, positive_float, robot_argument, subparser
from .errors import CLIError, OutputError
from .exits import EXIT_OK
from .messages import oserror_text, print_warnings, say


def add_parser(subs):
    replay = subparser(
        subs, "replay", "replay a saved result in Meshcat: an offline HTML file, or live",
        "examples:\n  adaptive-rfpt replay runs/paper-lugre-rfpt/result.npz --html lugre.html\n"
        "  adaptive-rfpt replay runs/paper-lugre-rfpt/result.npz --live --speed 0.5 --loop\n\n"
        "without --live it writes replay.html next to the result (or --html OUT)")
    replay.add_argument("result", metavar="RESULT.npz")
    replay.add_argument("--live", action="store_true", help="play in a live Meshcat viewer")
    replay.add_argument("--html", metavar="OUT", help="write the replay to this HTML file")
    replay.add_argument("--zmq-url", metavar="URL",
                        help="use the running Meshcat server at URL (implies --live)")
    replay.add_argument("--speed", type=replay_speed, metavar="X",
                        help=f"live replay speed factor in [{MIN_SPEED:g}, {MAX_SPEED:g}] "
                             "(default 1, implies --live)")
    replay.add_argument("--loop", action="store_true", help="repeat the live replay")
    replay.add_argument("--port", type=port, metavar="PORT",
                        help="web port (1-65535) of the live viewer started here (implies "
                             "--live)")
    replay.add_argument("--fps", type=positive_float, metavar="F",
                        help="frames per second of simulated time in the HTML replay "
                             "(default 30)")
    replay.add_argument("--no-ghost", action="store_true",
                        help="hide the translucent robot following the nominal motion")
    replay.add_argument("--robot", help="show the motion on this robot (name or URDF path) "
                                        "instead of the one in the result's metadata; its "
                                        "joints must be the result's")
    replay.add_argument("--package-path", action="append", metavar="DIR",
                        help="folder that the robot's package:// meshes are searched in "
                             "(repeatable; adds to the folders the result's run used)")
    replay.add_argument("--quiet", "-q", action="store_true")
    replay.set_defaults(func=command)
    return replay


#: How long a live replay waits for a browser to show its page [s].
BROWSER_WAIT = 600.0
#: The speed factors of a live replay: beyond them a replay takes hours or shows
#: nothing but its last frame.
MIN_SPEED, MAX_SPEED = 1e-3, 1e3


def replay_speed(text: str) -> float:
    """A ``--speed`` value: a number in ``[MIN_SPEED, MAX_SPEED]``."""
    value = positive_float(text)
    if not MIN_SPEED <= value <= MAX_SPEED:
        raise argparse.ArgumentTypeError(f"must be between {MIN_SPEED:g} and {MAX_SPEED:g}, "
                                         f"got {text}")
    return value


def default_html_path(result_path: Path) -> Path:
    stem = result_path.name.removesuffix(".npz")
    name = "replay.html" if stem == "result" else f"{stem}.replay.html"
    return result_path.with_name(name)


def _robot(args, result, visualization):
    """The robot to show: ``--robot``'s, or the result's own (with ``--package-path``)."""
    from ..robots import load_robot

    folders = [str(Path(p).expanduser().resolve()) for p in args.package_path or ()]
    if getattr(args, "robot", None) is not None:
        robot = load_robot(robot_argument(args.robot),  # RobotLoadError -> exit 2
                           package_path=folders or None)
    else:
        spec = result.metadata.get("robot")
        if not isinstance(spec, dict):
            return _no_spec() if folders else None  # the replay says what is missing
        if folders:
            spec = dict(spec, package_path=[*folders, *(spec.get("package_path") or [])])
        robot = load_robot(spec)  # here, so that its warnings are printed
    try:
        visualization.robot_for_result(result, robot)
    except ValueError as exc:  # the joints do not match
        raise CLIError(str(exc)) from None
    return robot


def _no_spec():
    raise CLIError("--package-path: the result does not say which robot it logged; give "
                   "--robot NAME too")


def command(args) -> int:
    from ..simulation import SimulationResult

    result = SimulationResult.load(args.result, max_rows=MAX_RESULT_ROWS)  # -> exit 2
    live = (args.live or args.zmq_url is not None or args.speed is not None or args.loop
            or args.port is not None)
    if live and args.html is not None:
        given = [option for option, on in (("--live", args.live), ("--speed", args.speed),
                                           ("--loop", args.loop), ("--port", args.port),
                                           ("--zmq-url", args.zmq_url)) if on]
        raise CLIError(f"--html writes an offline file, {' '.join(given)} a live replay: "
                       "give one of them (two commands for both)")
    if args.zmq_url is not None and args.port is not None:
        raise CLIError("--port applies to a Meshcat server started here, not to --zmq-url")
    try:
        from .. import visualization
    except ImportError as exc:
        raise CLIError(f"replays need the visualization package (Meshcat): {exc}") from None
    with warnings.catch_warnings(record=True) as caught:  # meshes not found, ...
        warnings.simplefilter("always")
        robot = _robot(args, result, visualization)
    print_warnings(caught)
    if args.fps is not None:
        visualization.check_frames(result.t, args.fps)  # too many frames -> exit 2
    if args.html is not None or not live:
        path = Path(args.html) if args.html else default_html_path(Path(args.result))
        options = {} if args.fps is None else {"fps": args.fps}
        if robot is not None:
            options["robot"] = robot
        try:
            visualization.write_replay_html(result, path, ghost=not args.no_ghost, **options)
        except OSError as exc:
            raise OutputError(f"could not write {path}: {oserror_text(exc)}") from None
        say(args, f"wrote {path} (open it in a browser; works offline)")
    if live:
        def show_url(url: str) -> None:
            say(args, f"open {url} in a browser within {BROWSER_WAIT:g} s; the replay "
                      "starts when it is shown (Ctrl-C ends it)")

        try:
            visualization.play_live(result, robot=robot, zmq_url=args.zmq_url,
                                    speed=args.speed or 1.0, loop=args.loop,
                                    ghost=not args.no_ghost,
                                    open_url_callback=show_url, wait_for_browser=True,
                                    browser_timeout=BROWSER_WAIT, web_port=args.port)
        except visualization.ViewerError as exc:
            raise CLIError(str(exc)) from None
    return EXIT_OK
