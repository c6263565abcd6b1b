"""Per-call time of the dynamics interface next to the Pinocchio calls it wraps.

Run:  python benchmarks/dynamics_calls.py [--repeats 7] [--target-ms 20]

For every function the script calls it in a tight loop (the loop length is
chosen so that one repeat takes about ``--target-ms``), repeats that
``--repeats`` times and prints the median time per call in microseconds, with
the raw Pinocchio call(s) it wraps on the same row. Rows for the closed-form
paper model have no raw counterpart.
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable

import numpy as np
import pinocchio as pin

from adaptive_rfpt.dynamics import (
    BaseSpace,
    CartBeamHamperDynamics,
    ClosedFormPaperSpace,
    FullSpace,
    RigidBodyDynamics,
    SplitGravitySpace,
    paper_space,
)
from adaptive_rfpt.robots import load_robot


def per_call_us(fn: Callable[[], object], repeats: int, target_s: float) -> float:
    """Median over ``repeats`` of the mean time of one call [µs]."""
    fn()  # warm up
    calls = 1
    while True:  # grow the loop until one repeat takes a measurable time
        start = time.perf_counter()
        for _ in range(calls):
            fn()
        elapsed = time.perf_counter() - start
        if elapsed >= target_s / 4:
            break
        calls *= 4
    calls = max(1, int(calls * target_s / elapsed))
    samples = []
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(calls):
            fn()
        samples.append((time.perf_counter() - start) / calls)
    return 1e6 * statistics.median(samples)


def rigid_body_rows(dyn: RigidBodyDynamics, paper: bool):
    """(function, wrapper call, raw label, raw call) for a Pinocchio model."""
    model, data = dyn.model, dyn.model.createData()
    model0 = model.copy()
    model0.gravity.linear = np.zeros(3)
    data0 = model0.createData()
    rng = np.random.default_rng(0)
    n = dyn.n
    q = rng.uniform(-1.0, 1.0, n)
    dq, ddq, v, tau = (rng.standard_normal(n) for _ in range(4))
    zero = np.zeros(n)
    reg = pin.computeJointTorqueRegressor

    def reg_x1():
        return reg(model, data, q, dq, ddq)

    def reg_x2():
        reg(model, data, q, dq, ddq)
        return reg(model0, data0, q, dq, zero)

    def reg_x3():
        reg(model0, data0, q, dq, ddq)
        reg(model0, data0, q, v, zero)
        return reg(model, data, q, zero, zero)

    full, split = FullSpace(dyn), SplitGravitySpace(dyn)
    base, base_split = BaseSpace(full), BaseSpace(split)
    rows = [
        ("inertia", lambda: dyn.inertia(q), "crba", lambda: pin.crba(model, data, q)),
        (
            "coriolis",
            lambda: dyn.coriolis(q, dq),
            "computeCoriolisMatrix",
            lambda: pin.computeCoriolisMatrix(model, data, q, dq),
        ),
        (
            "gravity",
            lambda: dyn.gravity(q),
            "computeGeneralizedGravity",
            lambda: pin.computeGeneralizedGravity(model, data, q),
        ),
        (
            "nonlinear_effects",
            lambda: dyn.nonlinear_effects(q, dq),
            "nonLinearEffects",
            lambda: pin.nonLinearEffects(model, data, q, dq),
        ),
        (
            "inverse_dynamics",
            lambda: dyn.inverse_dynamics(q, dq, ddq),
            "rnea",
            lambda: pin.rnea(model, data, q, dq, ddq),
        ),
        (
            "forward_dynamics",
            lambda: dyn.forward_dynamics(q, dq, tau),
            "aba",
            lambda: pin.aba(model, data, q, dq, tau),
        ),
        ("regressor", lambda: dyn.regressor(q, dq, ddq), "JointTorqueRegressor x1", reg_x1),
        (
            "slotine_li_regressor",
            lambda: dyn.slotine_li_regressor(q, dq, v, ddq),
            "JointTorqueRegressor x2",
            reg_x2,
        ),
        ("full.regressor", lambda: full.regressor(q, dq, ddq), "JointTorqueRegressor x1", reg_x1),
        (
            "full.slotine_li_regressor",
            lambda: full.slotine_li_regressor(q, dq, v, ddq),
            "JointTorqueRegressor x2",
            reg_x2,
        ),
        (
            "split.regressor",
            lambda: split.regressor(q, dq, ddq),
            "JointTorqueRegressor x2",
            reg_x2,
        ),
        (
            "split.slotine_li_regressor",
            lambda: split.slotine_li_regressor(q, dq, v, ddq),
            "JointTorqueRegressor x3",
            reg_x3,
        ),
        (
            f"base.regressor (dim {base.dim})",
            lambda: base.regressor(q, dq, ddq),
            "JointTorqueRegressor x1",
            reg_x1,
        ),
        (
            f"base-split.regressor (dim {base_split.dim})",
            lambda: base_split.regressor(q, dq, ddq),
            "JointTorqueRegressor x2",
            reg_x2,
        ),
    ]
    if paper:
        space = paper_space(dyn)
        rows += [
            (
                "paper.regressor",
                lambda: space.regressor(q, dq, ddq),
                "JointTorqueRegressor x2",
                reg_x2,
            ),
            (
                "paper.slotine_li_regressor",
                lambda: space.slotine_li_regressor(q, dq, v, ddq),
                "JointTorqueRegressor x3",
                reg_x3,
            ),
        ]
    return rows


def closed_form_rows(dyn: CartBeamHamperDynamics):
    rng = np.random.default_rng(0)
    q = rng.uniform(-1.0, 1.0, 3)
    dq, ddq, v, tau = (rng.standard_normal(3) for _ in range(4))
    space = ClosedFormPaperSpace(dyn)
    return [
        ("inertia", lambda: dyn.inertia(q), None, None),
        ("coriolis", lambda: dyn.coriolis(q, dq), None, None),
        ("gravity", lambda: dyn.gravity(q), None, None),
        ("inverse_dynamics", lambda: dyn.inverse_dynamics(q, dq, ddq), None, None),
        ("forward_dynamics", lambda: dyn.forward_dynamics(q, dq, tau), None, None),
        ("paper_regressor", lambda: dyn.paper_regressor(q, dq, ddq), None, None),
        (
            "paper_slotine_li_regressor",
            lambda: dyn.paper_slotine_li_regressor(q, dq, v, ddq),
            None,
            None,
        ),
        ("paper.regressor (space)", lambda: space.regressor(q, dq, ddq), None, None),
    ]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--target-ms", type=float, default=20.0, help="duration of one repeat")
    args = parser.parse_args()
    target = args.target_ms / 1000.0

    sections = [
        ("ur5 (RigidBodyDynamics)", rigid_body_rows(RigidBodyDynamics(load_robot("ur5")), False)),
        (
            "cart_beam_hamper (RigidBodyDynamics)",
            rigid_body_rows(RigidBodyDynamics(load_robot("cart_beam_hamper")), True),
        ),
        (
            "cart_beam_hamper (CartBeamHamperDynamics, closed form)",
            closed_form_rows(CartBeamHamperDynamics()),
        ),
    ]
    print(f"median of {args.repeats} repeats, µs per call; pinocchio {pin.__version__}")
    header = (
        f"{'function':<34} {'adaptive_rfpt':>13}   {'raw Pinocchio call':<26} "
        f"{'raw':>8} {'ratio':>6}"
    )
    for title, rows in sections:
        print(f"\n{title}\n{header}\n{'-' * len(header)}")
        for name, wrapped, raw_name, raw in rows:
            t = per_call_us(wrapped, args.repeats, target)
            if raw is None:
                print(f"{name:<34} {t:>13.2f}   {'-':<26} {'-':>8} {'-':>6}")
            else:
                r = per_call_us(raw, args.repeats, target)
                print(f"{name:<34} {t:>13.2f}   {raw_name:<26} {r:>8.2f} {t / r:>6.2f}")


if __name__ == "__main__":
    main()
