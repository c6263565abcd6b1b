"""benchmarks/convergence.py --quick runs, prints its tables and writes its figure."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest
from matplotlib.image import imread

SCRIPT = Path(__file__).resolve().parents[1] / "benchmarks" / "convergence.py"


def _benchmark():
    spec = importlib.util.spec_from_file_location("convergence_benchmark", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.slow
def test_quick_mode_prints_the_tables_and_writes_the_figure(tmp_path, capsys):
    bench = _benchmark()
    code = bench.main(["--quick", "--controllers", "no-such-law", "modified-slotine-li-rfpt",
                       "--figure-dir", str(tmp_path), "--json", str(tmp_path / "rows.json")])
    assert code == 0
    out = capsys.readouterr().out
    assert "the controller registry has no 'no-such-law': skipped" in out
    for title in ("### Targets", "### Interval excitation: hold_after = 0.1 s",
                  "### Medians over 2 seeded model errors"):
        assert title in out
    rows = json.loads((tmp_path / "rows.json").read_text())
    assert [r["status"] for r in rows] == ["completed"] * 4
    first = rows[0]
    # the 1.5x model starts 50 % off and learns a little in 0.3 s
    assert 0.3 < first["parameter_error"][-1] < first["parameter_error"][0] < 0.5
    assert 0.2 < first["torque_error"][0] < 0.5
    assert 0 < first["max_abs_error"] < 1e-3
    assert {r["seed"] for r in rows} == {None, 0, 1}
    assert imread(tmp_path / "convergence_ur5.png").shape[0] > 500


def test_set_changes_every_run_and_the_friction_columns_are_reported(tmp_path, capsys):
    """``--set`` reaches the scenario of each run: friction columns at the elbow appear
    in the space, and their estimates at the end are printed and kept."""
    bench = _benchmark()
    code = bench.main(["--quick", "--controllers", "modified-slotine-li-rfpt", "--seeds", "0",
                       "--duration", "0.1", "--times", "0.1", "--torque-times", "0.1",
                       "--figure-dir", str(tmp_path), "--json", str(tmp_path / "rows.json"),
                       "--set", 'parameter_space={kind="base", viscous=["elbow_joint"], '
                       'coulomb=["elbow_joint"]}'])
    assert code == 0
    out = capsys.readouterr().out
    assert "--set parameter_space=" in out
    assert "friction columns at the end, ur5 modified-slotine-li-rfpt: elbow_joint.F_v" in out
    rows = json.loads((tmp_path / "rows.json").read_text())
    assert {r["status"] for r in rows} == {"completed"}
    estimates = rows[0]["friction_estimates"]
    assert set(estimates) == {"elbow_joint.F_v", "elbow_joint.F_c"}
    # the plant has no friction: estimated from 0, they stay small in 0.1 s
    assert all(abs(v) < 1.0 for v in estimates.values()), estimates


def test_a_non_base_space_is_measured_by_its_base_parameters(ur5_dyn):
    """In the log-cholesky space (the full parameters) the error is ``‖K (Θ^ − Θ)‖ /
    ‖K Θ‖``: a move along an unidentifiable direction is no error, 1.1 Θ is 10 % off."""
    from types import SimpleNamespace

    import numpy as np

    from adaptive_rfpt.dynamics import BaseSpace, make_parameter_space

    bench = _benchmark()
    space = make_parameter_space("log-cholesky", ur5_dyn)
    theta = space.true_parameters()
    K = BaseSpace(space).K
    unseen = np.linalg.svd(K)[2][-1]  # a direction K does not see
    np.testing.assert_allclose(K @ unseen, 0.0, atol=1e-9)
    result = SimpleNamespace(theta_true=theta,
                             theta_hat=np.array([theta + unseen, 1.1 * theta]),
                             parameter_error=lambda: None)
    error = bench.base_parameter_error(result, space)
    np.testing.assert_allclose(error, [0.0, 0.1], atol=1e-9)
    base = make_parameter_space("base", ur5_dyn)
    own = SimpleNamespace(parameter_error=lambda: np.array([0.25]), theta_true=None)
    np.testing.assert_array_equal(bench.base_parameter_error(own, base), [0.25])
