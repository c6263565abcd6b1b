"""Physically consistent adaptation, measured: a seeded sweep of random model errors.

Run:  nice python benchmarks/physical_sweep.py [--samples 200] [--workers 2]
      [--robots panda ur5] [--out docs/physical_sweep.csv]

For each robot and each of ``--samples`` seeded model errors (every link's
mass times a log-uniform factor in [0.3, 3] with its second moments, each
principal second moment also times ``1 + N(0, 0.3)``, the centre of mass
shifted by ``N(0, (3 cm)²)`` per axis: ``robots/perturbation.py``, always a
physical model), five controllers run 5 s of the robot's built-in scenario
(excitation trajectory, ``K_D = 200/s · H^_0``, effort limits):

- ``unguarded``: modified Slotine-Li in the base space, no safeguard;
- ``safeguard``: the same with the inertia safeguard (relative 0.1, every 10);
- ``log-cholesky``: modified Slotine-Li in the log-cholesky space;
- ``natural``: the natural law (``gamma = 1``) in the log-cholesky space;
- ``composite``: the composite law (docs/method.md §18, its default gains and
  memory) in the base space, no safeguard.

``--configs`` runs some of them (a config added later runs alone into the
same CSV: the runs already there are skipped).

Per run (one CSV row, appended as runs finish; a second call resumes):

- ``H_definite``: ``H^(q_k) ≻ 0`` at every one of up to 200 logged rows
  (``simulation/diagnostics.py``), and ``min_eig_H_hat`` the smallest;
- ``links_consistent``: every link's estimate is a physical body at every
  checked row. Log-cholesky and natural runs: ``J(φ^_i) ≻ 0`` of each link at
  the 200 rows. Base-space runs, whose estimate ``Θ^ = K φ`` has no links: a
  row is consistent when SOME physical body explains it, i.e. the
  semidefinite program ``max t  s.t.  K φ = Θ^_k,  J_i(φ) ⪰ t 1 (every link),
  t ≤ 1`` has ``t* ≥ −SDP_TOLERANCE`` (cvxpy + Clarabel; at 21 rows, every
  0.25 s). So a base run "leaves physical consistency" only when no
  assignment of the unidentifiable directions makes every link physical;
- ``max_abs_error`` [rad] after the 2 s transient (worst joint);
- ``base_error_final``: ``‖K φ^ − K φ‖ / ‖K φ‖`` at the end (base runs: their
  own ``Θ^``), the identifiable part of the error, comparable across spaces;
- ``us_per_cycle``: the simulation's wall time per cycle (both workers busy);
- ``sdp_rows``: base runs: the number of rows checked when all were
  consistent, else the index of the first row that no physical body explains;
  0 for the other runs.

Needs ``pip install cvxpy clarabel`` (the base-space consistency check only).
"""

from __future__ import annotations

import argparse
import csv
import math
import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = {
    "unguarded": {"controller": "modified-slotine-li", "parameter_space": "base",
                  "safeguard": False},
    "safeguard": {"controller": "modified-slotine-li", "parameter_space": "base",
                  "safeguard": True},
    "log-cholesky": {"controller": "modified-slotine-li", "parameter_space": "log-cholesky",
                     "safeguard": False},
    "natural": {"controller": "natural-slotine-li", "parameter_space": "log-cholesky",
                "safeguard": False},
    "composite": {"controller": "composite-slotine-li", "parameter_space": "base",
                  "safeguard": False},
}
PERTURBATION = {"mass_range": [0.3, 3.0], "sigma": 0.3, "com_sigma": 0.03}
DURATION = 5.0
TRANSIENT = 2.0
SDP_ROWS = 21
SDP_TOLERANCE = 1e-7
COLUMNS = ("robot", "seed", "config", "status", "simulated_time", "max_abs_error",
           "base_error_final", "min_eig_H_hat", "H_definite", "links_consistent",
           "min_eig_J_hat", "sdp_rows", "us_per_cycle")

_cache: dict = {}


def base_space(robot: str):
    """The robot's base space (over the full space of the URDF) and the plant's K φ."""
    if robot not in _cache:
        from adaptive_rfpt.dynamics import BaseSpace, FullSpace, RigidBodyDynamics
        from adaptive_rfpt.robots import load_robot
        from adaptive_rfpt.scenarios import get_scenario

        spec = get_scenario(robot).spec.robot
        dyn = RigidBodyDynamics(load_robot(spec.name, **spec.load_options()))
        space = BaseSpace(FullSpace(dyn))
        _cache[robot] = (space, space.K @ dyn.inertial_parameters(), dyn)
    return _cache[robot]


def consistency_program(robot: str):
    """The SDP ``max t s.t. K φ = Θ, J_i(φ) ⪰ t 1, t ≤ 1`` with ``Θ`` a parameter."""
    key = ("sdp", robot)
    if key not in _cache:
        import cvxpy as cp

        space, _, dyn = base_space(robot)
        links = dyn.n
        phi = cp.Variable(10 * links)
        t = cp.Variable()
        theta = cp.Parameter(space.dim)
        constraints = [space.K @ phi == theta, t <= 1.0]
        for i in range(links):
            p = phi[10 * i:10 * i + 10]
            m, h = p[0], p[1:4]
            ixx, ixy, iyy, ixz, iyz, izz = p[4], p[5], p[6], p[7], p[8], p[9]
            half = 0.5 * (ixx + iyy + izz)
            J = cp.bmat([[half - ixx, -ixy, -ixz, h[0]],
                         [-ixy, half - iyy, -iyz, h[1]],
                         [-ixz, -iyz, half - izz, h[2]],
                         [h[0], h[1], h[2], m]])
            constraints.append(J - t * np.eye(4) >> 0)
        _cache[key] = (cp.Problem(cp.Maximize(t), constraints), theta, t)
    return _cache[key]


def base_rows_consistent(robot: str, result) -> tuple[bool, int]:
    """Whether some physical body explains the base estimate at SDP_ROWS rows."""
    from adaptive_rfpt.simulation.diagnostics import diagnostic_rows

    problem, theta, t = consistency_program(robot)
    rows = diagnostic_rows(len(result.t), SDP_ROWS)
    for k in rows:
        theta.value = result.theta_hat[k]
        problem.solve(solver="CLARABEL")
        if problem.status not in ("optimal", "optimal_inaccurate") or t.value is None:
            return False, int(k)
        if t.value < -SDP_TOLERANCE:
            return False, int(k)
    return True, len(rows)


def run_one(task: tuple[str, int, str]) -> dict:
    robot, seed, config = task
    from adaptive_rfpt.scenarios import get_scenario
    from adaptive_rfpt.simulation import DivergenceError

    settings = CONFIGS[config]
    scenario = get_scenario(robot).replace(
        duration=DURATION, controller=settings["controller"],
        parameter_space=settings["parameter_space"], safeguard=settings["safeguard"],
        model={"perturbation": dict(PERTURBATION, seed=seed)})
    row = {"robot": robot, "seed": seed, "config": config}
    built = scenario.build()
    try:
        result = built.run()
    except DivergenceError as exc:
        result = exc.result
        from adaptive_rfpt.simulation.diagnostics import physical_consistency

        result.metadata["physical_consistency"] = physical_consistency(
            result, built.controller.space, built.controller)
    report = result.metadata["physical_consistency"]
    space, base_true, _ = base_space(robot)
    final = result.theta_hat[-1] if len(result.t) else np.full(built.controller.space.dim,
                                                                 np.nan)
    estimate = final if settings["parameter_space"] == "base" else space.K @ final
    measured = len(result.t) and result.t[-1] >= TRANSIENT
    row.update(
        status=result.status,
        simulated_time=float(result.summary(TRANSIENT)["simulated_time"]),
        max_abs_error=float(np.max(result.max_abs_error(TRANSIENT))) if measured else math.nan,
        base_error_final=float(np.linalg.norm(estimate - base_true) / np.linalg.norm(base_true)),
        min_eig_H_hat=report["min_eig_H_hat"],
        H_definite=report["H_hat_definite"],
        us_per_cycle=1e6 * result.metadata["wall_time"] / max(1, round(
            float(result.summary(TRANSIENT)["simulated_time"]) / scenario.dt)),
    )
    if report["links_consistent"] is None:
        consistent, rows = base_rows_consistent(robot, result)
        row.update(links_consistent=consistent, sdp_rows=rows, min_eig_J_hat=math.nan)
    else:
        row.update(links_consistent=report["links_consistent"], sdp_rows=0,
                   min_eig_J_hat=min(report["min_eig_J_hat"].values()))
    return row


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=200)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--robots", nargs="+", default=["panda", "ur5"])
    parser.add_argument("--configs", nargs="+", default=list(CONFIGS))
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "physical_sweep.csv")
    args = parser.parse_args(argv)
    done = set()
    if args.out.exists():
        with args.out.open() as f:
            done = {(r["robot"], int(r["seed"]), r["config"]) for r in csv.DictReader(f)}
    tasks = [(robot, seed, config) for robot in args.robots for seed in range(args.samples)
             for config in args.configs if (robot, seed, config) not in done]
    print(f"{len(tasks)} runs to do ({len(done)} done) with {args.workers} workers",
          flush=True)
    new = not args.out.exists()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    start = time.time()
    with args.out.open("a", newline="") as f:
        writer = csv.DictWriter(f, COLUMNS)
        if new:
            writer.writeheader()
        if args.workers <= 1:
            results = map(run_one, tasks)
        else:
            import multiprocessing

            pool = multiprocessing.get_context("spawn").Pool(args.workers)
            results = pool.imap_unordered(run_one, tasks)
        for i, row in enumerate(results, 1):
            writer.writerow(row)
            f.flush()
            if i % 20 == 0 or i == len(tasks):
                print(f"{i}/{len(tasks)} runs, {time.time() - start:.0f} s", flush=True)
    return 0


if __name__ == "__main__":
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    sys.exit(main())
