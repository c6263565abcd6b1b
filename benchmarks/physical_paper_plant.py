"""The paper's scenarios through the cart-beam-hamper URDF: the paper's tuning (paper
space) against the same controller in the log-cholesky space.

Run:  python benchmarks/physical_paper_plant.py [--duration 20]

The paper's start (``M^ = 60, m^ = 20, θ^ = 50, L^ = 2.5, g^ = 8``) has a
wrong beam length and gravity, which no set of link inertias on the true
kinematics expresses; the log-cholesky runs start from the inertias of that
model on the true kinematics (``M^ = 60, m^ = 20, θ^ = 50``, true ``L, g``),
the beam fixed (massless), the hamper (a flat disc: singular ``J``) moved
inside the cone (``controllers/parametrization.py``, ``BOUNDARY_MARGIN``).
To compare how ``Θ^`` moves, the log-cholesky estimate is written in the
paper's coordinates ``Θ1..Θ5`` (the least-squares fit of the paper
regressor to the full one over 60 seeded states: exact when the estimate has
the paper's structure). Prints Markdown tables.
"""

from __future__ import annotations

import argparse

import numpy as np

from adaptive_rfpt.dynamics import make_parameter_space, random_states
from adaptive_rfpt.scenarios import get_scenario

SCENARIOS = ("paper-nominal", "paper-nominal-rfpt", "paper-lugre", "paper-lugre-rfpt")
START = {"parameters": {"M": 60.0, "m": 20.0, "theta": 50.0}}
TIMES = (0.0, 1.0, 5.0, 10.0, 20.0)


def paper_coordinates(full_space, paper, thetas: np.ndarray) -> np.ndarray:
    """Rows of full parameters (rows, 30) in the paper's Θ (rows, 5)."""
    A, B = [], []
    for q, dq, ddq in random_states(full_space.dynamics, 60, seed=7):
        A.append(paper.regressor(q, dq, ddq))
        B.append(full_space.regressor(q, dq, ddq))
    A, B = np.vstack(A), np.vstack(B)
    return np.linalg.lstsq(A, B @ thetas.T, rcond=None)[0].T


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=20.0)
    args = parser.parse_args(argv)
    print("| scenario | space | max abs(e) after 2 s | abs(e) at the end | "
          "relative Θ error at the end (paper Θ) | min λ(H^) | links physical |")
    print("|---|---|---:|---:|---:|---:|---|")
    moves = []
    for name in SCENARIOS:
        base = get_scenario(name).replace(duration=args.duration)
        runs = {"paper": base,
                "log-cholesky": base.replace(parameter_space="log-cholesky", model=START)}
        for label, scenario in runs.items():
            built = scenario.build()
            result = built.run()
            dyn = built.controller.space.dynamics  # the controller's model: the same kinematics
            paper = make_parameter_space("paper", dyn)
            truth = paper.parameters_of(built.plant.dynamics)
            thetas = result.theta_hat
            if label == "log-cholesky":
                thetas = paper_coordinates(built.controller.space, paper, thetas)
            error = np.linalg.norm(thetas[-1] - truth) / np.linalg.norm(truth)
            report = result.metadata["physical_consistency"]
            print(f"| {name} | {label} | {np.max(result.max_abs_error(2.0)):.3g} | "
                  f"{np.max(np.abs(result.e[-1])):.3g} | {100 * error:.3g} % | "
                  f"{report['min_eig_H_hat']:.4g} | {report['links_consistent']} |")
            rows = [min(int(np.searchsorted(result.t, t - 1e-9)), len(result.t) - 1)
                    for t in TIMES]
            moves.append((name, label, [(float(result.t[k]), thetas[k]) for k in rows]))
            if label == "log-cholesky":
                p = report["parametrization"]
                extra = (f"fixed {p['fixed_links']}, moved inside {p['moved_inside']}, true "
                         f"singular {report['singular_true_links']}")
        print()
    print(f"log-cholesky runs: {extra}\n")
    print("| scenario | space | " + " | ".join(f"Θ^ at {t:g} s" for t in TIMES) + " |")
    # (the last logged row is at duration − δt)
    print("|---|---|" + "---|" * len(TIMES))
    for name, label, rows in moves:
        cells = ["[" + ", ".join(f"{x:.1f}" for x in theta) + "]" for _, theta in rows]
        print(f"| {name} | {label} | " + " | ".join(cells) + " |")
    print(f"\ntrue Θ = {np.round(truth, 3).tolist()}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
