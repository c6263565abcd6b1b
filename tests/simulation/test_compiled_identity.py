"""Compiled and plain-Python laws give the same numbers, bit for bit.

Two fresh processes run the same short runs, one with numba and one with
``ADAPTIVE_RFPT_NO_NUMBA=1`` (numba not imported, every law plain Python):
0.5 s of each paper scenario, 0.1 s of the ``ur5`` built-in (inertia
safeguard, effort limits, a full K_D matrix), 0.1 s of a run with the
sensor model (quantisation, noise, delay and one fault of each type), and
the physically consistent adaptation (docs/method.md §16): the ur5 in
log-Cholesky coordinates and with the natural law, the paper plant in the
log-cholesky space (a fixed link, a start moved inside the cone), and the
ur5 with free joint columns (armature, viscous) under both laws; the ur5 with
the Gram-Schmidt law's memory of data (docs/method.md §8), in the base space and
in log-Cholesky coordinates.
Every logged array must be equal, and so must the reports in the metadata.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from adaptive_rfpt.kernels import NO_NUMBA_ENV
from adaptive_rfpt.simulation import ARRAYS

ROOT = Path(__file__).resolve().parents[2]

SCRIPT = """
import json, sys
import numpy as np
from adaptive_rfpt.scenarios import get_scenario

SENSOR = {"q_resolution": 1e-5, "dq_resolution": 1e-4, "q_noise": 1e-5, "dq_noise": 1e-3,
          "delay": 1, "cutoff": 200.0, "seed": 7,
          "faults": [{"type": "nan", "start": 0.02, "cycles": 5, "joints": [1]},
                     {"type": "drop", "start": 0.04, "cycles": 10},
                     {"type": "freeze", "start": 0.06, "cycles": 20, "joints": [0]}]}
RUNS = {name: get_scenario(name).replace(duration=0.5)
        for name in ("paper-nominal", "paper-nominal-rfpt", "paper-lugre", "paper-lugre-rfpt")}
RUNS["ur5"] = get_scenario("ur5").replace(duration=0.1)
RUNS["sensor"] = get_scenario("paper-lugre-rfpt").replace(duration=0.1, sensor=SENSOR)
# docs/method.md §16: the log-Cholesky coordinates and the natural law.
BAD = {"perturbation": {"mass_range": [0.3, 3.0], "sigma": 0.3, "com_sigma": 0.03, "seed": 2}}
RUNS["ur5-log-cholesky"] = get_scenario("ur5").replace(
    duration=0.1, parameter_space="log-cholesky", model=BAD)
RUNS["ur5-natural"] = get_scenario("ur5").replace(
    duration=0.1, controller="natural-slotine-li-rfpt", parameter_space="log-cholesky",
    model=BAD)
# Free columns (armature, viscous friction) beside the link blocks, in both kinds.
FREE = {"kind": "log-cholesky", "armature": "all", "viscous": "all"}
for controller in ("natural-slotine-li", "modified-slotine-li"):
    RUNS[f"ur5-free-{controller}"] = get_scenario("ur5").replace(
        duration=0.03, controller=controller, parameter_space=FREE, model=BAD)
RUNS["paper-log-cholesky"] = get_scenario("paper-nominal").replace(
    duration=0.2, parameter_space="log-cholesky",
    model={"parameters": {"M": 60.0, "m": 20.0, "theta": 50.0}})
# docs/method.md §8: the Gram-Schmidt law's memory of data (full after three offers).
UR5 = get_scenario("ur5")
RUNS["ur5-memory"] = UR5.replace(duration=0.02,
                                 gains={**UR5.gains, "history": 3, "select_every": 20})
RUNS["ur5-memory-log-cholesky"] = RUNS["ur5-memory"].replace(parameter_space="log-cholesky")
REPORTS = ("rfpt_monitor", "rfpt_warnings", "saturation", "sensor_faults", "safeguard",
           "physical_consistency", "geometric_memory", "compiled")
arrays, reports = {}, {}
for name, scenario in RUNS.items():
    result = scenario.run()
    for key in sys.argv[2:]:
        arrays[f"{name}/{key}"] = getattr(result, key)
    reports[name] = {k: result.metadata.get(k) for k in REPORTS}
np.savez(sys.argv[1], **arrays)
print(json.dumps(reports))
"""


def _run(path: Path, no_numba: bool) -> dict:
    env = dict(os.environ)
    env.pop(NO_NUMBA_ENV, None)
    if no_numba:
        env[NO_NUMBA_ENV] = "1"
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    done = subprocess.run([sys.executable, "-c", SCRIPT, str(path), *ARRAYS], env=env,
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.strip().splitlines()[-1])


@pytest.mark.slow
def test_compiled_and_plain_python_runs_are_identical(tmp_path):
    compiled = _run(tmp_path / "compiled.npz", no_numba=False)
    plain = _run(tmp_path / "plain.npz", no_numba=True)
    for name in compiled:
        assert compiled[name].pop("compiled") is True, name
        assert plain[name].pop("compiled") is False, name
    assert compiled == plain
    assert compiled["ur5"]["safeguard"]["checks"] > 0
    for name in ("ur5-memory", "ur5-memory-log-cholesky"):
        memory = compiled[name]["geometric_memory"]
        assert memory["count"] == 3 and memory["memory_steps"] == 10, name
    assert sum(compiled["sensor"]["sensor_faults"]["injected"].values()) > 0
    with np.load(tmp_path / "compiled.npz") as a:
        for controller in ("natural-slotine-li", "modified-slotine-li"):
            theta = a[f"ur5-free-{controller}/theta_hat"]
            assert np.ptp(theta[:, 60:], axis=0).max() > 0.0, controller  # free columns moved
    with np.load(tmp_path / "compiled.npz") as a, np.load(tmp_path / "plain.npz") as b:
        assert sorted(a.files) == sorted(b.files) and len(a.files) == 13 * len(ARRAYS)
        for key in a.files:
            assert a[key].size > 0, key
            np.testing.assert_array_equal(a[key], b[key], err_msg=key)
