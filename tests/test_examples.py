"""Every script in examples/ runs (with a short duration) so it never rots."""

import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"

#: script -> (arguments for a short run, text its output must contain)
RUNS = {
    "reproduce_paper.py": (["0.5"], "RFPT improves tracking"),
    "urdf_arm.py": (["0.3"], "base-parameter error"),
    "replay.py": (["0.5", "replay.html"], "wrote replay.html"),
    "robot_loop.py": (["0.3"], "controller latency per cycle [us]: p50"),
    "identify_from_log.py": (["4"], "wrote ident/: parameters.toml, identified.urdf"),
}


def test_every_example_is_exercised():
    assert sorted(p.name for p in EXAMPLES.glob("*.py")) == sorted(RUNS)


@pytest.mark.parametrize("script", sorted(RUNS))
def test_example_runs(script, tmp_path):
    args, expected = RUNS[script]
    done = subprocess.run([sys.executable, str(EXAMPLES / script), *args], cwd=tmp_path,
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert expected in done.stdout
