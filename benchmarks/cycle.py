"""Cost of one control cycle next to the Pinocchio calls it cannot avoid.

Run:  python benchmarks/cycle.py [--repeats 7] [--cycles 3000] [--long]
      [--skip-features] [--skip-physical] [--skip-composite] [--skip-gs-memory]
      [--skip-cli] [--skip-memory] [--skip-scaling] [--skip-compile]

Prints, as Markdown tables:

1. Every controller on the cart-beam-hamper (paper space), ur5 and panda (base
   space), logging every cycle: microseconds per cycle of the whole loop (the
   :class:`~adaptive_rfpt.simulation.ClosedLoop` that ``simulate`` runs, with
   a full :class:`~adaptive_rfpt.simulation.CycleLog`), its *floor* (the raw
   Pinocchio calls that configuration makes per cycle, timed at a fixed state
   in the same repeats) and the ratio.
2. The modified Slotine-Li + RFPT with one feature switched on at a time: the
   inertia safeguard, the sensor model, LuGre friction, full gain matrices;
   and what the safeguard adds to the same run without it.
3. From the command line: ``adaptive-rfpt run`` of ``paper-nominal-rfpt`` and
   of the ``ur5`` and ``panda`` built-ins (the simulation's wall time per
   cycle from the result next to the floor, and the whole command's time).
4. Peak memory (VmHWM) of fresh processes: 20 s of paper-nominal-rfpt with
   full logging and with a 1 ms interval, (``--long``) 600 s with a 1 ms
   interval, and what importing numba and loading the kernels cost.
5. DoF scaling: modified Slotine-Li + RFPT in the base space, 2 to 19 joints.
6. Compilation: a fresh process with an empty numba cache, then with the
   filled one.
7. (docs/method.md §16) ur5 and panda: each law in the log-cholesky space (the
   modified Slotine-Li with and without RFPT, the natural law with and without, the
   composite law + RFPT, docs/method.md §18)
   next to the same law unguarded in the base space (for the natural law: the
   Lyapunov law it preconditions), alternating in the same repeats.
8. (docs/method.md §18) The composite law + RFPT next to the modified Slotine-Li
   + RFPT, alternating in the same repeats, base space: ur5, panda and
   (``--composite-robots``) bigger robots such as tiago (dim 310), with its
   default memory and without (``history = 0``).
9. (docs/method.md §8) The modified Slotine-Li + RFPT with the Gram-Schmidt law's
   memory of data (``history`` 16 and 4) next to the same law without it,
   alternating in the same repeats of at least 10000 cycles, base space, the
   robots of ``--composite-robots``.

Times are medians over ``--repeats`` repeats of ``--cycles`` cycles (each
repeat a fresh start), best repeat in brackets; each repeat times the loop
and the floor back to back, so that both share the machine's load of the
moment. The call counts of a floor are in :func:`floor_calls`.
"""

from __future__ import annotations

import argparse
import datetime
import inspect
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

from adaptive_rfpt.controllers import (
    CONTROLLERS,
    CompositeTuning,
    GeometricTuning,
    InertiaSafeguard,
    RFPTDeformation,
    make_controller,
)
from adaptive_rfpt.controllers.adaptive import TUNE_RESPONSE, TUNE_SLOTINE_LI
from adaptive_rfpt.disturbances import LuGreFriction
from adaptive_rfpt.dynamics import RigidBodyDynamics, make_parameter_space
from adaptive_rfpt.dynamics.parameter_spaces import BaseSpace
from adaptive_rfpt.robots import load_robot
from adaptive_rfpt.robots.perturbation import perturbed
from adaptive_rfpt.scenarios import PAPER_GAINS, get_scenario
from adaptive_rfpt.simulation import ClosedLoop, CycleLog, Plant, SensorModel
from adaptive_rfpt.trajectories import SumOfSines

#: Controllers of the first table; the natural laws run only in the log-cholesky
#: space and have their own table (PHYSICAL_PAIRS).
CONTROLLER_NAMES = tuple(name for name in CONTROLLERS if not name.startswith("natural"))
#: Robots of the DoF-scaling table. Not xarm7: with the paper gains its
#: modified Slotine-Li + RFPT run diverges within 11 ms (its last link has
#: H_77 = 1.4e-4 kg m²), so there is no cycle to time.
SCALING_ROBOTS = ("double_pendulum", "cart_beam_hamper", "ur3", "ur5", "ur10", "panda",
                  "talos_arm", "z1", "baxter")
FEATURES = ("none", "safeguard", "sensor", "lugre", "full gains")
PAPER_CONTROLLER = "modified-slotine-li-rfpt"


# -- the closed loops that are timed -------------------------------------------------------


def _gains_for(controller: str, gains: dict) -> dict:
    accepted = set(inspect.signature(CONTROLLERS[controller]).parameters)
    return {k: v for k, v in gains.items() if k in accepted}


def cart_beam_hamper_setup(controller: str, feature: str = "none"):
    """The paper scenario's objects (paper space, the paper's approximate model)."""
    scenario = get_scenario("paper-nominal-rfpt").replace(controller=controller,
                                                          initial_state="reference")
    if feature == "full gains":
        scenario = scenario.replace(gains=dict(scenario.gains, K_D=[[100.0, 5.0, 0.0],
                                                                   [5.0, 80.0, 0.0],
                                                                   [0.0, 0.0, 90.0]],
                                               Lambda=[[10.0, 1.0, 0.0], [1.0, 8.0, 0.5],
                                                       [0.0, 0.5, 6.0]]))
    built = scenario.build()
    plant, ctrl, traj = built.plant, built.controller, built.trajectory
    if feature == "lugre":
        plant = Plant(plant.dynamics, friction=[LuGreFriction([0])])
    return _with_feature(plant, ctrl, traj, feature)


def arm_setup(robot_name: str, controller: str, feature: str = "none",
              space_name: str = "base"):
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
    kd = np.minimum(100.0, 1000.0 * np.diag(plant_dyn.inertia(center)))
    gains["K_D"] = kd
    if feature == "full gains":
        off = 0.05 * np.sqrt(np.outer(kd, kd))
        gains["K_D"] = np.diag(kd) + off - np.diag(np.diag(off))
        gains["Lambda"] = 10.0 * np.eye(n) + 0.5 * (np.eye(n, k=1) + np.eye(n, k=-1))
    ctrl = make_controller(controller, space, theta0, **_gains_for(controller, gains))
    i = np.arange(n)
    amplitudes = np.stack([0.2 + 0.02 * i, 0.05 + 0.01 * i], axis=1)
    frequencies = np.stack([0.5 + 0.13 * i, 1.7 + 0.29 * i], axis=1)
    traj = SumOfSines(amplitudes, frequencies, offsets=center)
    friction = [LuGreFriction([min(2, n - 1)], sigma0=1e3, sigma1=30.0, Fc=1.0, Fs=1.5,
                              vs=0.1)] if feature == "lugre" else []
    return _with_feature(Plant(plant_dyn, friction=friction), ctrl, traj, feature)


def _with_feature(plant, ctrl, traj, feature):
    sensor = None
    if feature == "safeguard" and ctrl.tuning is not None:
        ctrl.safeguard = InertiaSafeguard(relative=0.1, every=10)
    if feature == "sensor":
        sensor = SensorModel(q_resolution=1e-6, q_noise=1e-6, dq_noise=1e-4, delay=1,
                             cutoff=200.0, seed=1)
    return plant, ctrl, traj, sensor


def loop_per_cycle(setup, cycles: int) -> float:
    """The whole loop [µs per cycle]: ``ClosedLoop.run`` with a full log."""
    plant, ctrl, traj, sensor = setup
    loop = ClosedLoop(plant, ctrl, traj, dt=1e-4, sensor=sensor)
    loop.reset()
    log = CycleLog(cycles, 1, plant.n, ctrl.space.dim)
    start = time.perf_counter()
    loop.run(cycles, log)
    return 1e6 * (time.perf_counter() - start) / cycles


# -- the floor ------------------------------------------------------------------------------


def floor_calls(ctrl) -> dict[str, float]:
    """Raw Pinocchio calls per cycle of this configuration, as the loop makes them.

    ``R``: joint-torque regressor on the model, ``R0``: on its gravity-free copy,
    ``Rg``: ``R(q, 0, 0)`` (split-gravity spaces: once per cycle), ``ABA``. The
    torque: Slotine-Li ``Y(q, dq, v, a)`` is two calls (polarization, R' + R0),
    computed torque ``Z(q, dq, a)`` one; the geometric tuning adds
    ``Z(q, dq, ddq)`` (one R'), the Lyapunov law reuses Y or (with the RFPT)
    needs its own; R' is R, or R0 for split gravity. The safeguard's inertia
    basis is n R0 calls every ``every`` cycles. The composite law's prediction
    (docs/method.md §18) adds one R' (``Z`` at the previous state, the velocity's
    forward difference as acceleration).
    """
    split = ctrl.terms.column_map.g_width > 0
    prime = "R0" if split else "R"
    calls = {"R": 0.0, "R0": 0.0, "Rg": 0.0, "ABA": 1.0}
    mode = ctrl.record[0]["tuning_regressor"]
    if ctrl.structure == "slotine-li":
        calls[prime] += 1
        calls["R0"] += 1
    else:
        calls[prime] += 1
    if mode == TUNE_RESPONSE:
        calls[prime] += 1
    elif mode == TUNE_SLOTINE_LI and not (isinstance(ctrl.tuning, CompositeTuning)
                                          and ctrl.tuning.values["tracking"] == 0.0):
        calls[prime] += 1
        calls["R0"] += 1
    if isinstance(ctrl.tuning, CompositeTuning):
        calls[prime] += 1
    if split:
        calls["Rg"] = 1.0
    guard = ctrl.safeguard
    if guard is not None and ctrl.tuning is not None:
        calls["R0"] += ctrl.n / guard.every
    return calls


def floor_per_cycle(dynamics: RigidBodyDynamics, calls: dict[str, float],
                    cycles: int) -> float:
    """The raw calls of :func:`floor_calls` at a fixed state [µs per cycle], minus the
    same loop with no-op steps."""
    model = dynamics.model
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
    kinds = {"R": lambda: regressor(model, data, q, dq, a),
             "R0": lambda: regressor(model0, data0, q, dq, a),
             "Rg": lambda: regressor(model, data, q, zero, zero),
             "ABA": lambda: aba(model, data, q, dq, tau)}
    whole = {k: int(v) for k, v in calls.items()}
    steps = [kinds[k] for k, v in whole.items() for _ in range(v)]
    fractional = {k: v - whole[k] for k, v in calls.items() if v - whole[k] > 0}

    def timed(fns, count):
        start = time.perf_counter()
        for _ in range(count):
            for f in fns:
                f()
        return time.perf_counter() - start

    def nothing():
        return None

    per = (timed(steps, cycles) - timed([nothing] * len(steps), cycles)) / cycles
    for k, share in fractional.items():
        per += share * (timed([kinds[k]], cycles) - timed([nothing], cycles)) / cycles
    return 1e6 * per


# -- measurements ---------------------------------------------------------------------------


def measure(make, repeats: int, cycles: int) -> dict:
    """Medians and bests over ``repeats`` of the loop and its floor, back to back."""
    setup = make()
    plant, ctrl = setup[0], setup[1]
    loop_per_cycle(setup, 20)  # compile or load the kernels
    calls = floor_calls(ctrl)
    loops, floors = [], []
    for _ in range(repeats):
        loops.append(loop_per_cycle(setup, cycles))
        floors.append(floor_per_cycle(plant.dynamics, calls, cycles))
    loop, floor = statistics.median(loops), statistics.median(floors)
    return {"loop": loop, "loop_best": min(loops), "floor": floor, "floor_best": min(floors),
            "ratio": loop / floor, "ratio_best": min(loops) / min(floors), "calls": calls,
            "n": plant.n, "dim": ctrl.space.dim}


CASES = {
    "cart_beam_hamper": ("paper", lambda c, f: lambda: cart_beam_hamper_setup(c, f)),
    "ur5": ("base", lambda c, f: lambda: arm_setup("ur5", c, f)),
    "panda": ("base", lambda c, f: lambda: arm_setup("panda", c, f)),
}


def controller_table(repeats, cycles, robots) -> list[dict]:
    rows = []
    for robot in robots:
        space, make = CASES[robot]
        for controller in CONTROLLER_NAMES:
            row = measure(make(controller, "none"), repeats, cycles)
            row.update(robot=robot, space=space, controller=controller, feature="none")
            rows.append(row)
            print(f"  {robot:17s} {controller:25s} {row['loop']:6.1f} µs "
                  f"({row['ratio']:.2f}× floor)", file=sys.stderr)
    return rows


def feature_table(repeats, cycles, robots) -> list[dict]:
    rows = []
    for robot in robots:
        space, make = CASES[robot]
        for feature in FEATURES:
            row = measure(make(PAPER_CONTROLLER, feature), repeats, cycles)
            row.update(robot=robot, space=space, controller=PAPER_CONTROLLER, feature=feature)
            rows.append(row)
            print(f"  {robot:17s} {feature:12s} {row['loop']:6.1f} µs "
                  f"({row['ratio']:.2f}× floor)", file=sys.stderr)
    return rows


def paired_times(first, second, repeats: int, cycles: int) -> tuple[float, float, float,
                                                                      float]:
    """Two setups timed alternately in the same repeats: the medians of their µs per
    cycle, the median and the largest of the paired ratios first / second."""
    loop_per_cycle(first, 20)
    loop_per_cycle(second, 20)
    ratios, a_times, b_times = [], [], []
    for _ in range(repeats):
        a, b = loop_per_cycle(first, cycles), loop_per_cycle(second, cycles)
        a_times.append(a)
        b_times.append(b)
        ratios.append(a / b)
    return (statistics.median(a_times), statistics.median(b_times), statistics.median(ratios),
            max(ratios))


def safeguard_overhead(repeats, cycles, robots) -> list[dict]:
    """The modified Slotine-Li + RFPT with and without the safeguard, alternating in the
    same repeats: the median of the paired ratios."""
    rows = []
    for robot in robots:
        make = CASES[robot][1]
        with_guard, without = make(PAPER_CONTROLLER, "safeguard")(), make(PAPER_CONTROLLER,
                                                                          "none")()
        guarded, plain, ratio, _ = paired_times(with_guard, without, repeats, cycles)
        rows.append({"robot": robot, "with": guarded, "without": plain, "added": ratio - 1,
                     "checks_per_cycle": 1.0 / with_guard[1].safeguard.every})
    return rows


#: docs/method.md §16: each physically consistent law next to the same law unguarded in
#: the base space ("slotine-li + rfpt": the Lyapunov law with the RFPT command).
PHYSICAL_PAIRS = (
    ("modified-slotine-li", "modified-slotine-li"),
    ("modified-slotine-li-rfpt", "modified-slotine-li-rfpt"),
    ("slotine-li", "natural-slotine-li"),
    ("slotine-li + rfpt", "natural-slotine-li-rfpt"),
    ("composite-slotine-li-rfpt", "composite-slotine-li-rfpt"),
)


def composite_table(repeats, cycles, robots) -> list[dict]:
    """The composite law + RFPT (with its default memory, and without) against the
    modified Slotine-Li + RFPT, base space, alternating in the same repeats."""
    rows = []
    for robot in robots:
        base = arm_setup(robot, PAPER_CONTROLLER)
        for history in (None, 0):
            setup = arm_setup(robot, "composite-slotine-li-rfpt")
            if history is not None:
                tuning = CompositeTuning(history=history)
                setup[1].tuning = tuning
            composite_us, modified_us, ratio, worst = paired_times(setup, base, repeats,
                                                                   cycles)
            tuning = setup[1].tuning
            rows.append({"robot": robot, "n": base[0].n, "dim": base[1].space.dim,
                         "history": int(tuning.values["history"]),
                         "modified": modified_us, "composite": composite_us, "ratio": ratio,
                         "ratio_worst": worst})
            print(f"  {robot:17s} history {rows[-1]['history']:3d} {composite_us:8.1f} µs vs "
                  f"{modified_us:8.1f} µs ({ratio:.2f}×)", file=sys.stderr)
    return rows


def memory_table(repeats, cycles, robots, histories=(16, 4)) -> list[dict]:
    """The modified Slotine-Li + RFPT with the Gram-Schmidt law's memory of data
    (docs/method.md §8) against the same law without it, base space, alternating in
    the same repeats; at least 10000 cycles a repeat, so that the stack fills (an
    offer every 200 cycles) and the offers that follow weigh every place."""
    rows = []
    cycles = max(cycles, 10000)
    for robot in robots:
        base = arm_setup(robot, PAPER_CONTROLLER)
        for history in histories:
            setup = arm_setup(robot, PAPER_CONTROLLER)
            setup[1].tuning = GeometricTuning(history=history)
            with_us, without_us, ratio, worst = paired_times(setup, base, repeats, cycles)
            rows.append({"robot": robot, "n": base[0].n, "dim": base[1].space.dim,
                         "history": history, "cycles": cycles, "without": without_us,
                         "with": with_us, "ratio": ratio, "ratio_worst": worst})
            print(f"  {robot:17s} history {history:3d} {with_us:8.1f} µs vs "
                  f"{without_us:8.1f} µs ({ratio:.2f}×)", file=sys.stderr)
    return rows


def _physical_setup(robot: str, controller: str, space_name: str):
    if controller == "slotine-li + rfpt":
        setup = arm_setup(robot, "slotine-li", space_name=space_name)
        setup[1].rfpt = RFPTDeformation()
        setup[1].name = controller
        return setup
    return arm_setup(robot, controller, space_name=space_name)


def physical_table(repeats, cycles, robots) -> list[dict]:
    """Each law of :data:`PHYSICAL_PAIRS` in the log-cholesky space and its base-space
    counterpart (unguarded), alternating in the same repeats: the median of the
    paired ratios."""
    rows = []
    for robot in robots:
        for base_name, physical_name in PHYSICAL_PAIRS:
            base = _physical_setup(robot, base_name, "base")
            physical = _physical_setup(robot, physical_name, "log-cholesky")
            a, b, ratio, worst = paired_times(physical, base, repeats, cycles)
            rows.append({"robot": robot, "base": base_name, "physical": physical_name,
                         "base_us": b, "physical_us": a, "ratio": ratio, "ratio_worst": worst,
                         "base_dim": base[1].space.dim, "dim": physical[1].space.dim})
            r = rows[-1]
            print(f"  {robot:6s} {physical_name:25s} {r['physical_us']:6.1f} µs vs "
                  f"{base_name} {r['base_us']:6.1f} µs: {r['ratio']:.2f}×", file=sys.stderr)
    return rows


def scaling_table(robots, repeats: int, cycles: int) -> list[dict]:
    rows = []
    for robot in robots:
        try:
            row = measure(lambda r=robot: arm_setup(r, PAPER_CONTROLLER), repeats, cycles)
        except RuntimeError as exc:  # a diverging run has no cycle time
            print(f"  {robot}: {exc}", file=sys.stderr)
            continue
        row.update(robot=robot)
        rows.append(row)
        print(f"  {robot:17s} n={row['n']:2d} {row['loop']:6.1f} µs "
              f"({row['ratio']:.2f}× floor)", file=sys.stderr)
    return rows


def cli_runs(repeats: int) -> list[dict]:
    """``adaptive-rfpt run <scenario> --out <tmp>`` in a subprocess: the whole command's
    wall time and the simulation's wall time per cycle from the result, next to the
    floor of that scenario's configuration."""
    from adaptive_rfpt.simulation import SimulationResult

    rows = []
    for name in ("paper-nominal-rfpt", "ur5", "panda"):
        built = get_scenario(name).build()
        built.controller.reset(built.scenario.dt)
        calls = floor_calls(built.controller)
        walls, sims, floors = [], [], []
        for _ in range(repeats):
            with tempfile.TemporaryDirectory() as out:
                start = time.perf_counter()
                subprocess.run([sys.executable, "-m", "adaptive_rfpt", "run", name, "--out",
                                out], check=True, capture_output=True, text=True)
                walls.append(time.perf_counter() - start)
                result = SimulationResult.load(next(Path(out).rglob("result.npz")))
            cycles = result.metadata["duration"] / result.metadata["dt"]
            sims.append(1e6 * result.metadata["wall_time"] / cycles)
            floors.append(floor_per_cycle(built.plant.dynamics, calls, 5000))
        sim, floor = statistics.median(sims), statistics.median(floors)
        rows.append({"scenario": name, "cycles": int(cycles), "log_every": built.scenario.log_every,
                     "command_s": statistics.median(walls), "per_cycle": sim, "floor": floor,
                     "ratio": sim / floor, "calls": calls})
        print(f"  {name}: {sim:.1f} µs per cycle ({sim / floor:.2f}× floor), command "
              f"{statistics.median(walls):.1f} s", file=sys.stderr)
    return rows


MEMORY_CHILD = """
import json, sys

def status(key):
    for line in open("/proc/self/status"):
        if line.startswith(key + ":"):
            return int(line.split()[1]) / 1024

import numpy, pinocchio, example_robot_data  # noqa: F401
base = status("VmRSS")
import numba  # noqa: F401
after_numba = status("VmRSS")
from adaptive_rfpt.scenarios import run_scenario
import adaptive_rfpt.simulation
run_scenario("paper-nominal-rfpt", duration=1e-3)  # load the kernels
loaded = status("VmRSS")
duration, log_every = float(sys.argv[1]), int(sys.argv[2])
r = run_scenario("paper-nominal-rfpt", duration=duration, log_every=log_every)
names = ("t", "theta_hat", *adaptive_rfpt.simulation.JOINT_ARRAYS)
logged = sum(getattr(r, k).nbytes for k in names)
print(json.dumps({"rows": len(r.t), "log_MB": logged / 1e6, "base_MB": base,
                  "numba_import_MB": after_numba - base, "kernels_MB": loaded - after_numba,
                  "peak_MB": status("VmHWM"), "anon_MB": status("RssAnon"),
                  "wall_time": r.metadata["wall_time"]}))
"""


def memory_run(duration: float, log_every: int) -> dict:
    out = subprocess.run([sys.executable, "-c", MEMORY_CHILD, str(duration), str(log_every)],
                         check=True, capture_output=True, text=True)
    row = json.loads(out.stdout.strip().splitlines()[-1])
    row.update(duration=duration, log_every=log_every)
    return row


COMPILE_CHILD = """
import json, time
t0 = time.perf_counter()
import numba  # noqa: F401
t1 = time.perf_counter()
from adaptive_rfpt.scenarios import run_scenario
t2 = time.perf_counter()
run_scenario("paper-nominal-rfpt", duration=1e-3)
t3 = time.perf_counter()
run_scenario("ur5", duration=1e-3)
t4 = time.perf_counter()
run_scenario("paper-nominal-rfpt", duration=1e-3)
t5 = time.perf_counter()
print(json.dumps({"numba_import": t1 - t0, "package_import": t2 - t1,
                  "first_paper_run": t3 - t2, "first_arm_run": t4 - t3,
                  "second_paper_run": t5 - t4}))
"""


def compile_times() -> dict:
    """Fresh processes with an empty numba cache (compile), then with the filled one."""
    out = {}
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        for label in ("empty cache", "filled cache"):
            text = subprocess.run([sys.executable, "-c", COMPILE_CHILD], env=env, check=True,
                                  capture_output=True, text=True).stdout
            out[label] = json.loads(text)
    return out


# -- output ---------------------------------------------------------------------------------


def machine() -> str:
    model = platform.processor() or "unknown CPU"
    try:
        for line in subprocess.run(["lscpu"], capture_output=True, text=True).stdout.splitlines():
            if line.startswith("Model name:"):
                model = line.split(":", 1)[1].strip()
    except OSError:
        pass
    import numba

    return (f"{model}, {os.cpu_count()} cores, Python {platform.python_version()}, "
            f"NumPy {np.__version__}, pin {pin.__version__}, numba {numba.__version__}")


def _calls(calls: dict) -> str:
    return " + ".join(f"{v:g} {k}" for k, v in calls.items() if v)


def print_rows(rows: list[dict], feature_column: bool = False) -> None:
    extra = " feature |" if feature_column else ""
    print(f"| robot (space, dim) | controller |{extra} loop µs (best) | floor µs (best) "
          "| loop/floor (best) | floor calls |")
    print("|---|---|" + ("---|" if feature_column else "") + "---:|---:|---:|---|")
    for r in rows:
        feature = f" {r['feature']} |" if feature_column else ""
        print(f"| {r['robot']} ({r['space']}, {r['dim']}) | {r['controller']} |{feature} "
              f"{r['loop']:.1f} ({r['loop_best']:.1f}) | {r['floor']:.1f} ({r['floor_best']:.1f}) "
              f"| {r['ratio']:.2f} ({r['ratio_best']:.2f}) | {_calls(r['calls'])} |")
    print()


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--cycles", type=int, default=3000)
    parser.add_argument("--long", action="store_true", help="also the 600 s memory run")
    for part in ("controllers", "features", "physical", "composite", "gs-memory", "cli",
                 "memory", "scaling", "compile"):
        parser.add_argument(f"--skip-{part}", action="store_true")
    parser.add_argument("--robots", default=",".join(SCALING_ROBOTS))
    parser.add_argument("--table-robots", default="cart_beam_hamper,ur5,panda")
    parser.add_argument("--composite-robots", default="ur5,panda",
                        help="robots of the composite law's table (e.g. ur5,panda,tiago)")
    parser.add_argument("--json", help="also write all numbers to this file")
    args = parser.parse_args(argv)

    report: dict = {"date": datetime.date.today().isoformat(), "machine": machine()}
    print(f"# Control-cycle benchmark, {report['date']}\n\nMachine: {report['machine']}\n")
    table_robots = [r for r in args.table_robots.split(",") if r]

    if not args.skip_controllers:
        report["controllers"] = rows = controller_table(args.repeats, args.cycles, table_robots)
        print_rows(rows)
    if not args.skip_features:
        report["features"] = rows = feature_table(args.repeats, args.cycles, table_robots)
        print_rows(rows, feature_column=True)
        report["safeguard"] = rows = safeguard_overhead(args.repeats, args.cycles, table_robots)
        print("| robot (modified Slotine-Li + RFPT) | without µs | with safeguard µs "
              "| safeguard adds (paired median) |\n|---|---:|---:|---:|")
        for r in rows:
            print(f"| {r['robot']} | {r['without']:.1f} | {r['with']:.1f} "
                  f"| {100 * r['added']:+.0f} % |")
        print()
    if not args.skip_physical:
        arms = [r for r in table_robots if r != "cart_beam_hamper"]
        report["physical"] = rows = physical_table(args.repeats, args.cycles, arms)
        print("| robot | law | base space µs (dim) | log-cholesky µs (dim) | ratio (paired "
              "median) | worst repeat |\n|---|---|---:|---:|---:|---:|")
        for r in rows:
            print(f"| {r['robot']} | {r['physical']} vs {r['base']} | {r['base_us']:.1f} "
                  f"({r['base_dim']}) | {r['physical_us']:.1f} ({r['dim']}) | {r['ratio']:.2f} "
                  f"| {r['ratio_worst']:.2f} |")
        print()
    if not args.skip_composite:
        robots = [r for r in args.composite_robots.split(",") if r]
        report["composite"] = rows = composite_table(args.repeats, args.cycles, robots)
        print("| robot (n, base dim) | memory (history) | modified Slotine-Li + RFPT µs "
              "| composite + RFPT µs | ratio (paired median) | worst repeat |\n"
              "|---|---:|---:|---:|---:|---:|")
        for r in rows:
            print(f"| {r['robot']} ({r['n']}, {r['dim']}) | {r['history']} "
                  f"| {r['modified']:.1f} | {r['composite']:.1f} | {r['ratio']:.2f} "
                  f"| {r['ratio_worst']:.2f} |")
        print()
    if not args.skip_gs_memory:
        robots = [r for r in args.composite_robots.split(",") if r]
        report["gs_memory"] = rows = memory_table(args.repeats, args.cycles, robots)
        print("| robot (n, base dim) | memory (history) | cycles | modified Slotine-Li + RFPT "
              "µs | with its memory µs | ratio (paired median) | worst repeat |\n"
              "|---|---:|---:|---:|---:|---:|---:|")
        for r in rows:
            print(f"| {r['robot']} ({r['n']}, {r['dim']}) | {r['history']} | {r['cycles']} "
                  f"| {r['without']:.1f} | {r['with']:.1f} | {r['ratio']:.2f} "
                  f"| {r['ratio_worst']:.2f} |")
        print()
    if not args.skip_cli:
        report["cli"] = rows = cli_runs(max(1, args.repeats // 3))
        print("| command | cycles (log every) | simulation µs per cycle | floor µs "
              "| ratio | whole command s |")
        print("|---|---:|---:|---:|---:|---:|")
        for r in rows:
            print(f"| adaptive-rfpt run {r['scenario']} | {r['cycles']} ({r['log_every']}) "
                  f"| {r['per_cycle']:.1f} | {r['floor']:.1f} | {r['ratio']:.2f} "
                  f"| {r['command_s']:.1f} |")
        print()
    if not args.skip_memory:
        runs = [(20.0, 1), (20.0, 10)] + ([(600.0, 10)] if args.long else [])
        report["memory"] = [memory_run(d, e) for d, e in runs]
        print("| run (paper-nominal-rfpt) | rows | logged MB | before numba MB | numba import MB "
              "| kernels loaded MB | peak (VmHWM) MB | private at end (RssAnon) MB | wall s |")
        print("|---|---:|---:|---:|---:|---:|---:|---:|---:|")
        for m in report["memory"]:
            print(f"| {m['duration']:g} s, log every {m['log_every']} | {m['rows']} "
                  f"| {m['log_MB']:.1f} | {m['base_MB']:.0f} | {m['numba_import_MB']:.0f} "
                  f"| {m['kernels_MB']:.0f} | {m['peak_MB']:.0f} | {m['anon_MB']:.0f} "
                  f"| {m['wall_time']:.1f} |")
        print()
    if not args.skip_scaling:
        robots = [r for r in args.robots.split(",") if r]
        report["scaling"] = rows = scaling_table(robots, args.repeats, args.cycles)
        print("| robot | n | base dim | loop µs (best) | floor µs (best) | loop/floor (best) |")
        print("|---|---:|---:|---:|---:|---:|")
        for r in rows:
            print(f"| {r['robot']} | {r['n']} | {r['dim']} "
                  f"| {r['loop']:.1f} ({r['loop_best']:.1f}) "
                  f"| {r['floor']:.1f} ({r['floor_best']:.1f}) "
                  f"| {r['ratio']:.2f} ({r['ratio_best']:.2f}) |")
        print()
    if not args.skip_compile:
        report["compile"] = times = compile_times()
        for label, t in times.items():
            print(f"- fresh process, {label}: import numba {t['numba_import']:.2f} s, the "
                  f"package {t['package_import']:.2f} s, first paper run (1 ms) "
                  f"{t['first_paper_run']:.1f} s, then the ur5 {t['first_arm_run']:.1f} s, "
                  f"a second paper run {t['second_paper_run']:.2f} s")
        print()
    if args.json:
        with open(args.json, "w") as handle:
            json.dump(report, handle, indent=1, default=str)


if __name__ == "__main__":
    main()
