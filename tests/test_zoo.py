"""The whole example-robot-data zoo: every fixed-base robot runs modified Slotine-Li +
RFPT under the default settings of ``adaptive-rfpt run --robot NAME`` and tracks.

0.3 s each (``benchmarks/zoo.py`` runs 1 s and times them for the README), in two
worker processes started fresh with one BLAS thread each (two multi-threaded
BLAS libraries on two shared cores slow the base spaces' QR down tenfold).
"""

from __future__ import annotations

import multiprocessing
import os
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pytest

from adaptive_rfpt.robots import fixed_base_robots

DURATION = 0.3
#: After the transient (the first 10 % of a run this short) every joint tracks to this.
TRACKED = 1e-2


def _run(name: str) -> dict:
    from adaptive_rfpt.plotting import transient_time
    from adaptive_rfpt.scenarios import robot_scenario
    from adaptive_rfpt.simulation import DivergenceError

    built = robot_scenario(name, duration=DURATION, log_every=10).build()
    try:
        result = built.run()
    except DivergenceError as exc:
        result = exc.result
    return {"name": name, "status": result.status, "message": result.message,
            "n": result.n, "dim": built.controller.space.dim,
            "joint_columns": [kind for _, kind, _ in built.controller.space.joint_columns],
            "max_abs_error": result.max_abs_error(transient_time(DURATION)).tolist(),
            "saturated": (result.metadata.get("saturation") or {}).get("saturated_cycles")}


@pytest.fixture(scope="module")
def zoo():
    names = fixed_base_robots()
    saved = os.environ.get("OPENBLAS_NUM_THREADS")
    os.environ["OPENBLAS_NUM_THREADS"] = "1"  # read by the fresh workers' numpy
    try:
        with ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("spawn")) as pool:
            return {row["name"]: row for row in pool.map(_run, names)}
    finally:
        if saved is None:
            os.environ.pop("OPENBLAS_NUM_THREADS")
        else:
            os.environ["OPENBLAS_NUM_THREADS"] = saved


@pytest.mark.slow
def test_every_fixed_base_robot_tracks(zoo):
    assert len(zoo) == 31  # example-robot-data 5.0
    failed = {name: (row["status"], row["message"], max(row["max_abs_error"]))
              for name, row in zoo.items()
              if row["status"] != "completed" or not max(row["max_abs_error"]) < TRACKED}
    assert not failed, failed


@pytest.mark.slow
def test_the_zoo_s_special_cases(zoo):
    """talos_arm has its armature columns; tiago_dual runs without its mobile base
    (locked: 101 -> 89 joints); continuous joints (kinova, bravo7, the tiagos, the
    continuous double pendulum) run on their angle."""
    assert zoo["talos_arm"]["joint_columns"] == ["armature"] * 6
    assert zoo["tiago_dual"]["n"] == 89
    for name in ("kinova", "bravo7_no_ee", "double_pendulum_continuous", "tiago"):
        assert zoo[name]["status"] == "completed", name
    assert all(not row["joint_columns"] for name, row in zoo.items() if name != "talos_arm")
    assert np.isfinite([max(row["max_abs_error"]) for row in zoo.values()]).all()
