"""The latency figure of a paced run: histograms of the compute latency (read →
send) and of the period, with the deadline marked."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from .runner import RealtimeRun


def latency_figure(run: RealtimeRun, title: str = "") -> Figure:
    """Two log-count histograms [µs]: the latency per cycle and the period between
    reads, each with its p50 / p99.9 / max and the period ``T`` as a line."""
    fig = Figure(figsize=(9.0, 3.6), layout="constrained")
    T_us = 1e6 * run.result.dt
    timing = run.timing()
    for ax, values, key, label in (
            (fig.add_subplot(1, 2, 1), run.latency, "latency_us", "latency read → send [µs]"),
            (fig.add_subplot(1, 2, 2), run.period, "period_us", "period between reads [µs]")):
        us = 1e6 * values[np.isfinite(values)]
        if us.size:
            ax.hist(us, bins=100, color="tab:blue", log=True)
        ax.axvline(T_us, color="tab:red", lw=1.0, label=f"period T = {T_us:g} µs")
        stats = timing[key]
        if stats["p50"] is not None:
            ax.set_title(f"p50 {stats['p50']:.0f}, p99.9 {stats['p999']:.0f}, "
                         f"max {stats['max']:.0f} µs", fontsize=9)
        ax.set_xlabel(label)
        ax.set_ylabel("cycles")
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
    fig.suptitle(f"{title + ': ' if title else ''}{timing['cycles']} cycles, "
                 f"{timing['deadline_misses']} deadline misses", fontsize=10)
    return fig


__all__ = ["latency_figure"]
