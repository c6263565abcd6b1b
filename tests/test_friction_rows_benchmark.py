"""benchmarks/friction_rows.py: the batch fits of a logged ur5-lugre run."""

from __future__ import annotations

import numpy as np


def test_the_filter_and_the_reversals(load_benchmark):
    bench = load_benchmark("friction_rows")
    u = np.arange(1.0, 5.0)
    np.testing.assert_allclose(bench.first_order(u, 0.5, start=2.0),
                               [1.5, 1.75, 2.375, 3.1875], rtol=1e-15)
    t = np.arange(6) * 0.1
    np.testing.assert_allclose(bench.since_reversal(t, np.array([1, 1, -1, -1, -1, 2.0])),
                               [np.inf, np.inf, 0.0, 0.1, 0.2, 0.0], atol=1e-15)
    assert np.all(np.isinf(bench.since_reversal(t, np.ones(6))))


def test_a_short_run_is_fitted_exactly_after_the_bristles_start(load_benchmark, capsys):
    """0.4 s: the elbow slides without a reversal, so from 0.2 s the columns hold LuGre
    exactly (steady sliding); from 0 the bristle's start (z = 0 on a moving joint) is in."""
    rows = load_benchmark("friction_rows").main(["--duration", "0.4", "--speeds", "0.1",
                                                 "--guards", "0.05"])
    out = capsys.readouterr().out
    assert "| samples | selection (elbow rows left out) |" in out
    by = {(r["samples"], r["selection"]): r for r in rows}
    assert by[("raw", "none")]["error"] < 1e-8
    np.testing.assert_allclose([by[("raw", "none")]["F_v"], by[("raw", "none")]["F_c"]],
                               [0.4, 3.0], rtol=1e-8)
    assert by[("raw", "none, from 0")]["error"] > 1.0
    assert len(rows) == 1 + 1 + 2 + 1 + 1 + 4
