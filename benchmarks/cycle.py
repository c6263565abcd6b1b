"""Cost of one control cycle next to the Pinocchio calls it cannot avoid (issue 7).

Run:  python benchmarks/cycle.py [--repeats 5] [--cycles 2000] [--long]
      [--skip-scenario] [--skip-memory] [--skip-scaling] [--robots a,b,...]

Prints, as Markdown tables:

1. For each controller on the cart-beam-hamper (paper space), ur5 and panda
   (base space): microseconds per cycle of the controller (``step`` and
   ``update``), the plant (forward dynamics, integration step and divergence
   test, as in ``simulate``), logging (one full row), their sum, the trajectory
   and the whole ``simulate`` loop; the *floor*, the raw Pinocchio calls that
   one cycle needs (the ``computeJointTorqueRegressor`` calls of the space's
   regressors and ABA), timed in the same run; and the ratio full/floor.
2. ``paper-nominal-rfpt`` (20 s at δt = 1e-4): wall time and real-time factor.
3. Peak memory (VmHWM) of 20 s runs with full logging and with a 1 ms
   interval, and (``--long``, takes minutes) of a 600 s run with a 1 ms
   interval, each in a fresh subprocess.
4. DoF scaling: the modified Slotine-Li + RFPT controller in the base space
   on robots from 2 to 19 joints.

Times are medians over ``--repeats`` runs of ``--cycles`` closed-loop cycles
(each repeat a fresh closed loop from the same start), with the best repeat
in brackets (on a loaded machine the best is the steadier figure). Each
repeat times the loop, ``simulate`` and the floor back to back. The floor's call
counts per cycle (``R``: regressor on the model, ``R0``: on its gravity-free
copy, ``Rg``: R(q, 0, 0), ``ABA``) are in :func:`floor_calls`.
"""

from __future__ import annotations

import argparse
import datetime
import json
import platform
import statistics
import subprocess
import sys
import time

import numpy as np
import pinocchio as pin

from adaptive_rfpt.controllers import make_controller
from adaptive_rfpt.dynamics import RigidBodyDynamics, make_parameter_space
from adaptive_rfpt.dynamics.parameter_spaces import (
    BaseSpace,
    FullSpace,
    LinearSpace,
    SplitGravitySpace,
)
from adaptive_rfpt.robots import load_robot
from adaptive_rfpt.robots.perturbation import perturbed
from adaptive_rfpt.scenarios import PAPER_GAINS, get_scenario, run_scenario
from adaptive_rfpt.simulation import Plant, simulate
from adaptive_rfpt.simulation.integrators import explicit_euler
from adaptive_rfpt.simulation.loop import _Log
from adaptive_rfpt.trajectories import SumOfSines

CONTROLLER_NAMES = (
    "computed-torque",
    "rfpt",
    "slotine-li",
    "modified-slotine-li",
    "modified-slotine-li-rfpt",
)
#: Controllers the fast path of ``simulate`` covers (Slotine-Li structure with
#: Gram-Schmidt tuning; see adaptive_rfpt/simulation/_fast_loop.py).
FAST_CONTROLLERS = ("modified-slotine-li", "modified-slotine-li-rfpt")
#: Robots of the DoF-scaling table. Not xarm7: with the paper gains its
#: modified Slotine-Li + RFPT run diverges within 11 ms (its last link has
#: H_77 = 1.4e-4 kg m²), so there is no cycle to time.
SCALING_ROBOTS = (
    "double_pendulum",
    "cart_beam_hamper",
    "ur3",
    "ur5",
    "ur10",
    "panda",
    "talos_arm",
    "z1",
    "baxter",
)


# -- the closed loops that are timed -------------------------------------------------------


def cart_beam_hamper_setup(controller: str):
    """The paper scenario's objects (paper space, the paper's approximate model)."""
    built = get_scenario("paper-nominal-rfpt").replace(controller=controller).build()
    return built.plant, built.controller, built.trajectory


def arm_setup(robot_name: str, controller: str, space_name: str = "base"):
    """An arm tracking small sines around a pose inside its limits; the
    controller's model has masses × 1.2, its Θ^_0 is that model's in
    ``space_name``. Paper gains, but ``K_D`` at most ``1000 H_ii`` per joint so
    that explicit Euler at δt = 1e-4 stays stable on light links."""
    robot = load_robot(robot_name)
    plant_dyn = RigidBodyDynamics(robot)
    model_dyn = RigidBodyDynamics(perturbed(robot, mass_scale=1.2))
    space = make_parameter_space(space_name, model_dyn)
    phi = model_dyn.inertial_parameters()
    theta0 = space.from_parent(phi) if isinstance(space, BaseSpace) else phi
    n = plant_dyn.n
    lower, upper = robot.lower_limits, robot.upper_limits
    limited = np.isfinite(lower) & np.isfinite(upper) & (upper - lower > 1.0)
    center = np.where(limited, 0.5 * (lower + upper), pin.neutral(robot.model))
    gains = dict(PAPER_GAINS)
    gains["K_D"] = np.minimum(100.0, 1000.0 * np.diag(plant_dyn.inertia(center)))
    ctrl = make_controller(controller, space, theta0, **_gains_for(controller, gains))
    i = np.arange(n)
    amplitudes = np.stack([0.2 + 0.02 * i, 0.05 + 0.01 * i], axis=1)
    frequencies = np.stack([0.5 + 0.13 * i, 1.7 + 0.29 * i], axis=1)
    traj = SumOfSines(amplitudes, frequencies, offsets=center)
    return Plant(plant_dyn), ctrl, traj


def _gains_for(controller: str, gains: dict) -> dict:
    import inspect

    from adaptive_rfpt.controllers import CONTROLLERS

    accepted = set(inspect.signature(CONTROLLERS[controller]).parameters)
    return {k: v for k, v in gains.items() if k in accepted}


def timed_loop(plant, controller, trajectory, cycles: int, dt: float = 1e-4) -> dict:
    """One closed loop of ``cycles`` cycles with each part timed [µs per cycle].

    The same calls in the same order as ``simulate`` with full logging.
    """
    clock = time.perf_counter
    n = plant.n
    qN, dqN, _ = trajectory(0.0)
    q, dq, z = np.array(qN, dtype=float), np.array(dqN, dtype=float), plant.initial_state()
    controller.reset(dt)
    log = _Log(cycles, 1, n, controller.theta.size)
    t_traj = t_ctrl = t_plant = t_log = 0.0
    for k in range(cycles):
        t = k * dt
        c0 = clock()
        qN, dqN, ddqN = trajectory(t)
        c1 = clock()
        out = controller.step(q, dq, qN, dqN, ddqN)
        tau = out.tau
        c2 = clock()
        ddq, force, dz = plant.acceleration(t, q, dq, z, tau)
        c3 = clock()
        controller.update(ddq)
        c4 = clock()
        sig = out.signals
        log.record(
            k,
            t,
            {
                "q": q,
                "dq": dq,
                "ddq": ddq,
                "qN": qN,
                "dqN": dqN,
                "ddqN": ddqN,
                "e": sig.e,
                "S": sig.S,
                "tau": tau,
                "ddq_des": sig.ddq_des,
                "a": out.a,
                "friction": force,
            },
            out.theta,
        )
        c5 = clock()
        q, dq, z = explicit_euler(plant, t, dt, q, dq, z, tau, ddq, dz)
        if not (
            np.abs(q).max() <= 1e4 and np.abs(dq).max() <= 1e4 and np.isfinite(z).all()
        ):  # the loop's divergence test
            raise RuntimeError(f"benchmark run diverged at t = {t}")
        c6 = clock()
        t_traj += c1 - c0
        t_ctrl += (c2 - c1) + (c4 - c3)
        t_plant += (c3 - c2) + (c6 - c5)
        t_log += c5 - c4
    scale = 1e6 / cycles
    return {
        "traj": t_traj * scale,
        "ctrl": t_ctrl * scale,
        "plant": t_plant * scale,
        "log": t_log * scale,
    }


def simulate_per_cycle(plant, controller, trajectory, cycles: int, dt: float = 1e-4,
                       fast: bool = False) -> float:
    """``simulate`` itself (trajectory, loop overhead and all) [µs per cycle];
    ``fast``: the compiled fast path (numba), else the NumPy loop."""
    start = time.perf_counter()
    result = simulate(plant, controller, trajectory, duration=cycles * dt, dt=dt, fast=fast)
    assert result.metadata["fast"] is fast
    return 1e6 * (time.perf_counter() - start) / cycles


def clock_overhead_us(samples: int = 100000) -> float:
    """Cost of one ``perf_counter`` pair [µs], subtracted from each timed part."""
    clock = time.perf_counter
    start = clock()
    for _ in range(samples):
        clock()
        clock()
    return 1e6 * (clock() - start) / samples / 2


# -- the floor ------------------------------------------------------------------------------


def floor_calls(space, controller_name: str) -> dict[str, int]:
    """Raw Pinocchio calls one cycle needs: the regressors of the torque and the
    tuning in ``space``, plus the plant's ABA.

    Torque: Slotine-Li ``Y(q, dq, v, a)`` (two R calls, the second on the
    gravity-free model: polarization) or computed torque ``Z(q, dq, a)`` (one);
    the Lyapunov law reuses Y; the geometric law needs ``Z(q, dq, ddq_n)``.
    In a split-gravity space each R is an R0 plus the shared ``Rg = R(q, 0, 0)``
    (one per cycle, same q).
    """
    torque_y = controller_name in ("slotine-li", "modified-slotine-li", "modified-slotine-li-rfpt")
    tuning_z = controller_name in ("modified-slotine-li", "modified-slotine-li-rfpt")
    root = space
    while isinstance(root, (BaseSpace, LinearSpace)):
        root = root.parent
    calls = {"R": 0, "R0": 0, "Rg": 0, "ABA": 1}
    if isinstance(root, SplitGravitySpace):
        calls["R0"] = (2 if torque_y else 1) + (1 if tuning_z else 0)
        calls["Rg"] = 1
    elif isinstance(root, FullSpace):
        if torque_y:
            calls["R"] += 1
            calls["R0"] += 1
        else:
            calls["R"] += 1
        if tuning_z:
            calls["R"] += 1
    else:
        raise TypeError(f"no Pinocchio floor for {type(root).__name__}")
    return calls


def floor_cycle(plant_dyn: RigidBodyDynamics, calls: dict[str, int]):
    """A function making the raw calls of :func:`floor_calls` at a fixed state, and
    the same loop with no-op steps (its overhead, subtracted)."""
    model = plant_dyn.model
    data = model.createData()
    model0 = model.copy()
    model0.gravity.linear = np.zeros(3)
    data0 = model0.createData()
    rng = np.random.default_rng(0)
    n = model.nv
    q = pin.neutral(model) + 0.1 * rng.standard_normal(n)
    dq, a, tau = rng.standard_normal(n), rng.standard_normal(n), rng.standard_normal(n)
    zero = np.zeros(n)
    regressor, aba = pin.computeJointTorqueRegressor, pin.aba
    steps = (
        [lambda: regressor(model, data, q, dq, a)] * calls["R"]
        + [lambda: regressor(model0, data0, q, dq, a)] * calls["R0"]
        + [lambda: regressor(model, data, q, zero, zero)] * calls["Rg"]
        + [lambda: aba(model, data, q, dq, tau)] * calls["ABA"]
    )
    no_ops = [lambda: None] * len(steps)

    def cycle():
        for s in steps:
            s()

    def empty():
        for s in no_ops:
            s()

    return cycle, empty


def per_call_us(fn, calls: int) -> float:
    """Mean time of one call over ``calls`` calls [µs]."""
    start = time.perf_counter()
    for _ in range(calls):
        fn()
    return 1e6 * (time.perf_counter() - start) / calls


# -- measurements ---------------------------------------------------------------------------


def measure(setup, controller_name: str, repeats: int, cycles: int, fast: bool = False) -> dict:
    """Medians (and bests) over ``repeats`` of the timed parts, the simulate loop
    and the floor for one setup; each repeat times all three back to back, so
    that they share the machine's load of the moment."""
    overhead = clock_overhead_us()
    plant, ctrl, traj = setup()  # every run starts with controller.reset: reusable
    calls = floor_calls(ctrl.space, controller_name)
    cycle, empty = floor_cycle(plant.dynamics, calls)
    parts, loops, floors, fasts = [], [], [], []
    fast = fast and controller_name in FAST_CONTROLLERS
    if fast:
        simulate_per_cycle(plant, ctrl, traj, 10, fast=True)  # compile or load the kernels
    for _ in range(repeats):
        p = timed_loop(plant, ctrl, traj, cycles)
        # Each part holds one or two perf_counter pairs of overhead.
        p["traj"] -= overhead
        p["ctrl"] -= 2 * overhead
        p["plant"] -= 2 * overhead
        p["log"] -= overhead
        p["full"] = p["ctrl"] + p["plant"] + p["log"]
        parts.append(p)
        loops.append(simulate_per_cycle(plant, ctrl, traj, cycles))
        if fast:
            fasts.append(simulate_per_cycle(plant, ctrl, traj, cycles, fast=True))
        floors.append(per_call_us(cycle, 5 * cycles) - per_call_us(empty, 5 * cycles))
    row = {key: statistics.median(p[key] for p in parts) for key in parts[0]}
    row["full_best"] = min(p["full"] for p in parts)
    row["loop"] = statistics.median(loops)
    row["floor"] = statistics.median(floors)
    row["floor_best"] = min(floors)
    row["calls"] = calls
    row["ratio"] = row["full"] / row["floor"]
    row["ratio_best"] = row["full_best"] / row["floor_best"]
    if fast:
        row["fast"] = statistics.median(fasts)
        row["fast_best"] = min(fasts)
        row["fast_ratio"] = row["fast"] / row["floor"]
        row["fast_ratio_best"] = row["fast_best"] / row["floor_best"]
    row["dim"] = ctrl.space.dim
    row["n"] = plant.n
    return row


def controller_table(repeats: int, cycles: int, fast: bool = False,
                     controllers=CONTROLLER_NAMES, robots=("cart_beam_hamper", "ur5", "panda"),
                     ) -> list[dict]:
    rows = []
    cases = [
        ("cart_beam_hamper", "paper", lambda c: lambda: cart_beam_hamper_setup(c)),
        ("ur5", "base", lambda c: lambda: arm_setup("ur5", c)),
        ("panda", "base", lambda c: lambda: arm_setup("panda", c)),
    ]
    for robot, space, make in cases:
        if robot not in robots:
            continue
        for controller in controllers:
            row = measure(make(controller), controller, repeats, cycles, fast)
            row.update(robot=robot, space=space, controller=controller)
            rows.append(row)
            print(f"  {robot:17s} {controller:25s} full {row['full']:6.1f} µs", file=sys.stderr)
    return rows


def scaling_table(robots, repeats: int, cycles: int) -> list[dict]:
    rows = []
    controller = "modified-slotine-li-rfpt"
    for robot in robots:
        try:
            row = measure(lambda r=robot: arm_setup(r, controller), controller, repeats, cycles)
        except RuntimeError as exc:  # a diverging run has no cycle time
            print(f"  {robot}: {exc}", file=sys.stderr)
            continue
        row.update(robot=robot, space="base", controller=controller)
        rows.append(row)
        print(f"  {robot:17s} n={row['n']:2d} full {row['full']:6.1f} µs", file=sys.stderr)
    return rows


def scenario_wall_time(fast: bool = False) -> dict:
    result = run_scenario("paper-nominal-rfpt", fast=fast)
    meta = result.metadata
    assert meta["fast"] is fast
    return {"wall_time": meta["wall_time"], "real_time_factor": meta["real_time_factor"]}


#: Timed in a fresh process: the numba import, the first fast run (compiling the
#: kernels into an empty cache, or loading them from it) and a second run.
JIT_CHILD = """
import json, time
t0 = time.perf_counter()
import numba  # noqa: F401
t1 = time.perf_counter()
from adaptive_rfpt.scenarios import run_scenario
t2 = time.perf_counter()
run_scenario("paper-nominal-rfpt", duration=1e-3, fast=True)
t3 = time.perf_counter()
run_scenario("paper-nominal-rfpt", duration=1e-3, fast=True)
t4 = time.perf_counter()
print(json.dumps({"numba_import": t1 - t0, "first_run": t3 - t2, "second_run": t4 - t3}))
"""


def jit_times() -> dict:
    """Fresh processes with an empty numba cache (compile) and then the filled one (load)."""
    import os
    import tempfile

    out = {}
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        for label in ("compile", "cached"):
            text = subprocess.run([sys.executable, "-c", JIT_CHILD], env=env, check=True,
                                  capture_output=True, text=True).stdout
            out[label] = json.loads(text)
    return out


MEMORY_CHILD = """
import json, sys
from adaptive_rfpt.scenarios import run_scenario

def hwm_kb():
    for line in open("/proc/self/status"):
        if line.startswith("VmHWM:"):
            return int(line.split()[1])

def rss_kb():
    for line in open("/proc/self/status"):
        if line.startswith("VmRSS:"):
            return int(line.split()[1])

import adaptive_rfpt.simulation, pinocchio  # noqa: F401 (imports before the baseline)
before = rss_kb()
duration, log_every = float(sys.argv[1]), int(sys.argv[2])
r = run_scenario("paper-nominal-rfpt", duration=duration, log_every=log_every)
names = ("t", "theta_hat", *adaptive_rfpt.simulation.JOINT_ARRAYS)
logged = sum(getattr(r, k).nbytes for k in names)
print(json.dumps({"rows": len(r.t), "log_MB": logged / 1e6, "rss_before_MB": before / 1024,
                  "peak_MB": hwm_kb() / 1024, "wall_time": r.metadata["wall_time"]}))
"""


def memory_run(duration: float, log_every: int) -> dict:
    out = subprocess.run(
        [sys.executable, "-c", MEMORY_CHILD, str(duration), str(log_every)],
        check=True,
        capture_output=True,
        text=True,
    )
    row = json.loads(out.stdout.strip().splitlines()[-1])
    row.update(duration=duration, log_every=log_every)
    return row


# -- output ---------------------------------------------------------------------------------


def machine() -> str:
    model = platform.processor() or "unknown CPU"
    try:
        for line in subprocess.run(["lscpu"], capture_output=True, text=True).stdout.splitlines():
            if line.startswith("Model name:"):
                model = line.split(":", 1)[1].strip()
    except OSError:
        pass
    import os

    python = platform.python_version()
    return f"{model}, {os.cpu_count()} cores, Python {python}, pin {pin.__version__}"


def print_rows(rows: list[dict]) -> None:
    print(
        "| robot (space, dim) | controller | controller µs | plant µs | logging µs "
        "| full µs (best) | floor µs (best; calls) | full/floor (best) | trajectory µs "
        "| simulate µs |"
    )
    print("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    for r in rows:
        calls = " ".join(f"{v}{k}" for k, v in r["calls"].items() if v)
        print(
            f"| {r['robot']} ({r['space']}, {r['dim']}) | {r['controller']} "
            f"| {r['ctrl']:.1f} | {r['plant']:.1f} | {r['log']:.1f} "
            f"| {r['full']:.1f} ({r['full_best']:.1f}) "
            f"| {r['floor']:.1f} ({r['floor_best']:.1f}; {calls}) "
            f"| {r['ratio']:.1f} ({r['ratio_best']:.1f}) | {r['traj']:.1f} | {r['loop']:.1f} |"
        )
    print()


def print_fast_rows(rows: list[dict]) -> None:
    print("| robot (space, dim) | controller | floor µs (best) | NumPy simulate µs "
          "| fast simulate µs (best) | fast/floor (best) |")
    print("|---|---|---:|---:|---:|---:|")
    for r in rows:
        if "fast" not in r:
            continue
        print(
            f"| {r['robot']} ({r['space']}, {r['dim']}) | {r['controller']} "
            f"| {r['floor']:.1f} ({r['floor_best']:.1f}) | {r['loop']:.1f} "
            f"| {r['fast']:.1f} ({r['fast_best']:.1f}) "
            f"| {r['fast_ratio']:.1f} ({r['fast_ratio_best']:.1f}) |"
        )
    print()


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--cycles", type=int, default=2000)
    parser.add_argument("--long", action="store_true", help="also the 600 s memory run")
    parser.add_argument("--skip-scenario", action="store_true")
    parser.add_argument("--skip-memory", action="store_true")
    parser.add_argument("--skip-scaling", action="store_true")
    parser.add_argument("--robots", default=",".join(SCALING_ROBOTS))
    parser.add_argument("--json", help="also write all numbers to this file")
    parser.add_argument("--fast", action="store_true",
                        help="also the compiled fast path (numba): simulate µs, ratio, JIT times")
    parser.add_argument("--controllers", default=",".join(CONTROLLER_NAMES))
    parser.add_argument("--table-robots", default="cart_beam_hamper,ur5,panda")
    args = parser.parse_args(argv)

    report: dict = {"date": datetime.date.today().isoformat(), "machine": machine()}
    print(f"# Control-cycle benchmark, {report['date']}\n\nMachine: {report['machine']}\n")

    rows = controller_table(args.repeats, args.cycles, args.fast,
                            [c for c in args.controllers.split(",") if c],
                            [r for r in args.table_robots.split(",") if r])
    report["controllers"] = rows
    print_rows(rows)
    if args.fast:
        print_fast_rows(rows)
        report["jit"] = jit_times()
        for label, times in report["jit"].items():
            print(f"numba, fresh process, {label}: import {times['numba_import']:.2f} s, "
                  f"first fast run {times['first_run']:.2f} s, second {times['second_run']:.3f} s")
        print()

    if not args.skip_scenario:
        for fast in (False, True) if args.fast else (False,):
            report["scenario_fast" if fast else "scenario"] = s = scenario_wall_time(fast)
            print(
                f"\npaper-nominal-rfpt{' (fast path)' if fast else ''}, 20 s at δt = 1e-4 "
                f"(2e5 cycles): wall {s['wall_time']:.2f} s, "
                f"real-time factor {s['real_time_factor']:.2f}\n"
            )

    if not args.skip_memory:
        runs = [(20.0, 1), (20.0, 10)] + ([(600.0, 10)] if args.long else [])
        report["memory"] = [memory_run(d, e) for d, e in runs]
        print(
            "| run (paper-nominal-rfpt) | rows | logged MB | RSS before run MB | peak MB | wall s |"
        )
        print("|---|---:|---:|---:|---:|---:|")
        for m in report["memory"]:
            print(
                f"| {m['duration']:g} s, log every {m['log_every']} | {m['rows']} "
                f"| {m['log_MB']:.1f} | {m['rss_before_MB']:.0f} | {m['peak_MB']:.0f} "
                f"| {m['wall_time']:.1f} |"
            )
        print()

    if not args.skip_scaling:
        robots = [r for r in args.robots.split(",") if r]
        scaling = scaling_table(robots, args.repeats, args.cycles)
        report["scaling"] = scaling
        print(
            "| robot | n | base dim | full µs (best) | floor µs (best) | full/floor (best) "
            "| simulate µs |"
        )
        print("|---|---:|---:|---:|---:|---:|---:|")
        for r in scaling:
            print(
                f"| {r['robot']} | {r['n']} | {r['dim']} | {r['full']:.1f} ({r['full_best']:.1f}) "
                f"| {r['floor']:.1f} ({r['floor_best']:.1f}) "
                f"| {r['ratio']:.1f} ({r['ratio_best']:.1f}) | {r['loop']:.1f} |"
            )

    if args.json:
        with open(args.json, "w") as handle:
            json.dump(report, handle, indent=1, default=str)


if __name__ == "__main__":
    main()
