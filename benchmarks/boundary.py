"""The cost of the shape and dtype checks at the one-cycle API's boundary.

``RobotController.step`` and ``update`` check their arrays with
:func:`adaptive_rfpt.controllers.boundary.joint_vector` before the compiled
kernels read them. This times a cycle of ``step`` + ``update`` on the ur5
(base space, modified Slotine-Li + RFPT) with the check, and with it replaced
by the bare conversion the kernels need (``as_array``), side by side in one
run; medians over repeats, per call.

    python benchmarks/boundary.py [--repeats 7] [--cycles 5000]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from adaptive_rfpt.controllers import adaptive, modified_slotine_li_rfpt
from adaptive_rfpt.controllers.boundary import joint_vector
from adaptive_rfpt.dynamics import RigidBodyDynamics, make_parameter_space
from adaptive_rfpt.kernels import as_array
from adaptive_rfpt.robots import load_robot


def unchecked(value, n, name, per="joint"):
    return as_array(value)


def time_cycles(controller, cycles: int, arrays) -> float:
    """Seconds per step + update."""
    q, dq, qN, dqN, ddqN, ddq = arrays
    controller.reset(1e-3)
    start = time.perf_counter()
    for _ in range(cycles):
        controller.step(q, dq, qN, dqN, ddqN)
        controller.update(ddq)
    return (time.perf_counter() - start) / cycles


def time_check(n: int, calls: int) -> float:
    """Seconds per joint_vector call on a ready array."""
    x = np.zeros(n)
    start = time.perf_counter()
    for _ in range(calls):
        joint_vector(x, n, "q")
    return (time.perf_counter() - start) / calls


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--cycles", type=int, default=5000)
    args = parser.parse_args()
    dynamics = RigidBodyDynamics(load_robot("ur5"))
    space = make_parameter_space("base", dynamics)
    controller = modified_slotine_li_rfpt(space, space.true_parameters(), Lambda=10.0,
                                          K_D=100.0, K_c=-1e5, A_c=1e-6)
    rng = np.random.default_rng(1)
    arrays = [rng.standard_normal(6) * 0.1 for _ in range(6)]
    time_cycles(controller, 200, arrays)  # compile and warm up
    times = {"checked": [], "unchecked": []}
    for _ in range(args.repeats):
        adaptive.joint_vector = joint_vector
        times["checked"].append(time_cycles(controller, args.cycles, arrays))
        adaptive.joint_vector = unchecked
        times["unchecked"].append(time_cycles(controller, args.cycles, arrays))
    adaptive.joint_vector = joint_vector
    check = np.median([time_check(6, 100_000) for _ in range(args.repeats)])
    checked, bare = (float(np.median(times[k])) for k in ("checked", "unchecked"))
    print(f"ur5, step + update (6 arrays checked), median of {args.repeats} x "
          f"{args.cycles} cycles:")
    print(f"  {'checked':>10} {'unchecked':>10} {'difference':>11}")
    print(f"  {checked * 1e6:8.2f} us {bare * 1e6:8.2f} us {(checked - bare) * 1e6:8.2f} us "
          f"({(checked - bare) / bare:+.1%})")
    print(f"one joint_vector call on a ready float64 (6,) array: {check * 1e6:.3f} us")


if __name__ == "__main__":
    main()
