"""The paced loop against its targets: ur5 and panda at 1 kHz, p99.9 latency
(read -> send) <= 200 µs, fewer than 1 deadline miss per 100 000 cycles, tracking
as in ``adaptive-rfpt run``; with the normal scheduling and with a real-time
priority, one CPU and locked memory; with and without the live view.

Run:  python benchmarks/realtime.py [--duration 30] [--rate 1000] [--robots ur5 panda]
          [--configs default rt rt+view rt+view-thread] [--priority 80] [--cpu 1]
          [--view-robots ur5] [--calls 2000]

Each row drives a robot's built-in scenario against a MuJoCo robot at
wall-clock pace (:class:`~adaptive_rfpt.realtime.RealtimeLoop`, as
``adaptive-rfpt realtime`` does) in one configuration:

* ``default``: the normal policy, any CPU, sleep then a 200 µs spin;
* ``rt``: ``SCHED_FIFO`` at ``--priority``, on ``--cpu``, memory locked
  (needs root or CAP_SYS_NICE);
* ``rt+view``: ``rt`` with the live Meshcat view in its own process (30 Hz, a
  server on 127.0.0.1; no browser needs to be open: the server acknowledges
  every frame);
* ``rt+view-thread``: the same viewer in a thread of the loop's process;
* ``rt+spin-only``: ``rt`` without sleeping (a core busy the whole run).

The view rows run for ``--view-robots`` only. Then the same scenario is
simulated as ``run`` does it (Pinocchio plant, exact acceleration) for the
tracking column. The tables print side by side in one run, with the machine
and its load average before and after every row: the timing depends on the
load, so a loaded machine shows what the loop does under load, not the
targets. Last, each call of a cycle is timed alone (``--calls`` times, at the
scenario's start state, not paced) to say where a cycle's time goes.
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import time

import numpy as np

from adaptive_rfpt.controllers import AccelerationEstimator
from adaptive_rfpt.controllers.acceleration_estimate import estimate_acceleration
from adaptive_rfpt.realtime import RealtimeLoop
from adaptive_rfpt.realtime.mujoco_robot import MuJoCoRobot
from adaptive_rfpt.realtime.runner import all_finite
from adaptive_rfpt.realtime.scheduling import Scheduling
from adaptive_rfpt.realtime.state_buffer import StateBuffer, publish_state
from adaptive_rfpt.realtime.view import LiveView
from adaptive_rfpt.scenarios import get_scenario
from adaptive_rfpt.simulation.plant import saturate
from adaptive_rfpt.trajectories import sines_motion

#: Targets of the loop.
P999_TARGET_US = 200.0
MISSES_PER_100K_TARGET = 1.0
CONFIGS = ("default", "rt", "rt+view", "rt+view-thread", "rt+spin-only")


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


def _robot(built, period: float) -> MuJoCoRobot:
    robot = MuJoCoRobot(built.robot, period)
    qN, dqN, _ = built.trajectory(0.0)
    robot.reset(qN, dqN)
    return robot


def measure(name: str, config: str, duration: float, rate: float, priority: int,
            cpu: int) -> dict:
    built = get_scenario(name).build()
    period = 1.0 / rate
    options: dict = {}
    if config.startswith("rt"):
        options["scheduling"] = Scheduling(priority, cpu)
    if config == "rt+spin-only":
        options["spin"] = math.inf
    if "view" in config:
        framing = np.array([built.trajectory(t)[0] for t in np.linspace(0.0, duration, 50)])
        options["view"] = LiveView.meshcat(built.robot, framing,
                                           thread=config.endswith("thread"))
    loop = RealtimeLoop(_robot(built, period), built.controller, built.trajectory,
                        period=period, torque_limit=built.plant.torque_limit, **options)
    before = load()
    run = loop.run(duration)
    transient = min(1.0, duration / 2)
    timing = run.timing()
    timing.update(robot=name, config=config, load=f"{before} -> {load()}",
                  paced=float(np.max(np.abs(run.result.e[run.result.t >= transient]))),
                  view=run.result.metadata.get("view"))
    return timing


def simulated_error(name: str, duration: float, rate: float) -> float:
    simulated = get_scenario(name).replace(duration=duration, dt=1.0 / rate).build().run()
    return float(np.max(np.abs(simulated.e[simulated.t >= min(1.0, duration / 2)])))


def _median_us(call, repeats: int) -> float:
    clock = time.perf_counter
    times = np.empty(repeats)
    for i in range(repeats):
        start = clock()
        call()
        times[i] = clock() - start
    return 1e6 * float(np.median(times))


def call_times(name: str, rate: float, repeats: int) -> dict:
    """Median µs of each call of a cycle, timed alone at the start state."""
    built = get_scenario(name).build()
    c, n, period = built.controller, built.robot.n, 1.0 / rate
    c.reset(period)
    robot = _robot(built, period)
    q, dq = np.zeros(n), np.zeros(n)
    qN, dqN, ddqN = np.zeros(n), np.zeros(n), np.zeros(n)
    sent, saturated = np.zeros(n), np.zeros(n, dtype=np.int64)
    limit = built.plant.torque_limit
    sines, offsets, hold = built.trajectory.kernel_data
    estimator = AccelerationEstimator()
    robot.start()
    robot.read(q, dq)
    estimator.reset(period, dq, first_sample=True)
    sines_motion(sines, offsets, hold, 0.0, qN, dqN, ddqN)
    tau = c.command(q, dq, qN, dqN, ddqN)  # the controller's own array, refilled by command
    c.update(estimator.estimate, sent)
    buffer = StateBuffer(n)
    calls = {
        "read (MuJoCo, on time)": lambda: robot.read(q, dq),
        "estimate": lambda: estimate_acceleration(estimator.settings, estimator.state,
                                                  estimator.joints, estimator.estimate, dq,
                                                  estimator.all_valid),
        "reference": lambda: sines_motion(sines, offsets, hold, 0.0, qN, dqN, ddqN),
        "finite + clip": lambda: (all_finite(tau), limit is None
                                  or saturate(limit, tau, sent, saturated)),
        "send (MuJoCo, 10 steps)": lambda: robot.send(sent),
        "view write": lambda: publish_state(buffer.block, 0.0, q, qN),
        "clock": time.perf_counter,
    }
    for call in calls.values():  # load every compiled kernel
        for _ in range(30):
            call()
    robot.start()  # reads from here on are on time: no catching up
    times = {label: _median_us(call, repeats) for label, call in calls.items()}
    # The controller's two calls, in their order (update needs the cycle's command).
    clock, command, update = time.perf_counter, np.empty(repeats), np.empty(repeats)
    for i in range(repeats + 30):
        start = clock()
        c.command(q, dq, qN, dqN, ddqN)
        middle = clock()
        c.update(estimator.estimate, sent)
        end = clock()
        if i >= 30:
            command[i - 30], update[i - 30] = middle - start, end - middle
    times["command (step)"] = 1e6 * float(np.median(command))
    times["update"] = 1e6 * float(np.median(update))
    slowest = np.sort(update)[-max(repeats // 10, 1):]  # the safeguard's cycles, 1 in 10
    times["update, slowest 10 % (safeguard)"] = 1e6 * float(np.median(slowest))
    return times


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=30.0, help="seconds per row")
    parser.add_argument("--rate", type=float, default=1000.0, help="control rate [Hz]")
    parser.add_argument("--robots", nargs="+", default=["ur5", "panda"])
    parser.add_argument("--configs", nargs="+", choices=CONFIGS,
                        default=["default", "rt", "rt+view", "rt+view-thread"])
    parser.add_argument("--view-robots", nargs="+", default=["ur5"],
                        help="robots of the view rows")
    parser.add_argument("--priority", type=int, default=80, help="SCHED_FIFO priority of rt")
    parser.add_argument("--cpu", type=int, default=max(os.sched_getaffinity(0)),
                        help="CPU of rt (default the last one)")
    parser.add_argument("--calls", type=int, default=2000, help="repeats of each call timed")
    args = parser.parse_args()
    Scheduling(args.priority, args.cpu).check()  # a refused priority: say so before anything
    print(f"machine: {cpu_model()}, {os.cpu_count()} cores, {platform.platform()}, "
          f"Python {platform.python_version()}")
    print(f"load average (1, 5, 15 min) before: {load()}")
    rows, start = [], time.perf_counter()
    for name in args.robots:
        for config in args.configs:
            if "view" in config and name not in args.view_robots:
                continue
            rows.append(measure(name, config, args.duration, args.rate, args.priority,
                                args.cpu))
    reference = {name: simulated_error(name, args.duration, args.rate) for name in args.robots}
    print(f"load average after: {load()} ({time.perf_counter() - start:.0f} s)\n")
    print(f"{args.rate:g} Hz, {args.duration:g} s per row; rt = SCHED_FIFO {args.priority}, "
          f"cpu {args.cpu}, memory locked; targets: p99.9 latency <= {P999_TARGET_US:g} µs, "
          f"< {MISSES_PER_100K_TARGET:g} miss per 100 000 cycles\n")
    print("| robot | config | load before -> after | latency p50 / p99 / p99.9 / max [µs] | "
          "period p99.9 / max [µs] | misses per 100k | compute p50 / p99.9 [µs] | "
          "send p50 / p99.9 [µs] | max abs(e) after transient: paced / run [rad] | view "
          "frames | targets met |")
    print("|---|---|---|---|---|---:|---|---|---|---:|---|")
    for r in rows:
        lat, per, parts = r["latency_us"], r["period_us"], r["parts_us"]
        per_100k = 1e5 * r["deadline_misses"] / max(r["cycles"], 1)
        met = lat["p999"] <= P999_TARGET_US and per_100k < MISSES_PER_100K_TARGET
        view = r["view"]
        frames = "" if view is None else (f"{view['frames']}" + (f" ({view['error']})"
                                                                 if view["error"] else ""))
        print(f"| {r['robot']} | {r['config']} | {r['load']} | {lat['p50']:.0f} / "
              f"{lat['p99']:.0f} / {lat['p999']:.0f} / {lat['max']:.0f} | {per['p999']:.0f} / "
              f"{per['max']:.0f} | {per_100k:.4g} | {parts['compute']['p50']:.0f} / "
              f"{parts['compute']['p999']:.0f} | {parts['send']['p50']:.0f} / "
              f"{parts['send']['p999']:.0f} | {r['paced']:.2e} / {reference[r['robot']]:.2e} | "
              f"{frames} | {'yes' if met else 'no'} |")
    times = {name: call_times(name, args.rate, args.calls) for name in args.robots}
    print(f"\nEach call of a cycle alone, median of {args.calls} [µs] (normal scheduling):\n")
    print("| call | " + " | ".join(args.robots) + " |")
    print("|---|" + "---:|" * len(args.robots))
    for label in times[args.robots[0]]:
        print(f"| {label} | " + " | ".join(f"{times[name][label]:.1f}" for name in args.robots)
              + " |")


if __name__ == "__main__":
    main()
