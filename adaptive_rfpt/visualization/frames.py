"""Which logged samples a replay shows: decimation to a frame rate of simulated time."""

from __future__ import annotations

import numpy as np

#: Default frame rate of a replay [frames per second of simulated time].
DEFAULT_FPS = 30.0


def check_fps(fps: float) -> float:
    """``fps`` as a float, or a ``ValueError`` unless it is finite and positive."""
    value = float(fps)
    if not np.isfinite(value) or value <= 0.0:
        raise ValueError(f"fps must be a positive finite number of frames per second, got {fps!r}")
    return value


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
        raise ValueError(f"a replay needs a non-empty 1-D time vector, got shape {t.shape}")
    if not np.all(np.isfinite(t)) or np.any(np.diff(t) < 0):
        raise ValueError("the result's time vector must be finite and nondecreasing")
    duration = float(t[-1] - t[0])
    count = int(np.floor(duration * fps + 1e-9)) + 1
    return sample_at(t, t[0] + np.arange(count) / fps)
