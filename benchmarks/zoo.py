"""The example-robot-data zoo: every fixed-base robot under its default settings.

Run:  python benchmarks/zoo.py [--duration 1] [--jobs 1] [--robots ur5 panda ...]
      [--fix-base] [--controller NAME] [--model-error 1.5] [--set PATH=VALUE ...]
      [--times 1 5] [--json zoo.json]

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

``--controller NAME``, ``--model-error X`` (the controller's model has every
mass and inertia times X: ``adaptive-rfpt run --model-error X``) and ``--set
PATH=VALUE`` (repeatable, the command line's) change every robot's scenario.
The table then also gives the relative error of the estimate in the robot's
space, ``‖Θ^ − Θ‖ / ‖Θ‖`` (``benchmarks/convergence.py``: the base
parameters, and the joint columns where there are any), at ``--times`` [s]
and at the end, and the share of cycles the worst joint spent at its effort
limit.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import math
import platform
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np


def _convergence():
    """benchmarks/convergence.py as a module (its parameter error and ``--set``)."""
    if "convergence_benchmark" not in sys.modules:
        spec = importlib.util.spec_from_file_location(
            "convergence_benchmark", Path(__file__).resolve().parent / "convergence.py")
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        sys.modules["convergence_benchmark"] = module
    return sys.modules["convergence_benchmark"]


def measure(name: str, duration: float, fix_base: bool = False, *,
            controller: str | None = None, model_error: float | None = None,
            settings: list | tuple = (), times: list | tuple = ()) -> dict:
    """One robot: its table row (plain data). ``controller``, ``model_error`` (a
    mass scale) and ``settings`` (``(path, value)`` pairs) change its scenario; the
    parameter error is taken at ``times`` [s] and at the end."""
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
        changes: dict = {"duration": duration}
        if controller is not None:
            changes["controller"] = controller
        if model_error is not None:
            changes["model"] = {"mass_scale": model_error}
        scenario = robot_scenario(name, **changes)
        if fix_base:
            scenario = scenario.replace(robot={"name": name, **options})
        scenario = _convergence().with_settings(scenario, list(settings))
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
        row["controller"] = scenario.controller
        row["status"] = result.status
        row["message"] = result.message
        row["simulated"] = float(result.duration)
        row["parameter_error"] = _convergence().parameter_error_at(
            result, [*times, _convergence().logged_end(result)])
        row["max_abs_error"] = float(np.max(result.max_abs_error(transient_time(duration))))
        row["us_per_cycle"] = 1e6 * result.metadata["wall_time"] / max(cycles, 1)
        saturation = result.metadata.get("saturation") or {}
        row["saturated_cycles"] = int(sum(saturation.get("saturated_cycles", [])))
        row["saturated_share"] = max(saturation.get("saturated_cycles") or [0]) / max(cycles, 1)
    except Exception as exc:  # noqa: BLE001 - a robot that fails is a row of the table
        row["status"] = "failed"
        row["message"] = f"{type(exc).__name__}: {exc}"
    return row


def _columns_text(columns: dict[str, int]) -> str:
    return ", ".join(f"{k} {kind}" for kind, k in columns.items()) or "-"


def _error_text(x) -> str:
    return "–" if x is None or not math.isfinite(x) else f"{x:.2g}"


def table(rows: list[dict], duration: float, times: list | tuple = ()) -> str:
    from adaptive_rfpt.plotting import transient_time

    after = transient_time(duration)
    at = " / ".join([f"{t:g} s" for t in times] + ["end"])
    lines = [f"| robot | DoF | base dim | joint columns | max \\|e\\| after {after:g} s | status "
             f"| saturated | Θ^ error at {at} | load [s] | build [s] | µs/cycle |",
             "|---|---:|---:|---|---:|---|---:|---:|---:|---:|---:|"]
    for r in rows:
        if r["status"] == "failed":
            lines.append(f"| {r['robot']} | - | - | - | - | failed: {r['message'][:80]} | - | - "
                         "| - | - | - |")
            continue
        status = r["status"] if r["status"] == "completed" else \
            f"{r['status']} at {r['simulated']:.3g} s"
        errors = " / ".join(_error_text(x) for x in r["parameter_error"] or
                            [None] * (len(times) + 1))
        lines.append(f"| {r['robot']} | {r['n']} | {r['dim']} | "
                     f"{_columns_text(r['joint_columns'])} | {r['max_abs_error']:.2g} | "
                     f"{status} | {100 * r['saturated_share']:.3g} % | {errors} | "
                     f"{r['load_s']:.2f} | {r['build_s']:.2f} | {r['us_per_cycle']:.0f} |")
    return "\n".join(lines)


def main(argv=None) -> int:
    from adaptive_rfpt.robots import fixed_base_robots
    from adaptive_rfpt.scenarios.paths import parse_setting

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=1.0, help="simulated time [s]")
    parser.add_argument("--jobs", type=int, default=1, help="robots run at a time")
    parser.add_argument("--robots", nargs="*", help="these robots only")
    parser.add_argument("--fix-base", action="store_true",
                        help="the floating-base robots, their root welded to the world")
    parser.add_argument("--controller", help="every robot's controller (default: the preset's)")
    parser.add_argument("--model-error", type=float, metavar="FACTOR",
                        help="the controller's model: every mass and inertia times FACTOR")
    parser.add_argument("--set", action="append", default=[], metavar="PATH=VALUE",
                        help="a scenario setting for every robot (as the command line's)")
    parser.add_argument("--times", type=float, nargs="*", default=[],
                        help="also the parameter error at these times [s]")
    parser.add_argument("--json", help="also write the rows to this JSON file")
    args = parser.parse_args(argv)
    if args.robots:
        names = args.robots
    elif args.fix_base:
        from adaptive_rfpt.robots.loader import example_robot_data_names

        names = [n for n in example_robot_data_names() if n not in fixed_base_robots()]
    else:
        names = fixed_base_robots()
    options = {"controller": args.controller, "model_error": args.model_error,
               "settings": [parse_setting(text) for text in args.set], "times": args.times}
    measure("double_pendulum", 0.01, **options)  # compile or load the kernels once, untimed
    start = time.perf_counter()
    with ProcessPoolExecutor(max_workers=args.jobs) as pool:
        futures = [pool.submit(measure, name, args.duration, args.fix_base, **options)
                   for name in names]
        rows = [future.result() for future in futures]
    changes = "".join(f", {text}" for text in (
        [f"--controller {args.controller}"] if args.controller else []) + (
        [f"--model-error {args.model_error:g}"] if args.model_error is not None else []) + [
        f"--set {text}" for text in args.set])
    print(f"{len(names)} robots, {args.duration:g} s each, {args.jobs} at a time, "
          f"{time.perf_counter() - start:.0f} s; {platform.processor() or platform.machine()}, "
          f"Python {platform.python_version()}{changes}\n")
    print(table(rows, args.duration, args.times))
    bad = [r for r in rows if r["status"] != "completed"
           or not r.get("max_abs_error", np.nan) < 1e-2]
    for r in bad:
        print(f"\n{r['robot']}: {r['status']} {r.get('message', '')}")
    if args.json:
        with open(args.json, "w") as handle:
            json.dump(rows, handle, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
