"""The compiled fast path of the control cycle (issue 7).

- numba-compiled kernels == the same kernels as plain Python, bit for bit;
- fast path == NumPy loop to rtol 1e-12 on settings the reference file does
  not cover (full and split-gravity spaces, viscous friction, scaling, no
  RFPT, no tuning), the controller's state after the run, a divergence;
- which runs take it, and the opt-out.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from adaptive_rfpt.controllers import RobotController, modified_slotine_li_rfpt
from adaptive_rfpt.controllers._kernels import HAVE_NUMBA, NO_NUMBA_ENV
from adaptive_rfpt.controllers.rfpt import RFPTDeformation
from adaptive_rfpt.controllers.tuning import GeometricTuning, LyapunovTuning
from adaptive_rfpt.disturbances import LuGreFriction, ViscousCoulombFriction
from adaptive_rfpt.dynamics import make_parameter_space
from adaptive_rfpt.scenarios import PAPER_GAINS, run_scenario
from adaptive_rfpt.simulation import ARRAYS, DivergenceError, Plant, simulate
from adaptive_rfpt.trajectories import SumOfSines

ROOT = Path(__file__).resolve().parents[2]
needs_numba = pytest.mark.skipif(not HAVE_NUMBA, reason="numba not installed or disabled")

AMPS = [[0.3, 0.1], [0.2, 0.1], [0.3, 0.05], [0.2, 0.1], [0.3, 0.1], [0.2, 0.1]]
FREQS = [[0.7, 2.3], [1.1, 3.1], [0.5, 1.7], [0.9, 2.9], [1.3, 0.4], [0.6, 1.9]]
OFFSETS = [0.0, -1.0, 1.2, -0.5, 0.8, 0.0]

_SCRIPT = """
import json, sys
import numpy as np
from adaptive_rfpt.scenarios import run_scenario
res = run_scenario("paper-lugre-rfpt", duration=0.02, log_every=3, fast=True)
assert res.metadata["fast"]
print(json.dumps({k: np.asarray(getattr(res, k)).tolist() for k in sys.argv[1:]}))
"""


def _close(a, b, keys=ARRAYS):
    for key in keys:
        x, y = np.asarray(getattr(a, key)), np.asarray(getattr(b, key))
        assert x.shape == y.shape, key
        scale = float(np.max(np.abs(y))) if y.size else 0.0
        np.testing.assert_allclose(x, y, rtol=1e-12, atol=1e-12 * scale, err_msg=key)


@needs_numba
def test_compiled_kernels_equal_the_plain_python_kernels_bit_for_bit():
    keys = list(ARRAYS)
    env = dict(os.environ, **{NO_NUMBA_ENV: "1"})
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    out = subprocess.run([sys.executable, "-c", _SCRIPT, *keys], env=env, check=True,
                         capture_output=True, text=True).stdout
    plain = json.loads(out)
    compiled = run_scenario("paper-lugre-rfpt", duration=0.02, log_every=3, fast=True)
    for key in keys:
        np.testing.assert_array_equal(np.asarray(getattr(compiled, key)),
                                      np.asarray(plain[key]), err_msg=key)


def _arm_run(dyn, space_name, *, fast, friction=(), rfpt=True, tuning="gs", scaling=False,
             duration=0.01, K_c=-1e7):
    space = make_parameter_space(space_name, dyn)
    theta0 = space.true_parameters() * 1.1
    gains = dict(PAPER_GAINS)
    controller = RobotController(
        space, theta0, Lambda=gains["Lambda"], K_D=gains["K_D"],
        rfpt=RFPTDeformation(K_c=K_c) if rfpt else None,
        tuning=GeometricTuning(alpha=0.5, scaling=scaling) if tuning == "gs" else None,
    )
    traj = SumOfSines(AMPS, FREQS, offsets=OFFSETS)
    result = simulate(Plant(dyn, friction=friction), controller, traj, duration=duration,
                      log_every=4, fast=fast)
    return result, controller


@pytest.mark.parametrize(
    "space_name, options",
    [
        ("full", {}),
        ("split-gravity", {"scaling": True}),
        ("base-split-gravity", {"rfpt": False}),
        ("base", {"tuning": None}),
        ("base", {"friction": (ViscousCoulombFriction([1, 2], viscous=2.0, coulomb=1.0),
                               LuGreFriction([2], sigma0=1e3, sigma1=30.0, Fc=1.0, Fs=1.5,
                                             vs=0.1))}),
    ],
)
def test_fast_path_equals_the_numpy_loop(ur5_dyn, space_name, options):
    fast, c_fast = _arm_run(ur5_dyn, space_name, fast=True, **options)
    slow, c_slow = _arm_run(ur5_dyn, space_name, fast=False, **options)
    assert fast.metadata["fast"] and not slow.metadata["fast"]
    _close(fast, slow)
    # the controller's state after the run
    np.testing.assert_allclose(c_fast.theta, c_slow.theta, rtol=1e-12)
    np.testing.assert_allclose(c_fast.metric.xi, c_slow.metric.xi, rtol=1e-12, atol=1e-18)
    if c_slow.rfpt is not None:
        np.testing.assert_allclose(c_fast.rfpt.r, c_slow.rfpt.r, rtol=1e-10)
        assert c_fast.rfpt.cycle == c_slow.rfpt.cycle
        assert fast.metadata["rfpt_monitor"] == slow.metadata["rfpt_monitor"]


def test_a_divergence_stops_both_loops_alike(ur5_dyn):
    # K_c of the wrong sign: the RFPT iteration diverges at once.
    errors = []
    for fast in (True, False):
        with pytest.raises(DivergenceError) as info:
            _arm_run(ur5_dyn, "base", fast=fast, duration=0.5, K_c=1e7)
        errors.append(info.value)
    a, b = (e.result for e in errors)
    assert str(errors[0]) == str(errors[1])
    assert a.status == b.status == "diverged" and len(a.t) == len(b.t)
    n = len(a.t) - 1  # the last row may hold the exploding numbers
    np.testing.assert_allclose(a.q[:n], b.q[:n], rtol=1e-9, atol=1e-12)
    assert a.metadata["rfpt_monitor"]["count"] == b.metadata["rfpt_monitor"]["count"]


def test_which_runs_take_the_fast_path(ur5_dyn):
    space = make_parameter_space("base", ur5_dyn)
    theta0 = space.true_parameters()
    traj = SumOfSines(AMPS, FREQS, offsets=OFFSETS)
    c = modified_slotine_li_rfpt(space, theta0, **PAPER_GAINS)
    run = dict(duration=1e-3, dt=1e-4)
    res = simulate(Plant(ur5_dyn), c, traj, **run)
    assert res.metadata["fast"] is HAVE_NUMBA
    assert simulate(Plant(ur5_dyn), c, traj, fast=False, **run).metadata["fast"] is False
    assert simulate(Plant(ur5_dyn), c, traj, integrator="rk4", **run).metadata["fast"] is False
    with pytest.raises(ValueError, match="does not fit the fast path: integrator"):
        simulate(Plant(ur5_dyn), c, traj, integrator="rk4", fast=True, **run)
    lyapunov = RobotController(space, theta0, tuning=LyapunovTuning(1.0))
    with pytest.raises(ValueError, match="Gram-Schmidt"):
        simulate(Plant(ur5_dyn), lyapunov, traj, fast=True, **run)
    c.rfpt.monitor(fallback="reset")
    with pytest.raises(ValueError, match="fallback"):
        simulate(Plant(ur5_dyn), c, traj, fast=True, **run)
