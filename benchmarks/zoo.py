"""The example-robot-data zoo: every fixed-base robot under its default settings.

Run:  python benchmarks/zoo.py [--duration 1] [--jobs 1] [--robots ur5 panda ...]
      [--fix-base] [--json zoo.json]

For each robot of ``robots.fixed_base_robots()`` (31 with example-robot-data
5.0) this runs what ``adaptive-rfpt run --robot NAME --duration D`` runs
(:func:`adaptive_rfpt.scenarios.robot_scenario`: the plant's own model, the
automatic space — base, with rotor-armature columns where the URDF has
armature —, modified Slotine-Li + RFPT, the arm gains, the inertia safeguard,
saturation at the effort limits, the default excitation, starting on it) and
prints a Markdown table: DoF, the base dimension, the joint columns, max |e|
after the transient (the first 10 % of runs shorter than 4 s) over the joints,
the status, the time of the first load of the robot and of building its
scenario (a second load, the base space, the relative K_D, the excitation) [s]
and the simulation's µs per control cycle (its wall time over its cycles,
logging every cycle). Each robot runs in a fresh worker process
(``--jobs`` at a time; 1 keeps the timings clean), after one warm-up run that
fills the kernel cache. ``--fix-base`` runs the floating-base robots instead,
their root welded to the world (``adaptive-rfpt run --robot NAME --fix-base``).
"""

from __future__ import annotations

import argparse
import json
import platform
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np


def measure(name: str, duration: float, fix_base: bool = False) -> dict:
    """One robot: its table row (plain data)."""
    from adaptive_rfpt.dynamics.joint_columns import joint_column_counts
    from adaptive_rfpt.plotting import transient_time
    from adaptive_rfpt.robots import load_robot
    from adaptive_rfpt.scenarios import robot_scenario
    from adaptive_rfpt.simulation import DivergenceError

    row: dict = {"robot": name}
    try:
        t0 = time.perf_counter()
        options = {"fix_base": True} if fix_base else {}
        load_robot(name, **options)  # the first load reads the files (and imports e-r-d)
        row["load_s"] = time.perf_counter() - t0
        t0 = time.perf_counter()
        scenario = robot_scenario(name, duration=duration)
        if fix_base:
            scenario = scenario.replace(robot={"name": name, **options})
        built = scenario.build()
        row["build_s"] = time.perf_counter() - t0
        space = built.controller.space
        row["n"], row["dim"] = built.robot.n, space.dim
        row["joint_columns"] = joint_column_counts(space.joint_columns)
        row["locked"] = list(built.robot.spec.get("lock_joints", []))
        try:
            result = built.run()
        except DivergenceError as exc:
            result = exc.result
        cycles = int(round(result.duration / result.dt)) + 1 if len(result.t) else 0
        row["status"] = result.status
        row["message"] = result.message
        row["max_abs_error"] = float(np.max(result.max_abs_error(transient_time(duration))))
        row["us_per_cycle"] = 1e6 * result.metadata["wall_time"] / max(cycles, 1)
        saturation = result.metadata.get("saturation") or {}
        row["saturated_cycles"] = int(sum(saturation.get("saturated_cycles", [])))
    except Exception as exc:  # noqa: BLE001 - a robot that fails is a row of the table
        row["status"] = "failed"
        row["message"] = f"{type(exc).__name__}: {exc}"
    return row


def _columns_text(columns: dict[str, int]) -> str:
    return ", ".join(f"{k} {kind}" for kind, k in columns.items()) or "-"


def table(rows: list[dict], duration: float) -> str:
    from adaptive_rfpt.plotting import transient_time

    after = transient_time(duration)
    lines = [f"| robot | DoF | base dim | joint columns | max \\|e\\| after {after:g} s | status "
             "| load [s] | build [s] | µs/cycle |",
             "|---|---:|---:|---|---:|---|---:|---:|---:|"]
    for r in rows:
        if r["status"] == "failed":
            lines.append(f"| {r['robot']} | - | - | - | - | failed: {r['message'][:80]} | - | - "
                         "| - |")
            continue
        lines.append(f"| {r['robot']} | {r['n']} | {r['dim']} | "
                     f"{_columns_text(r['joint_columns'])} | {r['max_abs_error']:.2g} | "
                     f"{r['status']} | {r['load_s']:.2f} | {r['build_s']:.2f} | "
                     f"{r['us_per_cycle']:.0f} |")
    return "\n".join(lines)


def main() -> None:
    from adaptive_rfpt.robots import fixed_base_robots

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=1.0, help="simulated time [s]")
    parser.add_argument("--jobs", type=int, default=1, help="robots run at a time")
    parser.add_argument("--robots", nargs="*", help="these robots only")
    parser.add_argument("--fix-base", action="store_true",
                        help="the floating-base robots, their root welded to the world")
    parser.add_argument("--json", help="also write the rows to this JSON file")
    args = parser.parse_args()
    if args.robots:
        names = args.robots
    elif args.fix_base:
        from adaptive_rfpt.robots.loader import example_robot_data_names

        names = [n for n in example_robot_data_names() if n not in fixed_base_robots()]
    else:
        names = fixed_base_robots()
    measure("double_pendulum", 0.01)  # compile or load the kernels once, untimed
    start = time.perf_counter()
    with ProcessPoolExecutor(max_workers=args.jobs) as pool:
        rows = list(pool.map(measure, names, [args.duration] * len(names),
                             [args.fix_base] * len(names)))
    print(f"{len(names)} robots, {args.duration:g} s each, {args.jobs} at a time, "
          f"{time.perf_counter() - start:.0f} s; {platform.processor() or platform.machine()}, "
          f"Python {platform.python_version()}\n")
    print(table(rows, args.duration))
    bad = [r for r in rows if r["status"] != "completed"
           or not r.get("max_abs_error", np.nan) < 1e-2]
    for r in bad:
        print(f"\n{r['robot']}: {r['status']} {r.get('message', '')}")
    if args.json:
        with open(args.json, "w") as handle:
            json.dump(rows, handle, indent=1)


if __name__ == "__main__":
    main()
