"""The summary figure of a sweep (PNG, matplotlib's Agg backend).

The objective (by default the worst joint's max |e| after the transient)
against each axis, one panel per axis; with exactly two grid axes and no
random ones, a heat map over the grid instead. Diverged points are red crosses
(heat map: crossed cells), failed ones grey triangles, at the top of a panel;
the best point (lowest objective among the completed) is a star.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

#: At most this many axis panels.
MAX_PANELS = 9


def summary_figure(rows: list[dict[str, Any]], spec, path: Path, *, objective: str,
                   best: dict[str, Any] | None = None) -> Path:
    """Draw the figure of ``rows`` (the sweep's table) to ``path``."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure  # no pyplot state

    title = f"{spec.name}: {_label(objective)} after {spec.transient:g} s"
    if len(spec.grid) == 2 and not spec.random:
        fig = Figure(figsize=(7.5, 6.0), layout="constrained")
        _heat_map(fig.add_subplot(), rows, spec.grid, objective, best)
    else:
        axes = spec.axes[:MAX_PANELS]
        count = max(1, len(axes))
        cols = min(3, count)
        nrows = math.ceil(count / cols)
        fig = Figure(figsize=(4.6 * cols, 3.6 * nrows + 0.4), layout="constrained")
        for i in range(count):
            ax = fig.add_subplot(nrows, cols, i + 1)
            if axes:
                _scatter(ax, rows, axes[i], objective, best)
            else:
                _scatter(ax, rows, None, objective, best)
    FigureCanvasAgg(fig)
    fig.suptitle(title)
    from ..atomic import atomic_path

    path = Path(path)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    return path


def _label(metric: str) -> str:
    return {
        "max_abs_error": "max |e| (worst joint)",
        "rms_error": "RMS e (worst joint)",
        "parameter_error_final": "final relative parameter error",
        "wall_time": "wall time [s]",
    }.get(metric, metric)


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float, np.number)) and not isinstance(value, (bool, np.bool_))


def _positions(values: list[Any]) -> tuple[np.ndarray, list[str] | None]:
    """x positions of axis values: the values themselves, or categories."""
    if values and all(_is_number(v) for v in values):
        return np.asarray(values, dtype=float), None
    labels: list[str] = []
    index = []
    for v in values:
        text = _short(v)
        if text not in labels:
            labels.append(text)
        index.append(labels.index(text))
    return np.asarray(index, dtype=float), labels


def _short(value: Any, limit: int = 18) -> str:
    if isinstance(value, str):
        text = value
    elif isinstance(value, float):
        text = f"{value:.6g}"
    else:
        text = repr(value)
    return text if len(text) <= limit else text[: limit - 1] + "…"


def _objective(row: dict[str, Any], objective: str) -> float:
    value = row.get(objective)
    return float(value) if _is_number(value) else math.nan


def _scatter(ax, rows, axis, objective, best) -> None:
    from matplotlib.transforms import blended_transform_factory

    values = [row.get(axis.path) if axis is not None else 0 for row in rows]
    x, labels = _positions(values)
    y = np.array([_objective(row, objective) for row in rows])
    status = np.array([row.get("status") for row in rows])
    ok = (status == "completed") & np.isfinite(y)
    ax.plot(x[ok], y[ok], "o", color="tab:blue", ms=5, alpha=0.8, label="completed")
    positive = ok & (y > 0)
    if positive.any() and positive.sum() == ok.sum():
        ax.set_yscale("log")
    top = blended_transform_factory(ax.transData, ax.transAxes)
    lost = (status == "lost-tracking") & np.isfinite(y)
    if lost.any():
        ax.plot(x[lost], y[lost], "s", color="tab:orange", ms=5, alpha=0.8,
                label="lost tracking")
    for mask, marker, color, name in ((status == "diverged", "x", "tab:red", "diverged"),
                                      (status == "failed", "v", "0.5", "failed")):
        if mask.any():
            ax.plot(x[mask], np.full(mask.sum(), 0.96), marker, color=color, ms=8,
                    transform=top, clip_on=False, label=name)
    if best is not None:
        i = next((k for k, row in enumerate(rows) if row.get("key") == best.get("key")), None)
        if i is not None and ok[i]:
            ax.plot([x[i]], [y[i]], "*", color="gold", mec="k", ms=14, label="best")
    if axis is not None:
        ax.set_xlabel(axis.path)
        if labels is not None:
            ax.set_xticks(range(len(labels)), labels, rotation=20)
        elif axis.log and np.all(x > 0):
            ax.set_xscale("log")
        elif axis.log and np.all(x < 0):
            ax.set_xscale("symlog", linthresh=float(np.min(np.abs(x))))
    else:
        ax.set_xticks([])
        ax.set_xlabel("the base scenario (no axes)")
    ax.set_ylabel(_label(objective))
    ax.grid(True, which="both", alpha=0.3)
    if ok.any() or (status != "completed").any():
        ax.legend(fontsize="small", loc="best")


def _heat_map(ax, rows, grid, objective, best) -> None:
    a, b = grid
    a_labels = [_short(v, 12) for v in a.values]
    b_labels = [_short(v, 12) for v in b.values]
    cells = np.full((len(a.values), len(b.values)), np.nan)
    marks: list[tuple[int, int, str]] = []
    lookup_a = {_short(v, 12): i for i, v in enumerate(a.values)}
    lookup_b = {_short(v, 12): j for j, v in enumerate(b.values)}
    best_cell = None
    for row in rows:
        i = lookup_a.get(_short(row.get(a.path), 12))
        j = lookup_b.get(_short(row.get(b.path), 12))
        if i is None or j is None:
            continue
        if row.get("status") == "completed":
            cells[i, j] = _objective(row, objective)
            if best is not None and row.get("key") == best.get("key"):
                best_cell = (i, j)
        else:
            marks.append((i, j, row.get("status", "")))
    finite = np.isfinite(cells)
    use_log = finite.any() and np.all(cells[finite] > 0)
    shown = np.where(finite, np.log10(np.where(finite & (cells > 0), cells, 1.0)), np.nan) \
        if use_log else cells
    image = ax.imshow(shown, origin="lower", aspect="auto", cmap="viridis")
    bar = ax.figure.colorbar(image, ax=ax)
    bar.set_label(("log10 " if use_log else "") + _label(objective))
    symbols = {"diverged": ("×", "tab:red"), "lost-tracking": ("○", "tab:orange")}
    for i, j, status in marks:
        symbol, color = symbols.get(status, ("?", "0.3"))
        ax.text(j, i, symbol, ha="center", va="center", color=color, fontsize=16)
    for i in range(cells.shape[0]):
        for j in range(cells.shape[1]):
            if finite[i, j]:
                below = 0.25 if best_cell == (i, j) else 0.0
                ax.text(j, i - below, f"{cells[i, j]:.2g}", ha="center", va="center",
                        fontsize=7, color="w")
    if best_cell is not None:
        ax.plot([best_cell[1]], [best_cell[0]], "*", color="gold", mec="k", ms=16)
    ax.set_yticks(range(len(a_labels)), a_labels)
    ax.set_xticks(range(len(b_labels)), b_labels, rotation=20)
    ax.set_ylabel(a.path)
    ax.set_xlabel(b.path)
    ax.set_title("× diverged, ○ lost tracking, ? failed, ★ best", fontsize="small")
