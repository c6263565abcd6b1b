"""``adaptive-rfpt robots``: the robots available (bundled and example-robot-data)."""

from __future__ import annotations

import sys

from .arguments import subparser
from .exits import EXIT_OK
from .messages import show

#: A floating-base robot's reason for refusal is cut to this many characters.
REASON_WIDTH = 160


def add_parser(subs):
    robots = subparser(subs, "robots", "list the robots: bundled and example-robot-data",
                       "example:\n  adaptive-rfpt robots")
    robots.add_argument("--all", action="store_true",
                        help="load every example-robot-data robot to show its DoF (slow)")
    robots.add_argument("--floating", action="store_true",
                        help="only the floating-base robots, with --fix-base: DoF and the "
                             "gravity load at the neutral pose (slow)")
    robots.add_argument("--markdown", action="store_true",
                        help="print the list as a Markdown table (as in the README)")
    robots.set_defaults(func=command)
    return robots


def _robot_row(name: str) -> tuple[str, str, str]:
    from ..robots import RobotLoadError, load_robot

    try:
        robot = load_robot(name)
    except RobotLoadError as exc:
        reason = str(exc).split("\n")[0]
        if "floating base" in reason:
            return _fixed_base_row(name)
        return "-", "no", reason
    joints = ", ".join(robot.joint_names)
    return str(robot.n), "yes", joints if len(joints) <= 60 else joints[:57] + "..."


def _fixed_base_row(name: str) -> tuple[str, str, str]:
    """A floating-base robot's row: its DoF with ``--fix-base`` and what gravity does
    to its effort limits at the neutral pose."""
    from ..robots import RobotLoadError, load_robot

    try:
        robot = load_robot(name, fix_base=True)
    except RobotLoadError as exc:
        reason = str(exc).splitlines()[0]
        if len(reason) > REASON_WIDTH:
            reason = reason[:REASON_WIDTH - 3] + "..."
        return "-", "no", f"with --fix-base: {reason}"
    return str(robot.n), "--fix-base", gravity_load_text(robot)


def gravity_load_text(robot) -> str:
    """``gravity at neutral: <= 35 % of the effort limits`` or the joints whose
    gravity torque exceeds their limit (to lock)."""
    import numpy as np

    from ..dynamics import RigidBodyDynamics

    torque = np.abs(RigidBodyDynamics(robot).gravity(robot.neutral()))
    effort = np.asarray(robot.effort_limits, dtype=float)
    limited = np.isfinite(effort) & (effort > 0.0)
    if not limited.any():
        return "no effort limits"
    load = np.where(limited, torque / np.where(limited, effort, 1.0), 0.0)
    over = [robot.joint_names[j] for j in np.flatnonzero(load > 1.0)]
    if not over:
        return f"gravity at neutral: <= {100 * load.max():.0f} % of the effort limits"
    shown = ", ".join(over[:3]) + (f", ... ({len(over)} joints)" if len(over) > 3 else "")
    return f"gravity beyond the effort limit of {shown} (lock them)"


def _markdown(rows) -> None:
    show("| robot | DoF | usable | joints / reason / load |")
    show("|---|---:|---|---|")
    for name, dof, usable, detail in rows:
        show(f"| {name} | {dof} | {usable} | {detail} |")


def command(args) -> int:
    from ..robots import BUNDLED, STANDARD_ARMS
    from ..robots.loader import example_robot_data_names, floating_base_robots

    if args.floating:
        rows = [(name, *_fixed_base_row(name)) for name in floating_base_robots()]
        if args.markdown:
            _markdown(rows)
            return EXIT_OK
        width = max(len(r[0]) for r in rows)
        show(f"{'name':<{width}}  DoF  usable             load with --fix-base / reason")
        for name, dof, usable, detail in rows:
            show(f"{name:<{width}}  {dof:>3}  {usable:<17}  {detail}")
        return EXIT_OK

    try:
        others = [n for n in example_robot_data_names() if n not in BUNDLED]
    except Exception as exc:  # noqa: BLE001 - example-robot-data missing or broken
        others = []
        print(f"adaptive-rfpt: warning: example-robot-data unavailable: {exc}", file=sys.stderr)
    checked = [*BUNDLED, *(n for n in STANDARD_ARMS if n in others)]
    if args.all:
        checked += [n for n in others if n not in checked]
    rows = [(name, *_robot_row(name)) for name in checked]
    if args.markdown:
        _markdown(rows)
        return EXIT_OK
    width = max(len(r[0]) for r in rows)
    show(f"{'name':<{width}}  DoF  fixed-base usable  joints (model order) / reason / load")
    for name, dof, usable, detail in rows:
        where = " (bundled)" if name in BUNDLED else ""
        show(f"{name:<{width}}  {dof:>3}  {usable:<17}  {detail}{where}")
    rest = [n for n in others if n not in checked]
    if rest:
        show("\nOther example-robot-data robots (not loaded; `adaptive-rfpt robots --all` "
              "checks each, slowly):")
        line = " "
        for name in rest:
            if len(line) + len(name) + 2 > 88:
                show(line.rstrip(", "))
                line = " "
            line += f" {name},"
        show(line.rstrip(","))
    show("\nUse one with: adaptive-rfpt run --robot NAME (or a URDF path)")
    return EXIT_OK
