"""Reproduce the paper's four scenarios and print the headline numbers.

    python examples/reproduce_paper.py            # 20 s each, as in the paper
    python examples/reproduce_paper.py 4          # shorter runs
"""

import sys

import numpy as np

from adaptive_rfpt.robots import PAPER_FROM_MODEL
from adaptive_rfpt.scenarios import run_scenario


def main(duration: float = 20.0) -> dict:
    transient = min(2.0, duration / 2)
    late = {}
    for name in ("paper-nominal", "paper-nominal-rfpt", "paper-lugre", "paper-lugre-rfpt"):
        result = run_scenario(name, duration=duration, log_every=10)
        err = result.max_abs_error(transient)[PAPER_FROM_MODEL]  # paper order q1, q2, q3
        late[name] = err.max()
        theta = np.array2string(result.theta_hat[-1], precision=1)
        print(f"{name:20s} max|e| after {transient:g} s (q1, q2, q3): "
              f"{np.array2string(err, precision=2)}   Θ^ = {theta}")
    print(f"RFPT improves tracking {late['paper-nominal'] / late['paper-nominal-rfpt']:.0f}x "
          f"without disturbance, {late['paper-lugre'] / late['paper-lugre-rfpt']:.0f}x with LuGre")
    return late


if __name__ == "__main__":
    main(float(sys.argv[1]) if len(sys.argv) > 1 else 20.0)
