"""The kernels of physically consistent parameters give the same bits compiled
(numba) and as plain Python (ADAPTIVE_RFPT_NO_NUMBA=1)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from adaptive_rfpt.kernels import NO_NUMBA_ENV, NUMBA_ENABLED

ROOT = Path(__file__).resolve().parents[2]

#: Evaluates every kernel on seeded inputs; run here and in a plain-Python child.
_SCRIPT = """
import sys
import numpy as np
from adaptive_rfpt import kernels
from adaptive_rfpt.dynamics import log_cholesky as lc, pseudo_inertia as pi
from adaptive_rfpt.dynamics import symmetric_matrices as sm

def outputs():
    rng = np.random.default_rng(7)
    eta = rng.standard_normal((6, 10)) * 2.0
    out = {"numba": np.array([kernels.NUMBA_ENABLED])}
    out["phi"] = np.empty((6, 10)); lc.log_cholesky_parameters(eta, out["phi"])
    out["jac"] = np.empty((6, 10, 10)); lc.log_cholesky_jacobian(eta, out["jac"])
    out["eta"] = np.empty((6, 10)); lc.log_cholesky_coordinates(out["phi"], out["eta"])
    out["J"] = np.empty((6, 4, 4)); pi.pseudo_inertias(out["phi"], out["J"])
    out["phi_back"] = np.empty((6, 10)); pi.parameters_of_pseudo_inertias(out["J"], out["phi_back"])
    out["min"] = np.empty(6); sm.smallest_eigenvalues(out["J"], out["min"])
    A = rng.standard_normal((4, 4)); A = A + A.T
    out["w"], out["V"] = np.empty(4), np.empty((4, 4)); sm.symmetric_eigen(A, out["w"], out["V"])
    out["exp"] = np.empty((4, 4)); sm.symmetric_exp(A, out["exp"])
    out["sqrt"] = np.empty((4, 4)); sm.symmetric_sqrt(out["J"][0], out["sqrt"])
    out["chol"] = np.zeros((4, 4)); sm.cholesky(out["J"][1], 0.0, out["chol"])
    out["inv"] = np.empty((4, 4)); sm.spd_inverse(out["J"][2], out["inv"])
    G = rng.standard_normal((6, 4, 4)); G = G + G.transpose(0, 2, 1)
    out["step"] = np.empty((6, 4, 4)); sm.exponential_map_step(out["J"], G, 0.05, out["step"])
    return out

if __name__ == "__main__":
    np.savez(sys.argv[1], **outputs())
"""


@pytest.mark.skipif(not NUMBA_ENABLED, reason="numba is not installed or switched off")
def test_compiled_kernels_equal_plain_python_bit_for_bit(tmp_path):
    script = tmp_path / "kernels_script.py"
    script.write_text(_SCRIPT)
    env = dict(os.environ, **{NO_NUMBA_ENV: "1"})
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    subprocess.run([sys.executable, str(script), str(tmp_path / "plain.npz")], env=env,
                   check=True, capture_output=True, text=True)
    plain = dict(np.load(tmp_path / "plain.npz"))
    namespace: dict = {}
    exec(compile(_SCRIPT, str(script), "exec"), namespace)
    compiled = namespace["outputs"]()
    assert compiled.pop("numba")[0] and not plain.pop("numba")[0]
    assert set(compiled) == set(plain)
    for key, value in compiled.items():
        assert np.all(np.isfinite(value)), key
        np.testing.assert_array_equal(value, plain[key], err_msg=key)
