"""How fast the adaptation learns: parameter and torque-prediction error over time.

Run:  nice python benchmarks/convergence.py [--controllers A B ...] [--robots ur5 panda]
      [--duration 20] [--times 1 2 5 20] [--torque-times 2 10] [--hold-after 1.0]
      [--seeds 20] [--workers 1] [--figure-dir docs] [--json out.json] [--quick]
      [--set PATH=VALUE ...]

For each robot's built-in scenario (ur5, panda: the controller's model has 1.5x
every mass and inertia, base parameters, the default excitation, RFPT gains of
the arms, 0.1 ms Euler, logged every 10 cycles) and each controller of
``--controllers`` (default ``modified-slotine-li-rfpt`` and, when the registry
has it, ``composite-slotine-li-rfpt``; a name it does not know is skipped with a
note), it prints Markdown tables:

- **targets**: the base-parameter error ``‖Θ^ − Θ‖ / ‖Θ‖`` at ``--times`` [s] (in a
  space that is not a base space, e.g. ``--set parameter_space=log-cholesky``, of the
  base parameters ``K Θ^`` against ``K Θ``: :func:`base_parameter_error`),
  the torque-prediction error (``simulation/diagnostics.py``: ``Z Θ^`` against
  ``Z Θ`` on 200 seeded random states, q uniform in the limits, dq and ddq
  standard normal) at ``--torque-times``, max |e| over the joints after 1 s, the
  smallest eigenvalue of the links' pseudo-inertias ``J(φ^_i)`` over the run (spaces
  with links: the result's ``physical_consistency``) and the run's wall time per
  cycle (with the compilation a fresh process does in its first run, and the
  machine's load: the cost side by side is ``benchmarks/cycle.py``'s);
- **interval excitation** (``--hold-after T``): the same with
  ``trajectory.hold_after = T`` over ``--hold-duration`` s (default 10);
- **seeded model errors** (``--seeds N``): medians (and the worst) over N
  models ``{mass_scale = 1.5, sigma = 0.1, com_sigma = 0.01 m, seed = s}``
  (``robots/perturbation.py``: every link's mass and second moments also off by
  ``1 + N(0, 0.1)``, each centre of mass shifted by ``N(0, (1 cm)²)``), each run
  ``--seed-duration`` s (default 5).

``--set PATH=VALUE`` (repeatable; the command line's ``--set``) changes every run's
scenario, e.g. the sensor model (``--set sensor.q_resolution=1e-5 --set
sensor.dq_noise=1e-3``: the controller sees quantised, noisy measurements and an
estimated acceleration) or friction columns (``--robots ur5-lugre --set
'parameter_space={kind="base", viscous=["elbow_joint"], coulomb=["elbow_joint"]}'``);
the tables then also give the estimates of the friction columns at the end.

It writes the comparison figure of each robot (every controller, and the
held variants, on one chart: ``plotting.plot_convergence_comparison``) to
``--figure-dir/convergence_<robot>.png``. ``--quick`` (the smoke test) runs
0.3 s of the ur5 only, two seeds.
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

DEFAULT_CONTROLLERS = ("modified-slotine-li-rfpt", "composite-slotine-li-rfpt")
#: The seeded model errors of ``--seeds``: the built-ins' 1.5x and a random part.
SEED_PERTURBATION = {"mass_scale": 1.5, "sigma": 0.1, "com_sigma": 0.01}
#: max |e| is taken after this time [s] (the issue's "after 1 s").
TRACKING_AFTER = 1.0


def with_settings(scenario, settings):
    """The scenario with ``(path, value)`` settings applied (the command line's ``--set``)."""
    if not settings:
        return scenario
    from adaptive_rfpt.scenarios import scenario_from_dict
    from adaptive_rfpt.scenarios.paths import set_path

    data = scenario.to_dict()
    for path, value in settings:
        set_path(data, path, value)
    return scenario_from_dict(data, source="--set")


def logged_end(result) -> float:
    """The time the last logged row stands for [s] (a row every ``log_every`` cycles);
    -1 for an empty log."""
    if not len(result.t):
        return -1.0
    return float(result.t[-1]) + (float(result.t[1] - result.t[0]) if len(result.t) > 1
                                  else 0.0)


def parameter_error_at(result, times, space=None) -> list[float | None] | None:
    """The relative parameter error ``‖Θ^ − Θ‖ / ‖Θ‖`` at the logged row nearest each
    of ``times`` [s] (None for a time the run did not reach); None when Θ is unknown.
    With the run's ``space``: the base-parameter error (:func:`base_parameter_error`)."""
    perr = result.parameter_error() if space is None else base_parameter_error(result, space)
    if perr is None:
        return None
    end = logged_end(result)
    return [float(perr[int(np.abs(result.t - t).argmin())]) if t <= end + 1e-9 else None
            for t in times]


def run_one(task: dict) -> dict:
    """One run: its row (plain data) and, when ``task["keep"]``, the result."""
    from adaptive_rfpt.scenarios import get_scenario
    from adaptive_rfpt.simulation import DivergenceError
    from adaptive_rfpt.simulation.diagnostics import torque_prediction_error

    changes: dict = {"controller": task["controller"], "duration": task["duration"]}
    scenario = get_scenario(task["robot"])
    if task.get("hold_after") is not None:
        changes["trajectory"] = dict(scenario.trajectory, hold_after=task["hold_after"])
    if task.get("seed") is not None:
        changes["model"] = {"perturbation": dict(SEED_PERTURBATION, seed=task["seed"])}
    scenario = with_settings(scenario.replace(**changes), task.get("settings"))
    built = scenario.build()
    t0 = time.perf_counter()
    try:
        result = built.run()
    except DivergenceError as exc:
        result = exc.result
    wall = time.perf_counter() - t0
    row = {k: task.get(k) for k in ("robot", "controller", "hold_after", "seed")}
    row.update(status=result.status, wall_s=wall, simulated=float(result.duration))
    row["parameter_error"] = parameter_error_at(result, task["times"],
                                                built.controller.space)
    end = logged_end(result)
    reached = [t for t in task["torque_times"] if t <= end + 1e-9]
    report = torque_prediction_error(result, built.controller.space, times=reached) \
        if reached else None
    errors = dict(zip(reached, report["error"], strict=True)) if report else {}
    row["torque_error"] = [errors.get(t) for t in task["torque_times"]]
    after = result.t >= task.get("tracking_after", TRACKING_AFTER)
    row["max_abs_error"] = float(np.abs(result.e[after]).max()) if after.any() else None
    names = built.controller.space.names
    friction = [i for i, name in enumerate(names) if ".F_v" in name or ".F_c" in name]
    row["friction_estimates"] = {names[i]: float(result.theta_hat[-1, i]) for i in friction} \
        if friction and len(result.t) else None
    links = result.metadata.get("physical_consistency", {}).get("min_eig_J_hat") or {}
    row["min_eig_J_hat"] = min(links.values()) if links else None
    row["us_per_cycle"] = 1e6 * wall / max(1, round(float(result.duration) / scenario.dt))
    if task.get("keep"):
        row["result"] = result
    return row


def base_parameter_error(result, space) -> np.ndarray | None:
    """``‖K (Θ^ − Θ)‖ / ‖K Θ‖`` over the logged rows: in a base space ``K = 1`` (the
    result's own error); in another space (full, log-cholesky: Θ^ has unidentifiable
    directions) ``K`` is the map of the base space over it (``BaseSpace(space)``: the
    same seeded states as a scenario's base space, so the figures compare)."""
    from adaptive_rfpt.dynamics import BaseSpace

    if isinstance(space, BaseSpace) or result.theta_true is None:
        return result.parameter_error()
    K = BaseSpace(space).K
    true = K @ result.theta_true
    return np.linalg.norm((result.theta_hat - result.theta_true) @ K.T, axis=1) \
        / np.linalg.norm(true)


def _percent(x) -> str:
    if x is None or not math.isfinite(x):
        return "–"
    return f"{100 * x:.3g} %" if x >= 1e-4 else f"{100 * x:.2g} %"


def _number(x) -> str:
    return "–" if x is None or not math.isfinite(x) else f"{x:.3g}"


def _times(times) -> str:
    return " / ".join(f"{t:g} s" for t in times)


def targets_table(rows: list[dict], times, torque_times, title: str,
                  after: float = TRACKING_AFTER) -> str:
    lines = [f"### {title}", "",
             f"| robot | controller | base-parameter error at {_times(times)} | torque "
             f"predicted on 200 random states, error at {_times(torque_times)} | max abs e "
             f"after {after:g} s [rad] | min λ_min(J^) of the links | wall µs per cycle "
             "(the run's, kernels' loading included; the cost: cycle.py) | status |",
             "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        perr = " / ".join(_percent(x) for x in r["parameter_error"] or [None] * len(times))
        terr = " / ".join(_percent(x) for x in r["torque_error"])
        lines.append(f"| {r['robot']} | {r['controller']} | {perr} | {terr} | "
                     f"{_number(r['max_abs_error'])} | {_number(r.get('min_eig_J_hat'))} | "
                     f"{_number(r.get('us_per_cycle'))} | {r['status']} |")
    return "\n".join(lines)


def _median(values) -> tuple[float | None, float | None]:
    values = [v for v in values if v is not None and math.isfinite(v)]
    return (float(np.median(values)), float(np.max(values))) if values else (None, None)


def seeds_table(rows: list[dict], times, torque_times, seeds: int,
                after: float = TRACKING_AFTER) -> str:
    lines = [f"### Medians over {seeds} seeded model errors (worst in brackets)", "",
             f"| robot | controller | base-parameter error at {_times(times)} | torque "
             f"error at {_times(torque_times)} | max abs e after {after:g} s [rad] "
             f"| completed |", "|---|---|---|---|---|---|"]
    groups: dict[tuple[str, str], list[dict]] = {}
    for r in rows:
        groups.setdefault((r["robot"], r["controller"]), []).append(r)
    for (robot, controller), group in groups.items():
        cells = []
        for key, count in (("parameter_error", len(times)), ("torque_error", len(torque_times))):
            parts = []
            for i in range(count):
                median, worst = _median([(r[key] or [None] * count)[i] for r in group])
                parts.append(f"{_percent(median)} ({_percent(worst)})")
            cells.append(" / ".join(parts))
        median, worst = _median([r["max_abs_error"] for r in group])
        done = sum(r["status"] == "completed" for r in group)
        lines.append(f"| {robot} | {controller} | {cells[0]} | {cells[1]} | "
                     f"{_number(median)} ({_number(worst)}) | {done} of {len(group)} |")
    return "\n".join(lines)


def write_figures(rows: list[dict], folder: Path) -> list[Path]:
    """The comparison figure of each robot: every kept run on one chart."""
    from adaptive_rfpt.plotting import plot_convergence_comparison, save_figure

    by_robot: dict[str, dict] = {}
    for r in rows:
        if "result" not in r:
            continue
        label = r["controller"] + ("" if r["hold_after"] is None
                                   else f", hold after {r['hold_after']:g} s")
        by_robot.setdefault(r["robot"], {})[label] = r["result"]
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for robot, results in by_robot.items():
        fig = plot_convergence_comparison(results, title=f"{robot}: 1.5x model, base space")
        paths.append(save_figure(fig, folder / f"convergence_{robot}.png"))
    return paths


def known_controllers(names) -> tuple[list[str], list[str]]:
    from adaptive_rfpt.controllers import CONTROLLERS

    return [n for n in names if n in CONTROLLERS], [n for n in names if n not in CONTROLLERS]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    parser.add_argument("--controllers", nargs="+", default=list(DEFAULT_CONTROLLERS))
    parser.add_argument("--robots", nargs="+", default=["ur5", "panda"])
    parser.add_argument("--duration", type=float, default=20.0)
    parser.add_argument("--times", type=float, nargs="+", default=[1.0, 2.0, 5.0, 20.0])
    parser.add_argument("--torque-times", type=float, nargs="+", default=[2.0, 10.0])
    parser.add_argument("--hold-after", type=float, default=None,
                        help="also run the interval excitation held after this time [s]")
    parser.add_argument("--hold-duration", type=float, default=10.0)
    parser.add_argument("--seeds", type=int, default=0, help="seeded model errors (medians)")
    parser.add_argument("--seed-duration", type=float, default=5.0)
    parser.add_argument("--tracking-after", type=float, default=TRACKING_AFTER,
                        help="max |e| after this time [s]")
    parser.add_argument("--workers", type=int, default=1)
    parser.add_argument("--figure-dir", type=Path, default=Path("docs"))
    parser.add_argument("--json", type=Path, default=None, help="write the rows as JSON")
    parser.add_argument("--set", action="append", default=[], metavar="PATH=VALUE",
                        help="a scenario setting for every run (as the command line's)")
    parser.add_argument("--quick", action="store_true",
                        help="0.3 s of the ur5, two seeds (a smoke test)")
    args = parser.parse_args(argv)
    if args.quick:
        args.robots, args.duration, args.times = ["ur5"], 0.3, [0.1, 0.3]
        args.torque_times, args.hold_duration = [0.3], 0.3
        args.hold_after = 0.1 if args.hold_after is None else args.hold_after
        args.seeds, args.seed_duration, args.tracking_after = 2, 0.2, 0.1
    controllers, unknown = known_controllers(args.controllers)
    for name in unknown:
        print(f"note: the controller registry has no {name!r}: skipped")
    if not controllers:
        print("no known controller to run")
        return 2

    from adaptive_rfpt.scenarios.paths import parse_setting

    settings = [parse_setting(text) for text in args.set]
    base = {"times": args.times, "torque_times": args.torque_times,
            "tracking_after": args.tracking_after, "settings": settings}
    tasks = [dict(base, robot=r, controller=c, duration=args.duration, keep=True)
             for r in args.robots for c in controllers]
    if args.hold_after is not None:
        tasks += [dict(base, robot=r, controller=c, duration=args.hold_duration, keep=True,
                       hold_after=args.hold_after,
                       times=[t for t in (1.0, 2.0, 5.0, args.hold_duration)
                              if t <= args.hold_duration] or [args.hold_duration],
                       torque_times=[args.hold_duration])
                  for r in args.robots for c in controllers]
    seed_times = [t for t in args.times if t <= args.seed_duration] or [args.seed_duration]
    seed_torque = sorted({t for t in args.torque_times if t <= args.seed_duration}
                         | {args.seed_duration})
    tasks += [dict(base, robot=r, controller=c, duration=args.seed_duration, seed=s,
                   times=seed_times, torque_times=seed_torque)
              for r in args.robots for c in controllers for s in range(args.seeds)]

    print(f"# convergence: {platform.node()}, {time.strftime('%Y-%m-%d %H:%M')}, "
          f"{len(tasks)} runs, {args.workers} worker(s)"
          + "".join(f", --set {text}" for text in args.set) + "\n")
    t0 = time.perf_counter()
    if args.workers > 1:
        with ProcessPoolExecutor(max_workers=args.workers) as pool:
            rows = list(pool.map(run_one, tasks))
    else:
        rows = [run_one(task) for task in tasks]
    main_rows = [r for r, t in zip(rows, tasks, strict=True)
                 if t.get("seed") is None and t.get("hold_after") is None]
    print(targets_table(main_rows, args.times, args.torque_times,
                        f"Targets: {args.duration:g} s of the built-in scenarios",
                        args.tracking_after))
    if args.hold_after is not None:
        held = [(r, t) for r, t in zip(rows, tasks, strict=True)
                if t.get("hold_after") is not None]
        print()
        print(targets_table([r for r, _ in held], held[0][1]["times"],
                            held[0][1]["torque_times"],
                            f"Interval excitation: hold_after = {args.hold_after:g} s, "
                            f"{args.hold_duration:g} s", args.tracking_after))
    if args.seeds:
        print()
        print(seeds_table([r for r, t in zip(rows, tasks, strict=True)
                           if t.get("seed") is not None], seed_times, seed_torque, args.seeds,
                          args.tracking_after))
    for r in rows:
        if r.get("friction_estimates") and r.get("seed") is None:
            shown = ", ".join(f"{k} = {v:.4g}" for k, v in r["friction_estimates"].items())
            print(f"\nfriction columns at the end, {r['robot']} {r['controller']}: {shown}")
    paths = write_figures(rows, args.figure_dir)
    print(f"\nfigures: {', '.join(str(p) for p in paths)}")
    print(f"total wall time {time.perf_counter() - t0:.0f} s")
    if args.json is not None:
        plain = [{k: v for k, v in r.items() if k != "result"} for r in rows]
        args.json.write_text(json.dumps(plain, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
