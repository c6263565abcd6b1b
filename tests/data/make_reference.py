"""Regenerate ``reference_paper_lugre_rfpt.npz``: short runs that pin the loop's numbers.

Run from the repository root:  python tests/data/make_reference.py

The file holds three short runs (see :func:`reference_runs`):
``paper-lugre-rfpt`` and ``paper-nominal`` for 0.2 s with one log row every
10 cycles, and 0.05 s of a hand-built ``modified-slotine-li-rfpt`` controller
on the ur5 in the base space (controller model: the ur5 with masses × 1.2),
one row every 10 cycles. ``tests/simulation/test_reference_result.py`` checks
that the current code reproduces them to rtol 1e-12. Regenerate only when a
change of results is intended, and say so in the commit.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from adaptive_rfpt.controllers import modified_slotine_li_rfpt
from adaptive_rfpt.dynamics import RigidBodyDynamics, make_parameter_space
from adaptive_rfpt.robots import load_robot
from adaptive_rfpt.robots.perturbation import perturbed
from adaptive_rfpt.scenarios import PAPER_GAINS, run_scenario
from adaptive_rfpt.simulation import ARRAYS, Plant, simulate
from adaptive_rfpt.trajectories import SumOfSines

PATH = Path(__file__).with_name("reference_paper_lugre_rfpt.npz")

#: The ur5 run's nominal motion: two sines per joint around a bent pose.
UR5_AMPLITUDES = [[0.3, 0.1], [0.2, 0.1], [0.3, 0.05], [0.2, 0.1], [0.3, 0.1], [0.2, 0.1]]
UR5_FREQUENCIES = [[0.7, 2.3], [1.1, 3.1], [0.5, 1.7], [0.9, 2.9], [1.3, 0.4], [0.6, 1.9]]
UR5_OFFSETS = [0.0, -1.0, 1.2, -0.5, 0.8, 0.0]


def ur5_run(theta0: np.ndarray | None = None):
    """The hand-built ur5 base-space run; returns ``(result, theta0, independent)``.

    ``theta0`` defaults to the base parameters of the perturbed model (a
    least-squares fit); the test passes the stored one so that it checks the
    loop, not the fit.
    """
    robot = load_robot("ur5")
    plant_dyn = RigidBodyDynamics(robot)
    model_dyn = RigidBodyDynamics(perturbed(robot, mass_scale=1.2))
    space = make_parameter_space("base", model_dyn)
    if theta0 is None:
        theta0 = space.from_parent(model_dyn.inertial_parameters())
    gains = {k: v for k, v in PAPER_GAINS.items()}
    controller = modified_slotine_li_rfpt(space, theta0, **gains)
    traj = SumOfSines(UR5_AMPLITUDES, UR5_FREQUENCIES, offsets=UR5_OFFSETS)
    result = simulate(Plant(plant_dyn), controller, traj, duration=0.05, dt=1e-4, log_every=10)
    return result, np.asarray(theta0, dtype=float), np.asarray(space.independent)


def reference_runs(ur5_theta0: np.ndarray | None = None) -> dict[str, np.ndarray]:
    """All arrays of the reference file, keyed ``<run>/<array>`` (the file was made
    with the NumPy loop that preceded the compiled cycle)."""
    arrays: dict[str, np.ndarray] = {}
    for name in ("paper-lugre-rfpt", "paper-nominal"):
        result = run_scenario(name, duration=0.2, log_every=10)
        for key in ARRAYS:
            arrays[f"{name}/{key}"] = getattr(result, key)
    result, theta0, independent = ur5_run(ur5_theta0)
    for key in ARRAYS:
        arrays[f"ur5-base-msl-rfpt/{key}"] = getattr(result, key)
    arrays["ur5-base-msl-rfpt/theta0"] = theta0
    arrays["ur5-base-msl-rfpt/independent"] = independent
    return arrays


def main() -> None:
    arrays = reference_runs()
    np.savez_compressed(PATH, **arrays)
    print(f"wrote {PATH} ({PATH.stat().st_size / 1024:.0f} kB, {len(arrays)} arrays)")


if __name__ == "__main__":
    main()
