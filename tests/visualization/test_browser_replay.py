"""The HTML replay in a real browser: headless Chromium renders the robot and animates it.

Two screenshots of the 20 s cart-beam-hamper replay, opened paused at two
animation times (``replay.html#t=SECONDS``), must show the cart's blue and the
hamper's red and differ where the robot moved. Skipped only where no Chromium
is installed.
"""

from __future__ import annotations

import shutil
import subprocess

import matplotlib.image
import numpy as np
import pytest

from adaptive_rfpt.visualization import play_live

CHROMIUM = shutil.which("chromium")
pytestmark = pytest.mark.skipif(
    CHROMIUM is None, reason="Chromium is not installed (no 'chromium' on PATH)"
)

WIDTH, HEIGHT = 800, 600
#: Meshcat's controls (top right; closed in a window this narrow) and the legend
#: (bottom left), left out of the colour checks.
PANEL = (slice(0, 30), slice(WIDTH - 260, WIDTH))
LEGEND = (slice(HEIGHT - 40, HEIGHT), slice(0, WIDTH))
#: The two animation times [s] compared: half a period (4 s) apart, the cart at its extremes.
TIMES = (1.0, 3.0)


def start_screenshot(url: str, png, profile) -> subprocess.Popen:
    """Start headless Chromium writing a (WIDTH x HEIGHT) screenshot of ``url`` to ``png``."""
    command = [
        CHROMIUM,
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--enable-unsafe-swiftshader",
        "--disable-dev-shm-usage",
        "--hide-scrollbars",
        f"--user-data-dir={profile}",
        f"--screenshot={png}",
        f"--window-size={WIDTH},{HEIGHT}",
        "--virtual-time-budget=4000",
        url,
    ]
    return subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT)


def finish_screenshot(process: subprocess.Popen, png) -> np.ndarray:
    """Wait for ``process`` and read its screenshot as RGB (HEIGHT, WIDTH, 3)."""
    try:
        output, _ = process.communicate(timeout=60)
    except subprocess.TimeoutExpired:
        process.kill()
        process.communicate()
        raise
    assert png.is_file(), f"Chromium wrote no screenshot:\n{output.decode()[-2000:]}"
    image = matplotlib.image.imread(png)[..., :3]
    assert image.shape == (HEIGHT, WIDTH, 3)
    return image


def screenshots(page, times, workdir) -> list[np.ndarray]:
    """Screenshots of the replay ``page`` paused at each time (taken in parallel)."""
    runs = []
    for k, time in enumerate(times):
        png = workdir / f"shot_{k}.png"
        url = f"{page.resolve().as_uri()}#t={time}"
        runs.append((start_screenshot(url, png, workdir / f"profile_{k}"), png))
    return [finish_screenshot(process, png) for process, png in runs]


def scene_mask() -> np.ndarray:
    mask = np.ones((HEIGHT, WIDTH), dtype=bool)
    mask[PANEL] = False
    mask[LEGEND] = False
    return mask


def chromaticity(image: np.ndarray) -> np.ndarray:
    return image / np.maximum(image.sum(axis=-1, keepdims=True), 1e-6)


def hamper_red(image: np.ndarray) -> np.ndarray:
    """Pixels of the hamper's red (0.8, 0.15, 0.15) under Meshcat's white lights."""
    c = chromaticity(image)
    return (c[..., 0] > 0.55) & (image[..., 0] > 0.3) & scene_mask()


def cart_blue(image: np.ndarray) -> np.ndarray:
    """Pixels of the cart's blue (0.15, 0.35, 0.75): its red share (0.12) is below
    anything on Meshcat's sky-blue to midnight-blue background (>= 0.156)."""
    c = chromaticity(image)
    return (c[..., 0] < 0.14) & (c[..., 1] > 0.2) & (c[..., 2] > 0.5) & scene_mask()


def centroid(mask: np.ndarray) -> np.ndarray:
    rows, cols = np.nonzero(mask)
    return np.array([cols.mean(), rows.mean()])


def test_browser_renders_the_robot_and_animates_it(cbh_replay_html, tmp_path):
    first, second = screenshots(cbh_replay_html, TIMES, tmp_path)
    for image in (first, second):
        colours = np.unique((image[scene_mask()] * 63).round().astype(int), axis=0)
        assert len(colours) > 100, "the page shows hardly anything (did WebGL render?)"
        assert hamper_red(image).sum() > 500, "no hamper red in the screenshot"
        assert cart_blue(image).sum() > 200, "no cart blue in the screenshot"
    # the frames differ, and the robot moved between them
    assert np.abs(first - second)[scene_mask()].mean() > 0.002
    cart_shift = centroid(cart_blue(second)) - centroid(cart_blue(first))
    hamper_shift = centroid(hamper_red(second)) - centroid(hamper_red(first))
    # the cart runs from x = +1 m (t = 1 s) to x = -1 m (t = 3 s): leftwards on screen
    assert cart_shift[0] < -50, cart_shift
    assert np.linalg.norm(hamper_shift) > 20, hamper_shift


def test_live_viewer_shows_the_robot_in_the_browser(viz_cbh, make_result, tmp_path):
    """play_live waits for the browser, which then shows the robot over the websocket."""
    png = tmp_path / "live.png"
    browser = []

    def open_in_chromium(url):
        browser.append(start_screenshot(url, png, tmp_path / "profile_live"))

    result = make_result(viz_cbh, duration=1.0)
    try:
        play_live(
            result, open_url_callback=open_in_chromium, wait_for_browser=True, browser_timeout=30.0
        )
    finally:
        image = finish_screenshot(browser[0], png)
    assert hamper_red(image).sum() > 500, "no hamper red in the live viewer"
    assert cart_blue(image).sum() > 200, "no cart blue in the live viewer"


def stand_in_orange(image: np.ndarray) -> np.ndarray:
    """Pixels of the stand-in shapes' orange (1, 0.55, 0.1, translucent): a red share
    above 0.5 and a blue share below 0.2, which Meshcat's blue background never has."""
    c = chromaticity(image)
    return (c[..., 0] > 0.5) & (c[..., 2] < 0.2) & (image[..., 0] > 0.3) & scene_mask()


def test_links_whose_meshes_are_missing_show_as_stand_in_shapes(outside_robots, make_result,
                                                                tmp_path):
    """The arm's URDF outside its package: no mesh resolves, yet the page shows its links."""
    import warnings

    from adaptive_rfpt.robots import load_robot
    from adaptive_rfpt.visualization import write_replay_html

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        robot = load_robot(outside_robots.elsewhere, lock_joints=["J5"])
    assert {m.link for m in robot.missing_meshes} == {"upper", "fore"}
    page = write_replay_html(make_result(robot, duration=1.0), tmp_path / "replay.html",
                             robot=robot, ghost=False)
    [image] = screenshots(page, (0.5,), tmp_path)
    # ~18000 such pixels with the stand-ins; ~500 (the axes' red line) with no geometry,
    # which is what the page showed before missing meshes got stand-ins.
    assert stand_in_orange(image).sum() > 5000, "no stand-in shape in the screenshot"
