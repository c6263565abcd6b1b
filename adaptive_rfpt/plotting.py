"""Figures of simulation results (matplotlib, Agg canvas, no pyplot state).

Every function takes :class:`~adaptive_rfpt.simulation.SimulationResult`
objects; the result class lives in a lower layer and knows nothing about
plotting, so from Python write::

    from adaptive_rfpt.plotting import plot_tracking_error, save_figure
    fig = plot_tracking_error(result)          # a matplotlib.figure.Figure
    save_figure(fig, "tracking_error.png")

The figures follow the paper's conventions: one column wide (3.5 in), 8 pt
text, 200 dpi PNG; joints q1 solid, q2 dashed, q3 dense dash; parameters
Θ1..Θ5 solid, dashed, dense dash, dash-dot, dash-dot-dot. For the
cart-beam-hamper the joints appear in the paper's order and names
(q1 beam, q2 hamper, q3 cart, via
:data:`~adaptive_rfpt.robots.cart_beam_hamper.PAPER_FROM_MODEL`); other robots
use the model's order and joint names.

Long logs are thinned for drawing with a peak-preserving decimation (the
minimum and maximum of each of :data:`MAX_POINTS` / 2 time buckets), so a
20-s run at δt = 1e-4 s draws quickly and no spike is lost.
"""

from __future__ import annotations

import json
import os
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from .robots.cart_beam_hamper import JOINT_NAMES as CART_BEAM_HAMPER_JOINTS
from .robots.cart_beam_hamper import PAPER_FROM_MODEL
from .simulation.result import SimulationResult

__all__ = [
    "COLUMN_WIDTH",
    "DPI",
    "FONT_SIZE",
    "JOINT_STYLES",
    "PAIR_HEIGHT",
    "PAPER_FIGURES",
    "PARAMETER_STYLES",
    "RESULT_FIGURES",
    "SINGLE_HEIGHT",
    "draw_acceleration",
    "draw_convergence",
    "draw_parameter_ratio",
    "draw_parameters",
    "draw_phase",
    "draw_tracking",
    "draw_tracking_error",
    "paper_figure",
    "parameter_error_to_current_plant",
    "plot_acceleration",
    "plot_convergence",
    "plot_convergence_comparison",
    "plot_event_response",
    "plot_friction_extension",
    "plot_pair",
    "plot_parameter_ratio",
    "plot_parameters",
    "plot_phase",
    "prediction_series",
    "plot_tracking",
    "plot_tracking_error",
    "save_figure",
    "transient_time",
    "write_paper_figures",
    "write_result_figures",
    "zoom_window",
]

#: Figure width [in] (one paper column), heights of one chart and of a stacked pair [in].
COLUMN_WIDTH = 3.5
SINGLE_HEIGHT = 2.4
PAIR_HEIGHT = 4.4
#: Resolution of saved PNGs: a single chart is 700 x 480 px, a pair 700 x 880 px.
DPI = 200
#: Text size [pt]; legends and ticks are one point smaller.
FONT_SIZE = 8
#: Drawn points per line at most (peak-preserving decimation beyond).
MAX_POINTS = 4000

_DENSE_DASH = (0, (2.0, 1.0))
_DASH_DOT_DOT = (0, (3.0, 1.0, 1.0, 1.0, 1.0, 1.0))
#: Line styles of joints q1, q2, q3, ... (the paper's three first, then more).
JOINT_STYLES = ("-", "--", _DENSE_DASH, "-.", _DASH_DOT_DOT, ":")
#: Line styles of parameters Θ1..Θ5, ... (the paper's five, then repeating).
PARAMETER_STYLES = ("-", "--", _DENSE_DASH, "-.", _DASH_DOT_DOT)
_COLORS = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2",
           "#17becf", "#7f7f7f", "#bcbd22")
#: Legends with more entries are left out (the base space of an arm has dozens).
_MAX_LEGEND = 10


# -- joint presentation ------------------------------------------------------------


@dataclass(frozen=True)
class _JointView:
    """Which model columns to draw, in which order, with which labels and units."""

    order: tuple[int, ...]
    labels: tuple[str, ...]
    names: tuple[str, ...]
    units: tuple[str, ...]

    def unit_label(self, power: int = 0) -> str:
        units = []
        for u in self.units:
            text = _derivative_unit(u, power)
            if text not in units:
                units.append(text)
        return ", ".join(units)


def _derivative_unit(unit: str, power: int) -> str:
    return unit if power == 0 else f"{unit}/s" if power == 1 else f"{unit}/s²"


def _is_paper_plant(result: SimulationResult) -> bool:
    return tuple(result.joint_names) == tuple(CART_BEAM_HAMPER_JOINTS)


def _joint_view(result: SimulationResult) -> _JointView:
    if _is_paper_plant(result):
        order = tuple(int(i) for i in PAPER_FROM_MODEL)
        names = tuple(result.joint_names[i] for i in order)
        labels = tuple(f"$q_{k + 1}$ ({name})" for k, name in enumerate(names))
        units = tuple("m" if name == "cart" else "rad" for name in names)
        return _JointView(order, labels, names, units)
    order = tuple(range(result.n))
    names = tuple(result.joint_names)
    return _JointView(order, names, names, _joint_units(result))


def _joint_units(result: SimulationResult) -> tuple[str, ...]:
    spec = result.metadata.get("robot")
    if spec is not None:
        units = _units_of_spec(json.dumps(spec, sort_keys=True))
        if units is not None and len(units) == result.n:
            return units
    return ("rad|m",) * result.n


@lru_cache(maxsize=16)
def _units_of_spec(spec_json: str) -> tuple[str, ...] | None:
    """Joint units of the robot a result logged ('m' prismatic, 'rad' revolute)."""
    try:
        from .robots import load_robot

        robot = load_robot(json.loads(spec_json))
    except Exception:  # unloadable robot: units stay generic
        return None
    model = robot.model
    units = []
    for i in range(1, model.njoints):
        kind = model.joints[i].shortname()
        units.append("m" if kind.startswith("JointModelP") and "Planar" not in kind else "rad")
    return tuple(units)


def _parameter_label(name: str) -> str:
    m = re.fullmatch(r"Θ(\d+)", name)
    return rf"$\Theta_{{{m.group(1)}}}$" if m else name


# -- data thinning -----------------------------------------------------------------


def _decimate(t: np.ndarray, y: np.ndarray, max_points: int = MAX_POINTS):
    """``(t_i, y_i)`` with at most ``max_points`` rows per column, keeping each
    bucket's minimum and maximum in time order; ``y`` (K,) or (K, m)."""
    t = np.asarray(t)
    y = np.asarray(y)
    column = y.ndim == 1
    y2 = y[:, None] if column else y
    K = len(t)
    if K <= max_points:
        ts = np.repeat(t[:, None], y2.shape[1], axis=1)
        return (ts[:, 0], y2[:, 0]) if column else (ts, y2)
    buckets = max_points // 2
    size = K // buckets
    used = buckets * size
    blocks = y2[:used].reshape(buckets, size, -1)
    lo = np.argmin(blocks, axis=1)
    hi = np.argmax(blocks, axis=1)
    first = np.minimum(lo, hi)
    second = np.maximum(lo, hi)
    base = (np.arange(buckets) * size)[:, None]
    idx = np.stack([base + first, base + second], axis=1).reshape(2 * buckets, -1)
    if used < K:  # the tail keeps its last sample
        idx = np.vstack([idx, np.full((1, y2.shape[1]), K - 1)])
    ys = np.take_along_axis(y2, idx, axis=0)
    ts = t[idx]
    return (ts[:, 0], ys[:, 0]) if column else (ts, ys)


def _stride(K: int, max_points: int) -> slice:
    return slice(None, None, max(1, -(-K // max_points)))


# -- styling -----------------------------------------------------------------------


def _new_figure(rows: int = 1) -> Figure:
    height = SINGLE_HEIGHT if rows == 1 else PAIR_HEIGHT
    fig = Figure(figsize=(COLUMN_WIDTH, height), dpi=DPI, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def _style(ax, title: str | None = None) -> None:
    ax.tick_params(labelsize=FONT_SIZE - 1, length=2.5, pad=1.5)
    ax.xaxis.label.set_size(FONT_SIZE)
    ax.yaxis.label.set_size(FONT_SIZE)
    ax.yaxis.get_offset_text().set_size(FONT_SIZE - 1)
    ax.xaxis.get_offset_text().set_size(FONT_SIZE - 1)
    ax.grid(True, linewidth=0.3, alpha=0.5)
    for spine in ax.spines.values():
        spine.set_linewidth(0.6)
    if title:
        ax.set_title(title, fontsize=FONT_SIZE, loc="left", pad=2)


def _legend(ax, ncol: int | None = None) -> None:
    handles, labels = ax.get_legend_handles_labels()
    if not handles or len(handles) > _MAX_LEGEND:
        return
    ax.legend(fontsize=FONT_SIZE - 1, ncol=ncol or min(len(handles), 3), loc="best",
              frameon=True, framealpha=0.8, handlelength=2.6, borderpad=0.3,
              labelspacing=0.2, columnspacing=0.8, handletextpad=0.4)


def _time_axis(ax, result: SimulationResult) -> None:
    ax.set_xlabel("t [s]")
    if len(result.t) > 1:
        ax.set_xlim(result.t[0], result.t[-1])


def _check(result: SimulationResult) -> None:
    if not isinstance(result, SimulationResult):
        raise TypeError(f"expected a SimulationResult, got {type(result).__name__}")
    if len(result.t) < 2:
        raise ValueError("the result has fewer than two logged rows: nothing to plot")


# -- one chart on a given Axes -----------------------------------------------------


def draw_tracking_error(ax, result: SimulationResult, *, title: str | None = None) -> None:
    """Tracking error ``e = qN − q`` of every joint over time on ``ax``."""
    _check(result)
    view = _joint_view(result)
    ts, es = _decimate(result.t, result.e[:, list(view.order)])
    for k, label in enumerate(view.labels):
        ax.plot(ts[:, k], es[:, k], linestyle=JOINT_STYLES[k % len(JOINT_STYLES)],
                color=_COLORS[k % len(_COLORS)], linewidth=0.8, label=label)
    _time_axis(ax, result)
    ax.set_ylabel(f"tracking error e [{view.unit_label()}]")
    _style(ax, title)
    _legend(ax)


def draw_parameters(ax, result: SimulationResult, *, title: str | None = None,
                    show_true: bool = True) -> None:
    """The estimate Θ^(t) on ``ax`` (and the true values, dotted, when known and few)."""
    _check(result)
    p = result.theta_hat.shape[1]
    ts, th = _decimate(result.t, result.theta_hat)
    names = list(result.parameter_names)
    # Long names (base spaces: 'joint1.mcz + 0.1*joint2.m') do not fit a legend
    # at column width: number the parameters instead, in the space's order.
    labels = ([_parameter_label(name) for name in names] if max(map(len, names), default=0) <= 8
              else [rf"$\Theta_{{{j + 1}}}$" for j in range(p)])
    for j in range(p):
        ax.plot(ts[:, j], th[:, j], linestyle=PARAMETER_STYLES[j % len(PARAMETER_STYLES)],
                color=_COLORS[j % len(_COLORS)], linewidth=0.8, label=labels[j])
    true = result.theta_true
    if show_true and true is not None and true.size == p and p <= _MAX_LEGEND:
        for j in range(p):
            ax.axhline(true[j], color=_COLORS[j % len(_COLORS)], linestyle=":", linewidth=0.5,
                       alpha=0.8)
    _time_axis(ax, result)
    ax.set_ylabel(r"estimate $\hat\Theta$ [SI]")
    _style(ax, title)
    _legend(ax, ncol=min(p, 5 if p <= 5 else 4))


def draw_phase(ax, result: SimulationResult, *, title: str | None = None) -> None:
    """Phase trajectories ``(q_i, dq_i)`` of every joint on ``ax``."""
    _check(result)
    view = _joint_view(result)
    rows = _stride(len(result.t), 5 * MAX_POINTS)
    for k, (col, label) in enumerate(zip(view.order, view.labels, strict=True)):
        ax.plot(result.q[rows, col], result.dq[rows, col],
                linestyle=JOINT_STYLES[k % len(JOINT_STYLES)], color=_COLORS[k % len(_COLORS)],
                linewidth=0.7, label=label)
    ax.set_xlabel(f"q [{view.unit_label()}]")
    ax.set_ylabel(f"dq/dt [{view.unit_label(1)}]")
    _style(ax, title)
    _legend(ax)


def draw_tracking(ax, result: SimulationResult, *, title: str | None = None) -> None:
    """Realised ``q`` (coloured) and nominal ``qN`` (thin black) of every joint over time."""
    _check(result)
    view = _joint_view(result)
    cols = list(view.order)
    ts, qs = _decimate(result.t, result.q[:, cols])
    tn, qn = _decimate(result.t, result.qN[:, cols])
    for k, label in enumerate(view.labels):
        style = JOINT_STYLES[k % len(JOINT_STYLES)]
        ax.plot(ts[:, k], qs[:, k], linestyle=style, color=_COLORS[k % len(_COLORS)],
                linewidth=1.1, label=label)
        ax.plot(tn[:, k], qn[:, k], linestyle=style, color="black", linewidth=0.45)
    ax.plot([], [], color="black", linewidth=0.45, label="nominal $q^N$")
    _time_axis(ax, result)
    ax.set_ylabel(f"q, $q^N$ [{view.unit_label()}]")
    _style(ax, title)
    _legend(ax, ncol=2)


def _acceleration_joint(result: SimulationResult, joint: int | str | None) -> tuple[int, int, str]:
    """(model column, position in the displayed order, unit) of the joint whose
    acceleration is drawn."""
    view = _joint_view(result)
    if joint is None:  # the paper's q3 (the cart), else the last joint
        k = len(view.order) - 1
    else:
        col = result.joint(joint) if isinstance(joint, str) else int(joint)
        if not 0 <= col < result.n:
            raise ValueError(f"joint index {joint} out of range 0..{result.n - 1}")
        k = view.order.index(col)
    return view.order[k], k, view.units[k]


def _uses_rfpt(result: SimulationResult) -> bool:
    return "rfpt" in str(result.metadata.get("controller", ""))


def zoom_window(result: SimulationResult, joint: int | str | None = None,
                width: float | None = None) -> tuple[float, float]:
    """A short time window [s] around the largest ``|a − ddq_des|`` of ``joint``
    after the transient: where the command differs most from the desired
    acceleration. ``width`` defaults to 2 % of the run."""
    _check(result)
    col, _, _ = _acceleration_joint(result, joint)
    T0, T1 = float(result.t[0]), float(result.t[-1])
    if width is None:
        width = max(0.02 * (T1 - T0), 10 * (result.t[1] - result.t[0]))
    mask = result.window(T0 + transient_time(T1 - T0), T1)
    if not mask.any():
        mask = np.ones(len(result.t), bool)
    gap = np.abs(result.a[:, col] - result.ddq_des[:, col])
    centre = float(result.t[mask][np.argmax(gap[mask])])
    start = min(max(centre - width / 2, T0), max(T1 - width, T0))
    return start, min(start + width, T1)


def draw_acceleration(ax, result: SimulationResult, joint: int | str | None = None, *,
                      window: tuple[float, float] | None = None,
                      title: str | None = None) -> None:
    """``ddq`` of one joint: realised (solid), desired ``ddq_des`` (dashed) and the
    command ``a`` (dense dash; the RFPT's deformed ``ddq^Req``), over ``window`` [s].

    ``joint``: model index or name; default the paper's q3 (the cart) for the
    cart-beam-hamper, the last joint in model order otherwise.
    """
    _check(result)
    col, k, unit = _acceleration_joint(result, joint)
    mask = result.window(*window) if window is not None else np.ones(len(result.t), bool)
    if mask.sum() < 2:
        raise ValueError(f"the window {window} holds fewer than two logged rows")
    t = result.t[mask]
    dd = rf"\ddot q_{{{k + 1}}}"
    name = "" if _is_paper_plant(result) else f" ({result.joint_names[col]})"
    command = "adaptively deformed" if _uses_rfpt(result) else "command a"
    series = (
        (result.ddq[mask, col], f"${dd}$ realised", "-", _COLORS[0], 1.0),
        (result.ddq_des[mask, col], f"${dd}^{{Des}}$ desired", "--", _COLORS[1], 0.9),
        (result.a[mask, col], f"${dd}^{{Req}}$ {command}", _DENSE_DASH, _COLORS[2], 0.9),
    )
    for y, label, style, color, width in series:
        ts, ys = _decimate(t, y)
        ax.plot(ts, ys, linestyle=style, color=color, linewidth=width, label=label)
    ax.set_xlabel("t [s]")
    ax.set_xlim(t[0], t[-1])
    ax.set_ylabel(f"${dd}${name} [{_derivative_unit(unit, 2)}]")
    _style(ax, title)
    _legend(ax, ncol=1)


_DRAW = {
    "tracking_error": draw_tracking_error,
    "parameters": draw_parameters,
    "phase": draw_phase,
    "tracking": draw_tracking,
}


# -- figures -----------------------------------------------------------------------


def _single(draw, result, title=None, **kwargs) -> Figure:
    fig = _new_figure(1)
    draw(fig.add_subplot(1, 1, 1), result, title=title, **kwargs)
    return fig


def plot_tracking_error(result: SimulationResult, *, title: str | None = None) -> Figure:
    """Figure of the tracking error of ``result`` (a ``SimulationResult``)."""
    return _single(draw_tracking_error, result, title)


def plot_parameters(result: SimulationResult, *, title: str | None = None) -> Figure:
    """Figure of the parameter estimate Θ^(t) of ``result``."""
    return _single(draw_parameters, result, title)


def plot_phase(result: SimulationResult, *, title: str | None = None) -> Figure:
    """Figure of the phase trajectories (q vs dq per joint) of ``result``."""
    return _single(draw_phase, result, title)


def plot_tracking(result: SimulationResult, *, title: str | None = None) -> Figure:
    """Figure of q and qN over time of ``result``."""
    return _single(draw_tracking, result, title)


def plot_acceleration(result: SimulationResult, joint: int | str | None = None, *,
                      zoom: bool = True, title: str | None = None) -> Figure:
    """The paper's Fig. 7 layout for one joint of ``result``: realised, desired
    and deformed ``ddq`` over the whole run, and (``zoom``) a zoomed excerpt
    (:func:`zoom_window`) in a lower chart."""
    fig = _new_figure(2 if zoom else 1)
    if not zoom:
        draw_acceleration(fig.add_subplot(1, 1, 1), result, joint, title=title)
        return fig
    upper, lower = fig.subplots(2, 1)
    draw_acceleration(upper, result, joint, title=title)
    start, stop = zoom_window(result, joint)
    draw_acceleration(lower, result, joint, window=(start, stop),
                      title=f"zoomed excerpt {start:.3g} s to {stop:.3g} s")
    upper.axvspan(start, stop, color="0.85", zorder=0)
    return fig


def plot_pair(kind: str, upper: SimulationResult, lower: SimulationResult, *,
              titles: Sequence[str] = ("without RFPT", "with RFPT")) -> Figure:
    """Two stacked charts of the same ``kind`` (``tracking_error``, ``parameters``,
    ``phase``, ``tracking``): ``upper`` above ``lower``, as in the paper's figures."""
    try:
        draw = _DRAW[kind]
    except KeyError:
        raise ValueError(f"unknown chart kind {kind!r}: choose one of {', '.join(_DRAW)}") from None
    titles = tuple(titles)
    if len(titles) != 2:
        raise ValueError(f"a pair of charts takes two titles, got {len(titles)}")
    fig = _new_figure(2)
    axes = fig.subplots(2, 1, sharex=kind != "phase")
    for ax, result, title in zip(axes, (upper, lower), titles, strict=True):
        draw(ax, result, title=title)
    if kind != "phase":
        axes[0].set_xlabel("")
    return fig


#: The paper's figures: number -> (chart kind, scenario of the upper chart,
#: scenario of the lower chart, file name).
PAPER_FIGURES = {
    1: ("tracking_error", "paper-nominal", "paper-nominal-rfpt", "fig1_tracking_error_nominal"),
    2: ("parameters", "paper-nominal", "paper-nominal-rfpt", "fig2_parameters_nominal"),
    3: ("tracking_error", "paper-lugre", "paper-lugre-rfpt", "fig3_tracking_error_lugre"),
    4: ("parameters", "paper-lugre", "paper-lugre-rfpt", "fig4_parameters_lugre"),
    5: ("phase", "paper-lugre", "paper-lugre-rfpt", "fig5_phase_lugre"),
    6: ("tracking", "paper-lugre", "paper-lugre-rfpt", "fig6_tracking_lugre"),
    7: ("acceleration", "paper-lugre-rfpt", "paper-lugre-rfpt", "fig7_ddq3_lugre_rfpt"),
}


def paper_figure(number: int, results: Mapping[str, SimulationResult]) -> Figure:
    """Figure ``number`` (1-7) of the paper from the results of the four paper
    scenarios (``results[name]``, names as in :data:`PAPER_FIGURES`)."""
    if number not in PAPER_FIGURES:
        raise ValueError(f"the paper has Figures 1-7, not {number!r}")
    kind, upper, lower, _ = PAPER_FIGURES[number]
    missing = [name for name in (upper, lower) if name not in results]
    if missing:
        raise KeyError(f"Figure {number} needs the results of {', '.join(missing)}")
    if kind == "acceleration":
        return plot_acceleration(results[upper], "cart" if _is_paper_plant(results[upper])
                                 else None, title="modified tuning with RFPT")
    return plot_pair(kind, results[upper], results[lower],
                     titles=("modified tuning without RFPT", "modified tuning with RFPT"))


# -- beyond the paper ----------------------------------------------------------------


def plot_friction_extension(without: SimulationResult, with_friction: SimulationResult, *,
                            titles: Sequence[str] = ("without friction columns",
                                                     "with friction columns")) -> Figure:
    """Θ^ with and without friction columns (docs/method.md §15): the relative
    estimates ``Θ^_i / Θ_i`` of the parameters the two runs share (upper:
    ``without``, middle: ``with_friction``) and, lower, the friction estimates
    of ``with_friction`` with their true (LuGre-equivalent) values dotted."""
    for result in (without, with_friction):
        _check(result)
        if result.theta_true is None:
            raise ValueError("the friction figure needs the true parameters of both runs")
    shared = without.theta_hat.shape[1]
    if with_friction.theta_hat.shape[1] <= shared:
        raise ValueError("the second run has no parameters beyond the first run's")
    fig = Figure(figsize=(COLUMN_WIDTH, 1.5 * PAIR_HEIGHT), dpi=DPI, layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(3, 1, sharex=True)
    for ax, result, title in zip(axes[:2], (without, with_friction), titles, strict=True):
        ts, th = _decimate(result.t, result.theta_hat[:, :shared] / result.theta_true[:shared])
        for j in range(shared):
            ax.plot(ts[:, j], th[:, j], linestyle=PARAMETER_STYLES[j % len(PARAMETER_STYLES)],
                    color=_COLORS[j % len(_COLORS)], linewidth=0.8,
                    label=_parameter_label(result.parameter_names[j]))
        ax.axhline(1.0, color="k", linestyle=":", linewidth=0.5)
        ax.set_ylabel(r"$\hat\Theta_i / \Theta_i$")
        _style(ax, title)
        _legend(ax, ncol=5)
    ax = axes[2]
    names = with_friction.parameter_names[shared:]
    ts, th = _decimate(with_friction.t, with_friction.theta_hat[:, shared:])
    for k, name in enumerate(names):
        color = _COLORS[(shared + k) % len(_COLORS)]
        ax.plot(ts[:, k], th[:, k], color=color, linestyle=JOINT_STYLES[k % len(JOINT_STYLES)],
                linewidth=0.8, label=name)
        ax.axhline(with_friction.theta_true[shared + k], color=color, linestyle=":",
                   linewidth=0.6)
    ax.set_ylabel("friction estimate [SI]")
    _time_axis(ax, with_friction)
    _style(ax, "friction columns (dotted: LuGre equivalents)")
    _legend(ax, ncol=2)
    return fig


# -- convergence of the estimate ---------------------------------------------------

#: The torque-prediction error of a result (``metadata["torque_prediction"]``, written
#: by ``simulation/diagnostics.py``) and the floor of the log axes.
PREDICTION_KEY = "torque_prediction"
_LOG_FLOOR = 1e-16
#: A parameter whose true value is at most this fraction of the largest ``|Θ_i|``
#: has no meaningful ratio ``Θ^_i / Θ_i``: the heat-map greys it out.
RATIO_NEGLIGIBLE = 1e-9
#: The colour range of ``Θ^_i / Θ_i`` (centred on 1).
RATIO_RANGE = (0.0, 2.0)


def prediction_series(result: SimulationResult) -> tuple[np.ndarray, np.ndarray] | None:
    """``(t, error)`` of the result's torque-prediction error (relative, on seeded
    random states), or None when the result does not carry it."""
    data = result.metadata.get(PREDICTION_KEY)
    if not data:
        return None
    t = np.asarray(data["t"], dtype=float)
    error = np.array([np.nan if x is None else x for x in data["error"]], dtype=float)
    return t, error


def _positive(y: np.ndarray) -> np.ndarray:
    return np.maximum(np.asarray(y, dtype=float), _LOG_FLOOR)


def _log_style(ax, title: str | None = None) -> None:
    _style(ax, title)
    ax.tick_params(which="minor", labelsize=FONT_SIZE - 2, length=1.5)


def draw_convergence(ax, result: SimulationResult, *, title: str | None = None,
                     label: str | None = None, color=None) -> bool:
    """The relative parameter error ``‖Θ^ − Θ‖ / ‖Θ‖`` (solid) and the
    torque-prediction error (dashed, markers at the rows it was computed) on a log
    axis; ``label`` prefixes the legend entries (a comparison's law). Returns
    whether anything was known to draw (the true parameters)."""
    _check(result)
    perr = parameter_error_to_current_plant(result)
    prediction = prediction_series(result)
    color = color or _COLORS[0]
    prefix = f"{label}: " if label else ""
    if perr is not None:
        ts, ps = _decimate(result.t, perr[:, None])
        ax.semilogy(ts[:, 0], _positive(ps[:, 0]), color=color, linewidth=0.9,
                    label=f"{prefix}parameters")
    if prediction is not None:
        ax.semilogy(prediction[0], _positive(prediction[1]), color=color, linestyle="--",
                    marker=".", markersize=2.5, linewidth=0.8, label=f"{prefix}torque")
    _time_axis(ax, result)
    ax.set_ylabel("relative error")
    _log_style(ax, title)
    known = perr is not None or prediction is not None
    if not known:
        ax.text(0.5, 0.5, "true parameters unknown", transform=ax.transAxes, ha="center",
                va="center", fontsize=FONT_SIZE)
    return known


def draw_parameter_ratio(ax, result: SimulationResult, *, title: str | None = None):
    """``Θ^_i(t) / Θ_i`` per parameter as a heat-map (rows: parameters in the space's
    order, columns: time), 1 (white) where the estimate is right, clipped to
    :data:`RATIO_RANGE`; grey where ``Θ_i`` is negligible. Returns the image (or
    None when the true parameters are unknown)."""
    _check(result)
    true = result.theta_true
    p = result.theta_hat.shape[1]
    if true is None or true.size != p:
        ax.text(0.5, 0.5, "true parameters unknown", transform=ax.transAxes, ha="center",
                va="center", fontsize=FONT_SIZE)
        _style(ax, title)
        return None
    rows = _stride(len(result.t), 400)
    t = result.t[rows]
    negligible = np.abs(true) <= RATIO_NEGLIGIBLE * max(float(np.max(np.abs(true))), 1e-300)
    ratio = result.theta_hat[rows] / np.where(negligible, 1.0, true)
    ratio = np.ma.masked_array(ratio.T, np.broadcast_to(negligible[:, None], (p, len(t))))
    import matplotlib as mpl

    cmap = mpl.colormaps["RdBu_r"].with_extremes(bad="0.75")
    image = ax.imshow(ratio, aspect="auto", interpolation="nearest", origin="lower",
                      cmap=cmap, vmin=RATIO_RANGE[0], vmax=RATIO_RANGE[1],
                      extent=(float(t[0]), float(t[-1]), 0.5, p + 0.5))
    ax.set_xlabel("t [s]")
    ax.set_ylabel(r"parameter $i$")
    _style(ax, title)
    ax.grid(False)
    bar = ax.figure.colorbar(image, ax=ax, pad=0.01, fraction=0.05)
    bar.set_label(r"$\hat\Theta_i / \Theta_i$", fontsize=FONT_SIZE)
    bar.ax.tick_params(labelsize=FONT_SIZE - 1)
    return image


def plot_convergence(result: SimulationResult, *, title: str | None = None) -> Figure:
    """One chart: :func:`draw_convergence`."""
    fig = _new_figure()
    draw_convergence(fig.add_subplot(), result, title=title)
    _legend(fig.axes[0], ncol=1)
    return fig


def plot_parameter_ratio(result: SimulationResult, *, title: str | None = None) -> Figure:
    """One chart: :func:`draw_parameter_ratio`."""
    fig = _new_figure()
    draw_parameter_ratio(fig.add_subplot(), result, title=title)
    return fig


def plot_convergence_comparison(results: Mapping[str, SimulationResult], *,
                                title: str | None = None) -> Figure:
    """Every run of a comparison on one chart each (label -> result, one colour per
    run): the relative parameter error (solid) and the torque-prediction error
    (dashed) on the upper chart, the largest ``|e|`` over the joints on the lower
    one (its legend names the runs), both on a log axis."""
    if not results:
        raise ValueError("plot_convergence_comparison needs at least one result")
    fig = Figure(figsize=(COLUMN_WIDTH * 1.6, PAIR_HEIGHT), dpi=DPI, layout="constrained")
    FigureCanvasAgg(fig)
    top, bottom = fig.subplots(2, 1, sharex=True)
    for k, (label, result) in enumerate(results.items()):
        color = _COLORS[k % len(_COLORS)]
        draw_convergence(top, result, label=label, color=color)
        ts, es = _decimate(result.t, np.abs(result.e).max(axis=1, keepdims=True))
        bottom.semilogy(ts[:, 0], _positive(es[:, 0]), color=color, linewidth=0.7,
                        label=label)
    first = next(iter(results.values()))
    if len(first.t) > 2:  # the start (e = 0 on the reference) would stretch the axis
        later = np.abs(first.e[first.t > first.t[0] + 0.02 * first.duration]).max(axis=1)
        if later.size and later.max() > 0:
            bottom.set_ylim(bottom=0.5 * max(float(later[later > 0].min()), _LOG_FLOOR))
    units = sorted(set(_joint_units(first)))
    bottom.set_ylabel(f"max |e| [{' or '.join(units)}]")
    _time_axis(bottom, first)
    top.set_xlabel("")
    _log_style(top, title)
    _log_style(bottom)
    # The line styles on the upper chart, the laws (colours) on the lower one.
    from matplotlib.lines import Line2D

    key = [Line2D([], [], color="0.2", linewidth=0.9, label="parameter error"),
           Line2D([], [], color="0.2", linestyle="--", marker=".", markersize=2.5,
                  linewidth=0.8, label="torque-prediction error")]
    top.legend(handles=key, fontsize=FONT_SIZE - 1, loc="upper right", framealpha=0.8,
               handlelength=2.6, borderpad=0.3, labelspacing=0.2)
    _legend(bottom, ncol=1)
    return fig


# -- plant events ------------------------------------------------------------------


def parameter_error_to_current_plant(result: SimulationResult) -> np.ndarray | None:
    """``‖Θ^(t) − Θ(t)‖ / ‖Θ(t)‖`` with ``Θ(t)`` the plant's parameters at t: the
    result's ``theta_true`` until its first event, then each event's (None when
    the result does not know them)."""
    true = result.theta_true
    if true is None:
        return None
    truth = np.tile(true, (len(result.t), 1))
    for event in result.metadata.get("events", []):
        after = event.get("theta_true")
        if after is None:
            return None
        truth[result.t >= float(event["applied_at"]) - 1e-12] = after
    return np.linalg.norm(result.theta_hat - truth, axis=1) / np.linalg.norm(truth, axis=1)


def plot_event_response(panels: Mapping[str, Mapping[str, SimulationResult]]) -> Figure:
    """Tracking error and parameter error around plant events (a payload change).

    ``panels``: column title -> {line label -> result}. Each column has two
    charts: the largest |e| over the joints (log scale) and the parameter
    error relative to the plant's parameters at each time
    (:func:`parameter_error_to_current_plant`); the events are dotted lines.
    """
    if not panels:
        raise ValueError("plot_event_response needs at least one panel")
    cols = len(panels)
    fig = Figure(figsize=(COLUMN_WIDTH * cols, PAIR_HEIGHT), dpi=DPI, layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(2, cols, squeeze=False, sharex="col")
    for c, (title, runs) in enumerate(panels.items()):
        top, bottom = axes[0, c], axes[1, c]
        floor = np.inf
        for k, (label, result) in enumerate(runs.items()):
            _check(result)
            color, style = _COLORS[k % len(_COLORS)], JOINT_STYLES[k % len(JOINT_STYLES)]
            ts, es = _decimate(result.t, np.abs(result.e).max(axis=1, keepdims=True))
            top.semilogy(ts[:, 0], np.maximum(es[:, 0], 1e-12), color=color, linestyle=style,
                         linewidth=0.8, label=label)
            # The start (e = 0 exactly) would stretch the log axis: floor it at the
            # smallest error after the first 2 % of the run.
            later = es[ts[:, 0] > result.t[0] + 0.02 * (result.t[-1] - result.t[0]), 0]
            later = later[later > 0]
            if later.size:
                floor = min(floor, float(later.min()))
            perr = parameter_error_to_current_plant(result)
            if perr is not None:
                tp, pp = _decimate(result.t, perr[:, None])
                bottom.plot(tp[:, 0], 100 * pp[:, 0], color=color, linestyle=style,
                            linewidth=0.8, label=label)
            for event in result.metadata.get("events", []):
                for ax in (top, bottom):
                    ax.axvline(float(event["applied_at"]), color="0.3", linestyle=":",
                               linewidth=0.7)
        if np.isfinite(floor):
            top.set_ylim(bottom=0.5 * floor)
        first = next(iter(runs.values()))
        units = sorted(set(_joint_units(first)))
        top.set_ylabel(f"max |e| [{' or '.join(units)}]")
        bottom.set_ylabel("parameter error [%]")
        _time_axis(bottom, first)
        _style(top, title)
        _style(bottom)
        _legend(top, ncol=1)
    return fig


# -- files -------------------------------------------------------------------------


def save_figure(fig: Figure, path: str | os.PathLike) -> Path:
    """Save ``fig`` as a PNG at :data:`DPI` (pixel size = figure size x DPI),
    atomically (a temporary file moved into place: never a truncated PNG)."""
    from .atomic import atomic_path

    path = Path(path)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=DPI, format="png")
    return path


#: The figures :func:`write_result_figures` writes: file stem -> description.
RESULT_FIGURES = {
    "tracking_error": "tracking error e(t)",
    "parameters": "parameter estimate Θ^(t)",
    "phase": "phase trajectories q vs dq",
    "tracking": "realised q and nominal qN",
    "acceleration": "ddq of the last joint (paper q3): realised, desired, command",
    "convergence": "parameter and torque-prediction error (log axis)",
    "parameter_ratio": "Θ^_i(t) / Θ_i per parameter (heat-map)",
}


def write_result_figures(result: SimulationResult, out_dir: str | os.PathLike) -> list[Path]:
    """Write the figures of one result as PNGs into ``out_dir`` (see
    :data:`RESULT_FIGURES`), all or none: drawn to temporary files first and moved
    into place together (a failure leaves no figure of this call behind).
    Returns their paths (none for fewer than two rows)."""
    return _write_figures(result, out_dir) if len(result.t) >= 2 else []


def _write_figures(result: SimulationResult, out_dir) -> list[Path]:
    from .atomic import atomic_files

    out = Path(out_dir)
    makers = {
        "tracking_error": plot_tracking_error,
        "parameters": plot_parameters,
        "phase": plot_phase,
        "tracking": plot_tracking,
        "acceleration": plot_acceleration,
        "convergence": plot_convergence,
        "parameter_ratio": plot_parameter_ratio,
    }
    paths = [out / f"{stem}.png" for stem in makers]
    with atomic_files(paths) as temporaries:
        for make, tmp in zip(makers.values(), temporaries, strict=True):
            make(result).savefig(tmp, dpi=DPI, format="png")
    return paths


def write_paper_figures(results: Mapping[str, SimulationResult],
                        out_dir: str | os.PathLike) -> dict[int, Path]:
    """Write Figures 1-7 of the paper as PNGs into ``out_dir`` (all or none);
    returns number -> path."""
    from .atomic import atomic_files

    out = Path(out_dir)
    paths = {number: out / f"{spec[3]}.png" for number, spec in PAPER_FIGURES.items()}
    with atomic_files(list(paths.values())) as temporaries:
        for number, tmp in zip(paths, temporaries, strict=True):
            paper_figure(number, results).savefig(tmp, dpi=DPI, format="png")
    return paths


def transient_time(duration: float) -> float:
    """The initial transient excluded from error statistics [s]: 2 s, or 10 %
    of runs shorter than 4 s."""
    return 2.0 if duration >= 4.0 else 0.1 * duration
