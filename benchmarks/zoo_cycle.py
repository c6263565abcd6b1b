"""The control cycle of every zoo robot next to its floor, and how it scales with n and p.

Run:  python benchmarks/zoo_cycle.py [--repeats 5] [--duration S]
      [--robots ur5 tiago ...] [--plot docs/zoo_cycle.png] [--json zoo_cycle.json]

For each robot of ``robots.fixed_base_robots()`` (31 with example-robot-data
5.0) this builds what ``adaptive-rfpt run --robot NAME`` runs
(:func:`adaptive_rfpt.scenarios.robot_scenario`: modified Slotine-Li + RFPT,
the base space, the inertia safeguard every 10 cycles, the default
excitation, its logging) and, ``--repeats`` times, runs it for
``--duration`` simulated seconds (default: 1 s up to 10 joints, 0.2 s up to
40, else 0.05 s; the simulation's wall time per cycle, from the result) and
times its *floor* right after (the raw Pinocchio calls that configuration
makes per cycle, timed alone at a fixed state: :func:`cycle.floor_calls`,
:func:`cycle.floor_per_cycle`), so that both share the machine's load of the
moment. It prints a Markdown table (robot, n, base
dimension p, µs per cycle, floor µs, ratio: medians over the repeats, the
best repeat in brackets) and writes a log-log plot of µs per cycle (and the
floor) against n and against p.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
import warnings
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from cycle import floor_calls, floor_per_cycle, machine  # noqa: E402


def measure(name: str, repeats: int, duration: float) -> dict:
    """One robot's row: medians and bests of the run's µs per cycle and of its floor."""
    from adaptive_rfpt.scenarios import robot_scenario
    from adaptive_rfpt.simulation import DivergenceError

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the URDF friction notes of some robots
        built = robot_scenario(name, duration=duration).build()
    ctrl = built.controller
    row = {"robot": name, "n": built.plant.n, "dim": ctrl.space.dim, "status": "completed"}
    loops, floors = [], []
    floor_cycles = 3000 if row["n"] <= 10 else 1000 if row["n"] <= 40 else 300
    for _ in range(repeats):
        try:
            result = built.run()
        except DivergenceError as exc:
            result = exc.result
            row["status"] = result.status
        cycles = int(round(result.t[-1] / result.dt)) + 1 if len(result.t) else 0
        loops.append(1e6 * result.metadata["wall_time"] / max(cycles, 1))
        floors.append(floor_per_cycle(built.plant.dynamics, floor_calls(ctrl), floor_cycles))
    row.update(loop=statistics.median(loops), loop_best=min(loops),
               floor=statistics.median(floors), floor_best=min(floors),
               calls=floor_calls(ctrl))
    row["ratio"] = row["loop"] / row["floor"]
    row["ratio_best"] = row["loop_best"] / row["floor_best"]
    return row


def default_duration(name: str) -> float:
    """Simulated seconds per repeat: enough cycles that the run's one-off costs (the
    first safeguard check loads its kernel) do not show in the µs per cycle."""
    from adaptive_rfpt.robots import load_robot

    n = load_robot(name).model.nv
    return 1.0 if n <= 10 else 0.2 if n <= 40 else 0.05


def table(rows: list[dict]) -> str:
    lines = ["| robot | n | p | µs per cycle (best) | floor µs (best) | ratio (best) |",
             "|---|---:|---:|---:|---:|---:|"]
    for r in rows:
        status = "" if r["status"] == "completed" else f" ({r['status']})"
        lines.append(f"| {r['robot']}{status} | {r['n']} | {r['dim']} "
                     f"| {r['loop']:.0f} ({r['loop_best']:.0f}) "
                     f"| {r['floor']:.0f} ({r['floor_best']:.0f}) "
                     f"| {r['ratio']:.2f} ({r['ratio_best']:.2f}) |")
    return "\n".join(lines)


def plot(rows: list[dict], path: Path) -> None:
    """µs per cycle and the floor against n and against p, log-log (two panels)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 4), sharey=True)
    loop = np.array([r["loop"] for r in rows])
    floor = np.array([r["floor"] for r in rows])
    for ax, key, label in ((axes[0], "n", "joints n"), (axes[1], "dim", "base dimension p")):
        x = np.array([r[key] for r in rows], dtype=float)
        ax.loglog(x, loop, "o", label="µs per cycle (adaptive-rfpt run defaults)")
        ax.loglog(x, floor, "x", color="gray", label="floor (its Pinocchio calls)")
        ax.loglog(x, 2.0 * floor, "_", color="red", markersize=10, label="2 × floor")
        big = [(r, xi, yi) for r, xi, yi in zip(rows, x, loop, strict=True) if r["n"] >= 30]
        for m, (r, xi, yi) in enumerate(big):
            ax.annotate(r["robot"], (xi, yi), fontsize=7, textcoords="offset points",
                        xytext=(-60, 6) if m % 2 else (4, -10))
        ax.set_xlabel(label)
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_ylabel("µs per control cycle")
    axes[0].legend(fontsize=8)
    fig.suptitle(f"Control cycle of the {len(rows)} zoo robots (median of repeats)")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None) -> None:
    from adaptive_rfpt.robots import fixed_base_robots

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--duration", type=float, help="simulated s per repeat (default: "
                        "1 s up to 10 joints, 0.2 s up to 40, else 0.05 s)")
    parser.add_argument("--robots", nargs="*", help="these robots only")
    parser.add_argument("--plot", default="docs/zoo_cycle.png", help="the PNG to write")
    parser.add_argument("--json", help="also write the rows to this JSON file")
    args = parser.parse_args(argv)
    names = args.robots or fixed_base_robots()
    measure("double_pendulum", 1, 0.01)  # compile or load the kernels, untimed
    start = time.perf_counter()
    rows = []
    for name in names:
        rows.append(measure(name, args.repeats, args.duration or default_duration(name)))
        r = rows[-1]
        print(f"  {name:26s} n={r['n']:3d} p={r['dim']:4d} {r['loop']:8.0f} µs "
              f"floor {r['floor']:7.0f} ({r['ratio']:.2f}×)", file=sys.stderr)
    rows.sort(key=lambda r: (r["n"], r["dim"], r["robot"]))
    print(f"# The zoo's control cycle, {time.strftime('%Y-%m-%d')}\n\nMachine: {machine()}; "
          f"{len(rows)} robots, {args.repeats} repeats each, "
          f"{time.perf_counter() - start:.0f} s\n")
    print(table(rows))
    worst = max(rows, key=lambda r: r["ratio"])
    print(f"\nWorst ratio: {worst['robot']} {worst['ratio']:.2f}× (median)")
    if args.plot:
        plot(rows, Path(args.plot))
        print(f"Plot: {args.plot}")
    if args.json:
        with open(args.json, "w") as handle:
            json.dump(rows, handle, indent=1)


if __name__ == "__main__":
    main()
