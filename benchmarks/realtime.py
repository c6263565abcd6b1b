"""The paced loop against its targets: ur5 and panda at 1 kHz, p99.9 latency
(read -> send) <= 200 µs, fewer than 1 deadline miss per 100 000 cycles, tracking
as in ``adaptive-rfpt run``.

Run:  python benchmarks/realtime.py [--duration 60] [--rate 1000] [--robots ur5 panda]

Each robot's built-in scenario drives a MuJoCo robot at wall-clock pace
(:class:`~adaptive_rfpt.realtime.RealtimeLoop`, as ``adaptive-rfpt realtime``
does), then the same scenario is simulated as ``run`` does it (Pinocchio plant,
exact acceleration) for the tracking column. Prints one Markdown table, with
the machine and its load average before and after: the timing depends on them,
so a loaded machine shows what the loop does under load, not the targets.
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import numpy as np

from adaptive_rfpt.realtime import RealtimeLoop
from adaptive_rfpt.realtime.mujoco_robot import MuJoCoRobot
from adaptive_rfpt.scenarios import get_scenario

#: Targets of the loop.
P999_TARGET_US = 200.0
MISSES_PER_100K_TARGET = 1.0


def cpu_model() -> str:
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def load() -> str:
    return " ".join(f"{x:.2f}" for x in os.getloadavg()) if hasattr(os, "getloadavg") else "?"


def measure(name: str, duration: float, rate: float) -> dict:
    scenario = get_scenario(name)
    built = scenario.build()
    period = 1.0 / rate
    robot = MuJoCoRobot(built.robot, period)
    qN, dqN, _ = built.trajectory(0.0)
    robot.reset(qN, dqN)
    loop = RealtimeLoop(robot, built.controller, built.trajectory, period=period,
                        torque_limit=built.plant.torque_limit)
    run = loop.run(duration)
    transient = min(1.0, duration / 2)
    paced = float(np.max(np.abs(run.result.e[run.result.t >= transient])))
    simulated = scenario.replace(duration=duration, dt=period).build().run()
    reference = float(np.max(np.abs(simulated.e[simulated.t >= transient])))
    timing = run.timing()
    timing.update(robot=name, paced=paced, simulated=reference, transient=transient)
    return timing


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=60.0, help="seconds per robot")
    parser.add_argument("--rate", type=float, default=1000.0, help="control rate [Hz]")
    parser.add_argument("--robots", nargs="+", default=["ur5", "panda"])
    args = parser.parse_args()
    print(f"machine: {cpu_model()}, {os.cpu_count()} cores, {platform.platform()}, "
          f"Python {platform.python_version()}")
    print(f"load average (1, 5, 15 min) before: {load()}")
    rows = []
    start = time.perf_counter()
    for name in args.robots:
        rows.append(measure(name, args.duration, args.rate))
    print(f"load average after: {load()} ({time.perf_counter() - start:.0f} s)\n")
    print(f"{args.rate:g} Hz, {args.duration:g} s per robot; targets: p99.9 latency <= "
          f"{P999_TARGET_US:g} µs, < {MISSES_PER_100K_TARGET:g} miss per 100 000 cycles\n")
    print("| robot | cycles | latency p50 / p99 / p99.9 / max [µs] | period p50 / p99.9 / max "
          "[µs] | deadline misses (per 100k) | max abs(e) after transient: paced / run [rad] "
          "| targets met |")
    print("|---|---:|---|---|---:|---|---|")
    for r in rows:
        lat, per = r["latency_us"], r["period_us"]
        per_100k = 1e5 * r["deadline_misses"] / max(r["cycles"], 1)
        met = lat["p999"] <= P999_TARGET_US and per_100k < MISSES_PER_100K_TARGET
        print(f"| {r['robot']} | {r['cycles']} | {lat['p50']:.0f} / {lat['p99']:.0f} / "
              f"{lat['p999']:.0f} / {lat['max']:.0f} | {per['p50']:.0f} / {per['p999']:.0f} / "
              f"{per['max']:.0f} | {r['deadline_misses']} ({per_100k:.3g}) | "
              f"{r['paced']:.2e} / {r['simulated']:.2e} | {'yes' if met else 'no'} |")


if __name__ == "__main__":
    main()
