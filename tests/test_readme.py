"""The README's Python examples run as written (in order, one namespace)."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

README = Path(__file__).resolve().parents[1] / "README.md"


def python_blocks() -> list[str]:
    return re.findall(r"```python\n(.*?)```", README.read_text(encoding="utf-8"), flags=re.S)


def test_readme_python_examples_run(tmp_path, monkeypatch):
    blocks = python_blocks()
    assert len(blocks) >= 3, "the README lost its Python examples"
    monkeypatch.chdir(tmp_path)
    namespace: dict = {}
    for block in blocks:
        exec(compile(block, str(README), "exec"), namespace)
    assert (tmp_path / "nominal-rfpt.npz").is_file() and (tmp_path / "replay.html").is_file()
    # The hand-composed ur5 run tracks, and the one-cycle loop continues from it.
    assert np.max(namespace["result"].max_abs_error(1.0)) < 1e-2
    out = namespace["out"]
    np.testing.assert_allclose(out.t, 999 * 1e-4, rtol=1e-12)
    assert np.all(np.isfinite(out.tau)) and np.max(np.abs(out.e)) < 1e-2
