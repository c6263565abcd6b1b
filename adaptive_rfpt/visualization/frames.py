"""Which logged samples a replay shows: decimation to a frame rate of simulated time."""

from __future__ import annotations

import math

import numpy as np

from ..errors import InputError

#: Default frame rate of a replay [frames per second of simulated time].
DEFAULT_FPS = 30.0
#: Most frames of one replay (30 fps over an hour; each frame stores every link's pose).
MAX_FRAMES = 100_000


class ReplayError(InputError):
    """A replay cannot be made as asked (its frame rate, its result or its robot)."""


def check_fps(fps: float) -> float:
    """``fps`` as a float, or a :class:`ReplayError` unless it is finite and positive."""
    value = float(fps)
    if not np.isfinite(value) or value <= 0.0:
        raise ReplayError(f"fps must be a positive finite number of frames per second, "
                          f"got {fps!r}")
    return value


def check_frames(t: np.ndarray, fps: float) -> int:
    """The frames of a replay of the log times ``t`` at ``fps``; a
    :class:`ReplayError` giving the number and the limit beyond :data:`MAX_FRAMES`."""
    fps = check_fps(fps)
    t = np.asarray(t, dtype=float)
    duration = float(t[-1] - t[0]) if t.ndim == 1 and len(t) else 0.0
    count = math.floor(duration * fps + 1e-9) + 1 if math.isfinite(duration * fps) else math.inf
    if count > MAX_FRAMES:
        top = (MAX_FRAMES - 1) / duration
        raise ReplayError(f"fps = {fps:g} gives {count:.3g} frames for the {duration:g} s "
                          f"replay; the limit is {MAX_FRAMES} frames: use fps <= {top:.4g}")
    return int(count)


def sample_at(t: np.ndarray, times: np.ndarray | float) -> np.ndarray:
    """Index of the logged sample nearest to each time in ``times`` [s].

    ``t`` (K,) is the nondecreasing log time [s]; times outside it map to the
    first or last sample.
    """
    t = np.asarray(t, dtype=float)
    times = np.asarray(times, dtype=float)
    right = np.clip(np.searchsorted(t, times), 0, len(t) - 1)
    left = np.clip(right - 1, 0, len(t) - 1)
    pick_left = np.abs(times - t[left]) <= np.abs(t[right] - times)
    return np.where(pick_left, left, right)


def frame_indices(t: np.ndarray, fps: float = DEFAULT_FPS) -> np.ndarray:
    """Indices of the samples shown at ``fps`` frames per second of simulated time.

    Frame ``k`` shows the sample nearest to ``t[0] + k / fps``, for
    ``k = 0 .. floor(duration * fps)``; the result has that many plus one
    entries (a single frame for a one-sample log).
    """
    fps = check_fps(fps)
    t = np.asarray(t, dtype=float)
    if t.ndim != 1 or len(t) == 0:
        raise ReplayError(f"a replay needs a non-empty 1-D time vector, got shape {t.shape}")
    if not np.all(np.isfinite(t)) or np.any(np.diff(t) < 0):
        raise ReplayError("the result's time vector must be finite and nondecreasing")
    count = check_frames(t, fps)
    return sample_at(t, t[0] + np.arange(count) / fps)
