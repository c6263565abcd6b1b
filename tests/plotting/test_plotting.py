"""Figures: sizes, layouts, the paper's joint order and line styles, decimation."""

from __future__ import annotations

import dataclasses
import subprocess
import sys

import numpy as np
import pytest
from matplotlib.figure import Figure
from matplotlib.image import imread

from adaptive_rfpt import plotting
from adaptive_rfpt.plotting import (
    DPI,
    PAPER_FIGURES,
    draw_acceleration,
    paper_figure,
    plot_acceleration,
    plot_pair,
    plot_parameters,
    plot_phase,
    plot_tracking,
    plot_tracking_error,
    save_figure,
    write_paper_figures,
    write_result_figures,
    zoom_window,
)
from adaptive_rfpt.scenarios import get_scenario
from adaptive_rfpt.simulation import ARRAYS

SINGLE_PX = (round(plotting.SINGLE_HEIGHT * DPI), round(plotting.COLUMN_WIDTH * DPI))
PAIR_PX = (round(plotting.PAIR_HEIGHT * DPI), round(plotting.COLUMN_WIDTH * DPI))


@pytest.fixture(scope="module")
def paper_results():
    """0.3 s of each paper scenario."""
    return {name: get_scenario(name).run(duration=0.3)
            for name in ("paper-nominal", "paper-nominal-rfpt", "paper-lugre",
                         "paper-lugre-rfpt")}


@pytest.fixture(scope="module")
def rfpt(paper_results):
    return paper_results["paper-lugre-rfpt"]


def _dashes(line):
    offset, pattern = line._unscaled_dash_pattern
    return offset, None if pattern is None else tuple(float(x) for x in pattern)


def _check_png(path, shape):
    image = imread(path)
    assert image.shape[:2] == shape
    assert image[..., :3].std() > 0.05  # not a blank canvas
    return image


@pytest.mark.parametrize("make", [plot_tracking_error, plot_parameters, plot_phase,
                                  plot_tracking])
def test_single_charts(make, rfpt, tmp_path):
    fig = make(rfpt)
    assert isinstance(fig, Figure)
    ax = fig.axes[0]
    assert ax.get_xlabel() and ax.get_ylabel()
    _check_png(save_figure(fig, tmp_path / "f.png"), SINGLE_PX)


def test_axis_units(rfpt):
    assert plot_tracking_error(rfpt).axes[0].get_ylabel() == "tracking error e [rad, m]"
    ax = plot_phase(rfpt).axes[0]
    assert ax.get_xlabel() == "q [rad, m]" and ax.get_ylabel() == "dq/dt [rad/s, m/s]"
    assert plot_tracking(rfpt).axes[0].get_xlabel() == "t [s]"
    assert "[m/s²]" in plot_acceleration(rfpt).axes[0].get_ylabel()


def test_paper_joint_order_labels_and_styles(rfpt):
    """q1 = beam (solid), q2 = hamper (dashed), q3 = cart (dense dash), as in the paper."""
    ax = plot_tracking_error(rfpt).axes[0]
    lines = ax.get_lines()
    labels = [line.get_label() for line in lines]
    assert labels == ["$q_1$ (beam)", "$q_2$ (hamper)", "$q_3$ (cart)"]
    for line, name in zip(lines, ("beam", "hamper", "cart"), strict=True):
        np.testing.assert_array_equal(line.get_ydata(), rfpt.e[:, rfpt.joint(name)])
    assert lines[0].get_linestyle() == "-"
    assert lines[1].get_linestyle() == "--"
    # matplotlib reports any custom dash pattern as "--": compare the patterns
    assert _dashes(lines[2]) == (0, (2.0, 1.0)) != _dashes(lines[1])
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    assert legend == labels


def test_parameter_styles_and_names(rfpt):
    ax = plot_parameters(rfpt).axes[0]
    lines = ax.get_lines()[:5]
    assert [line.get_label() for line in lines] == [rf"$\Theta_{{{i}}}$" for i in range(1, 6)]
    styles = [line.get_linestyle() for line in lines]
    assert styles[:2] == ["-", "--"] and styles[3] == "-."
    assert _dashes(lines[2]) == (0, (2.0, 1.0))  # dense dash
    assert _dashes(lines[4]) == (0, (3.0, 1.0, 1.0, 1.0, 1.0, 1.0))  # dash-dot-dot
    np.testing.assert_array_equal(lines[4].get_ydata(), rfpt.theta_hat[:, 4])


def test_acceleration_figure_is_fig7_layout(rfpt, tmp_path):
    fig = plot_acceleration(rfpt)
    upper, lower = fig.axes
    labels = [line.get_label() for line in upper.get_lines()]
    assert labels[0].endswith("realised") and "Des" in labels[1] and "Req" in labels[2]
    cart = rfpt.joint("cart")
    np.testing.assert_array_equal(upper.get_lines()[2].get_ydata(), rfpt.a[:, cart])
    start, stop = zoom_window(rfpt)
    assert rfpt.t[0] <= start < stop <= rfpt.t[-1]
    assert lower.get_xlim() == pytest.approx((start, stop), abs=2e-4)
    _check_png(save_figure(fig, tmp_path / "a.png"), PAIR_PX)
    # without RFPT the command is labelled as such
    plain = get_scenario("paper-nominal").run(duration=0.05)
    fig2 = Figure()
    draw_acceleration(fig2.add_subplot(), plain)
    assert "command a" in fig2.axes[0].get_lines()[2].get_label()


def test_pair_figure(paper_results, tmp_path):
    fig = plot_pair("tracking_error", paper_results["paper-nominal"],
                    paper_results["paper-nominal-rfpt"])
    upper, lower = fig.axes
    assert upper.get_title(loc="left") == "without RFPT"
    assert lower.get_title(loc="left") == "with RFPT"
    _check_png(save_figure(fig, tmp_path / "pair.png"), PAIR_PX)
    with pytest.raises(ValueError, match="unknown chart kind"):
        plot_pair("nope", paper_results["paper-nominal"], paper_results["paper-nominal"])


def test_paper_figures(paper_results, tmp_path):
    paths = write_paper_figures(paper_results, tmp_path)
    assert sorted(paths) == list(range(1, 8))
    for number, path in paths.items():
        assert path.name == PAPER_FIGURES[number][3] + ".png"
        _check_png(path, PAIR_PX)
    fig5 = paper_figure(5, paper_results)
    np.testing.assert_array_equal(fig5.axes[1].get_lines()[2].get_xdata(),
                                  paper_results["paper-lugre-rfpt"].q[:, 0])
    with pytest.raises(KeyError, match="paper-lugre"):
        paper_figure(3, {"paper-nominal": paper_results["paper-nominal"]})
    with pytest.raises(ValueError):
        paper_figure(8, paper_results)


def test_friction_extension_figure(paper_results, tmp_path):
    """Θ^/Θ without and with friction columns, and the friction estimates (§15)."""
    with_friction = get_scenario("paper-lugre-friction").run(duration=0.3)
    fig = plotting.plot_friction_extension(paper_results["paper-lugre-rfpt"], with_friction)
    upper, middle, lower = fig.axes
    assert [line.get_label() for line in upper.get_lines()][:5] == [
        rf"$\Theta_{{{i}}}$" for i in range(1, 6)]
    np.testing.assert_allclose(upper.get_lines()[0].get_ydata()[0], 50.0 / 20.0)
    assert [line.get_label() for line in lower.get_lines() if not line.get_label().startswith(
        "_")] == ["cart.F_v", "cart.F_c"]
    assert sorted(line.get_ydata()[0] for line in lower.get_lines()
                  if line.get_label().startswith("_")) == [0.4, 10.0]  # LuGre equivalents
    _check_png(save_figure(fig, tmp_path / "e.png"),
               (round(1.5 * plotting.PAIR_HEIGHT * DPI), PAIR_PX[1]))
    with pytest.raises(ValueError, match="no parameters beyond"):
        plotting.plot_friction_extension(with_friction, paper_results["paper-lugre-rfpt"])


def test_write_result_figures(rfpt, tmp_path):
    paths = write_result_figures(rfpt, tmp_path / "figs")
    assert [p.name for p in paths] == [f"{stem}.png" for stem in plotting.RESULT_FIGURES]
    for path in paths:
        _check_png(path, PAIR_PX if path.stem == "acceleration" else SINGLE_PX)


def test_other_robots_use_model_order_and_joint_names(tmp_path):
    from adaptive_rfpt.robots import load_robot

    robot = load_robot("double_pendulum")
    result = get_scenario("ur5").replace(robot={"name": "double_pendulum"}).run(duration=0.05)
    ax = plot_tracking_error(result).axes[0]
    assert [line.get_label() for line in ax.get_lines()] == robot.joint_names
    assert ax.get_ylabel() == "tracking error e [rad]"
    paths = write_result_figures(result, tmp_path)
    assert len(paths) == len(plotting.RESULT_FIGURES)


def test_decimation_keeps_extremes_and_bounds_points():
    K = 200_001
    t = np.linspace(0.0, 20.0, K)
    y = np.column_stack([np.sin(t), np.zeros(K)])
    y[123_457, 1] = 5.0
    y[7, 1] = -3.0
    ts, ys = plotting._decimate(t, y, max_points=4000)
    assert len(ys) <= 4001
    assert ys[:, 1].max() == 5.0 and ys[:, 1].min() == -3.0
    assert np.all(np.diff(ts[:, 1]) >= 0)  # time order kept
    assert ts[-1, 0] == t[-1]
    short_t, short_y = plotting._decimate(t[:10], y[:10, 0])
    np.testing.assert_array_equal(short_y, y[:10, 0])


def test_too_short_result_is_refused(rfpt):
    # A scenario refuses a run of one logged row; a partial result can hold one.
    two = get_scenario("paper-nominal").run(duration=2e-4)
    one_row = dataclasses.replace(two, **{name: getattr(two, name)[:1] for name in ARRAYS})
    with pytest.raises(ValueError, match="fewer than two"):
        plot_tracking_error(one_row)
    assert write_result_figures(one_row, "/nonexistent") == []


def test_transient_time():
    assert plotting.transient_time(20.0) == 2.0
    assert plotting.transient_time(4.0) == 2.0
    assert plotting.transient_time(1.0) == pytest.approx(0.1)


def test_no_pyplot_and_lower_layers_do_not_load_plotting():
    code = ("import sys, adaptive_rfpt.simulation, adaptive_rfpt.scenarios;"
            "assert 'adaptive_rfpt.plotting' not in sys.modules;"
            "import adaptive_rfpt.plotting;"
            "assert 'matplotlib.pyplot' not in sys.modules, 'pyplot imported'")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=60)
    assert done.returncode == 0, done.stderr


# -- convergence figures -------------------------------------------------------------


@pytest.fixture(scope="module")
def ur5_runs():
    """0.1 s of the ur5 with and without RFPT."""
    return {law: get_scenario("ur5").replace(controller=law, duration=0.1).run()
            for law in ("modified-slotine-li-rfpt", "modified-slotine-li")}


def test_convergence_figure_draws_both_errors_on_a_log_axis(ur5_runs, tmp_path):
    result = ur5_runs["modified-slotine-li-rfpt"]
    fig = plotting.plot_convergence(result)
    ax = fig.axes[0]
    assert ax.get_yscale() == "log"
    lines = {line.get_label(): line for line in ax.get_lines()}
    assert set(lines) == {"parameters", "torque"}
    np.testing.assert_allclose(lines["parameters"].get_ydata()[0], 0.5, rtol=1e-12)
    prediction = result.metadata["torque_prediction"]
    np.testing.assert_allclose(lines["torque"].get_ydata(), prediction["error"], rtol=1e-12)
    _check_png(save_figure(fig, tmp_path / "c.png"), SINGLE_PX)


def test_parameter_ratio_heat_map_shows_the_ratio_and_greys_zero_parameters(ur5_runs,
                                                                            tmp_path):
    result = ur5_runs["modified-slotine-li-rfpt"]
    fig = plotting.plot_parameter_ratio(result)
    image = fig.axes[0].get_images()[0]
    data = image.get_array()
    true = result.theta_true
    assert data.shape[0] == true.size  # one row per parameter
    zero = np.abs(true) <= plotting.RATIO_NEGLIGIBLE * np.abs(true).max()
    assert zero.any() and np.all(data.mask[zero]) and not np.any(data.mask[~zero])
    # the model error 1.5 at the start, on every parameter it scales
    np.testing.assert_allclose(data[~zero, 0], 1.5, rtol=1e-9)
    _check_png(save_figure(fig, tmp_path / "r.png"), SINGLE_PX)


def test_figures_of_a_result_without_true_parameters_say_so(ur5_runs):
    result = dataclasses.replace(ur5_runs["modified-slotine-li"], metadata={})
    for make in (plotting.plot_convergence, plotting.plot_parameter_ratio):
        texts = [t.get_text() for t in make(result).axes[0].texts]
        assert texts == ["true parameters unknown"]


def test_comparison_puts_every_law_on_one_chart(ur5_runs, tmp_path):
    fig = plotting.plot_convergence_comparison(ur5_runs)
    top, bottom = fig.axes[:2]
    labels = [line.get_label() for line in top.get_lines()]
    for law in ur5_runs:
        assert f"{law}: parameters" in labels and f"{law}: torque" in labels
    assert [line.get_label() for line in bottom.get_lines()] == list(ur5_runs)
    assert top.get_yscale() == bottom.get_yscale() == "log"
    save_figure(fig, tmp_path / "cmp.png")
    with pytest.raises(ValueError, match="at least one"):
        plotting.plot_convergence_comparison({})
