"""benchmarks/zoo.py with a controller, a model error and ``--set``: its table gives the
parameter error at the given times and at the end."""

from __future__ import annotations

import importlib.util
import json
import sys
from pathlib import Path

SCRIPT = Path(__file__).resolve().parents[1] / "benchmarks" / "zoo.py"


def _benchmark():
    spec = importlib.util.spec_from_file_location("zoo_benchmark", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    sys.modules["zoo_benchmark"] = module  # its worker processes find measure() by name
    spec.loader.exec_module(module)
    return module


def test_controller_model_error_and_set_reach_the_run(tmp_path, capsys):
    bench = _benchmark()
    code = bench.main(["--duration", "0.05", "--robots", "double_pendulum", "--model-error",
                       "1.5", "--controller", "modified-slotine-li-rfpt", "--times", "0.01",
                       "--set", "controller=composite-slotine-li-rfpt",
                       "--json", str(tmp_path / "rows.json")])
    assert code == 0
    out = capsys.readouterr().out
    assert "--model-error 1.5, --set controller=composite-slotine-li-rfpt" in out
    assert "Θ^ error at 0.01 s / end" in out
    (row,) = json.loads((tmp_path / "rows.json").read_text())
    assert row["status"] == "completed"
    assert row["controller"] == "composite-slotine-li-rfpt"  # --set comes last
    assert 0 < row["max_abs_error"] < 1e-2
    early, end = row["parameter_error"]
    # the 1.5x model starts 50 % off; the composite law learns the double pendulum's
    # 6 base parameters within a few hundredths of a second
    assert 0.05 < early < 0.5
    assert end < 0.5 * early
    assert 0.0 <= row["saturated_share"] <= 1.0
