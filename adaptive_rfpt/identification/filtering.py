"""Zero-phase filtering and differentiation of logged positions (docs/method.md §17).

The positions are low-passed by a Butterworth filter of order :data:`ORDER`
run forwards and backwards (SciPy's ``filtfilt``: no phase lag, the
magnitude response squared; each end continued by a fitted cubic first),
then differentiated by central differences (``numpy.gradient``) for the
velocities and once more for the accelerations.
The first and last :data:`EDGE_PERIODS` periods of the cutoff are dropped:
there the filter sees the padding, not the robot. A log sampled unevenly
(steps differing by more than :data:`JITTER` relative) is first interpolated
onto an even grid at its median step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.signal import butter, filtfilt

from .defaults import DEFAULT_CUTOFF
from .log import JointLog, LogError

#: Order of the Butterworth filter (before the forward-backward pass doubles it).
ORDER = 4
#: Periods of the cutoff dropped at each end of the log.
EDGE_PERIODS = 2.0
#: Length of the smooth continuation at each end before filtering, in edge lengths.
PAD_EDGES = 3
#: Relative spread of the time steps above which the log is resampled.
JITTER = 0.01
#: Fewest samples left after the ends are dropped.
MIN_SAMPLES = 20


@dataclass(frozen=True)
class DerivedStates:
    """The log's samples with velocities and accelerations: ``t`` (K,), ``q``,
    ``dq``, ``ddq``, ``tau`` (K, n), all of the log's samples (the ends not yet
    dropped); ``derived``: which of dq, ddq were computed (empty: all logged);
    ``edge``: the samples to drop at each end; ``resampled``; the filter's
    ``cutoff`` and the sample ``rate`` [Hz]."""

    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray
    tau: np.ndarray
    derived: tuple[str, ...]
    edge: int
    resampled: bool
    cutoff: float
    rate: float

    @property
    def filtered(self) -> bool:
        """Whether the states come from the filter."""
        return bool(self.derived)

    def trim(self, x: np.ndarray) -> np.ndarray:
        """``x`` (K, ...) without the :attr:`edge` samples at each end."""
        return x[self.edge:len(x) - self.edge]


def sample_rate(t: np.ndarray) -> float:
    """Samples per second of the times ``t`` [Hz] (their median step)."""
    return 1.0 / float(np.median(np.diff(t)))


def lowpass(x: np.ndarray, cutoff: float, rate: float) -> np.ndarray:
    """``x`` (K, ...) low-passed along axis 0 at ``cutoff`` [Hz], zero phase, at
    ``rate`` [Hz]. Each end is first extended by :data:`PAD_EDGES` edge lengths
    (:func:`edge_samples`) of the cubic fitted to its last edge length of
    samples, so the filter starts and ends on a smooth continuation (SciPy's
    odd reflection flips the second derivative there)."""
    x = np.asarray(x, dtype=float)
    shape = x.shape
    flat = x.reshape(len(x), -1)
    edge = edge_samples(cutoff, rate)
    span = max(min(edge, len(x)), 4)
    pad = PAD_EDGES * edge
    head = _cubic_extension(flat[:span][::-1], pad)[::-1]
    tail = _cubic_extension(flat[-span:], pad)
    b, a = butter(ORDER, cutoff / (0.5 * rate))
    out = filtfilt(b, a, np.vstack([head, flat, tail]), axis=0, padlen=0)
    return out[pad:pad + len(x)].reshape(shape)


def _cubic_extension(x: np.ndarray, pad: int) -> np.ndarray:
    """``pad`` samples continuing ``x`` (span, m) past its last row by the cubic
    least-squares fit of its rows (samples at unit spacing)."""
    span = len(x)
    s = (np.arange(span) - (span - 1)) / span  # 0 at the last sample, scaled for conditioning
    V = np.vander(s, 4)
    coef, *_ = np.linalg.lstsq(V, x, rcond=None)
    ahead = np.arange(1, pad + 1) / span
    return np.vander(ahead, 4) @ coef


def edge_samples(cutoff: float, rate: float) -> int:
    """Samples dropped at each end for a filter at ``cutoff`` [Hz] at ``rate`` [Hz]."""
    return int(math.ceil(EDGE_PERIODS * rate / cutoff))


def derive_states(log: JointLog, *, cutoff: float = DEFAULT_CUTOFF,
                  logged_velocity: bool = False) -> DerivedStates:
    """Velocities and accelerations for identification.

    A log with both ``dq`` and ``ddq`` is used as it is (nothing filtered, no
    sample dropped). Otherwise the positions are filtered and differentiated
    (``logged_velocity``: the logged ``dq`` is filtered and differentiated for
    ``ddq`` instead), and the filtered positions are used. The torques are
    returned raw: the pipeline filters them and the regressor alike (parallel
    filtering). Nothing is dropped here: :attr:`DerivedStates.edge` says how
    many samples to drop at each end once everything is filtered.
    """
    if log.dq is not None and log.ddq is not None:
        return DerivedStates(log.t, log.q, log.dq, log.ddq, log.tau, (), 0, False, cutoff,
                             sample_rate(log.t) if len(log.t) > 1 else 0.0)
    if logged_velocity and log.dq is None:
        raise LogError(f"{log.source}: no <joint>.dq columns to use as logged velocities")
    t, q, tau = log.t, log.q, log.tau
    dq_logged = log.dq
    if len(t) < 2:
        raise LogError(f"{log.source}: {len(t)} sample: too short to filter")
    steps = np.diff(t)
    step = float(np.median(steps))
    resampled = bool(np.max(np.abs(steps - step)) > JITTER * step)
    if resampled:
        grid = t[0] + step * np.arange(int(math.floor((t[-1] - t[0]) / step + 1e-9)) + 1)
        q = _interpolate(grid, t, q)
        tau = _interpolate(grid, t, tau)
        dq_logged = None if dq_logged is None else _interpolate(grid, t, dq_logged)
        t = grid
    rate = 1.0 / step
    if not 0.0 < cutoff < 0.5 * rate:
        raise LogError(f"the filter's cutoff {cutoff:g} Hz must be below half the log's "
                       f"sample rate ({rate:.6g} Hz): give --cutoff below {0.5 * rate:.6g}")
    edge = edge_samples(cutoff, rate)
    if len(t) < 2 * edge + MIN_SAMPLES:
        raise LogError(f"{log.source}: {len(t)} samples ({t[-1] - t[0]:.3g} s) is shorter than "
                       f"the filter needs: {2 * edge + MIN_SAMPLES} samples ({edge} dropped at "
                       f"each end at a {cutoff:g} Hz cutoff); log longer or raise --cutoff")
    q = lowpass(q, cutoff, rate)
    if logged_velocity:
        dq = lowpass(dq_logged, cutoff, rate)
        derived = ("ddq",)
    else:
        dq = np.gradient(q, step, axis=0)
        derived = ("dq", "ddq")
    ddq = np.gradient(dq, step, axis=0)
    return DerivedStates(t, q, dq, ddq, tau, derived, edge, resampled, cutoff, rate)


def _interpolate(grid: np.ndarray, t: np.ndarray, x: np.ndarray) -> np.ndarray:
    return np.column_stack([np.interp(grid, t, x[:, j]) for j in range(x.shape[1])])


__all__ = ["DEFAULT_CUTOFF", "EDGE_PERIODS", "ORDER", "DerivedStates", "derive_states",
           "edge_samples", "lowpass", "sample_rate"]
