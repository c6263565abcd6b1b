"""Zero-phase filtering and differentiation of logged positions."""

from __future__ import annotations

import numpy as np
import pytest

from adaptive_rfpt.identification.filtering import (
    DEFAULT_CUTOFF,
    derive_states,
    edge_samples,
)
from adaptive_rfpt.identification.log import JointLog, LogError


def _sine_log(rate=1000.0, duration=6.0, jitter=0.0):
    t = np.arange(int(duration * rate)) / rate
    if jitter:
        t = t + jitter / rate * np.random.default_rng(0).uniform(-1, 1, t.size)
        t[0] = 0.0
    w = 2 * np.pi * np.array([0.3, 0.5])
    q = np.sin(w * t[:, None])
    return JointLog(t, q, np.zeros_like(q), ["a", "b"]), w


def test_derivatives_of_a_smooth_motion():
    log, w = _sine_log()
    states = derive_states(log)
    assert states.derived == ("dq", "ddq")
    t = states.trim(states.t)
    np.testing.assert_allclose(states.trim(states.dq), w * np.cos(w * t[:, None]),
                               rtol=0, atol=1e-5)
    np.testing.assert_allclose(states.trim(states.ddq), -w ** 2 * np.sin(w * t[:, None]),
                               rtol=0, atol=1e-3)


def test_ends_dropped_by_the_cutoff():
    log, _ = _sine_log()
    states = derive_states(log, cutoff=DEFAULT_CUTOFF)
    assert states.edge == edge_samples(DEFAULT_CUTOFF, 1000.0) == 200
    assert len(states.trim(states.t)) == len(log.t) - 400


def test_uneven_times_are_resampled():
    log, w = _sine_log(jitter=0.2)
    states = derive_states(log)
    assert states.resampled
    steps = np.diff(states.t)
    np.testing.assert_allclose(steps, steps[0], rtol=1e-9)
    np.testing.assert_allclose(steps[0], 1e-3, rtol=0.01)
    t = states.trim(states.t)
    np.testing.assert_allclose(states.trim(states.dq), w * np.cos(w * t[:, None]),
                               rtol=0, atol=1e-3)


def test_logged_states_pass_unchanged():
    log, w = _sine_log()
    log.dq, log.ddq = np.ones_like(log.q), np.zeros_like(log.q)
    states = derive_states(log)
    assert not states.filtered and states.edge == 0
    np.testing.assert_array_equal(states.dq, log.dq)


def test_a_log_shorter_than_the_filter_is_refused():
    log, _ = _sine_log(duration=0.3)
    with pytest.raises(LogError, match="shorter than the filter needs"):
        derive_states(log)


def test_cutoff_above_nyquist_is_refused():
    log, _ = _sine_log(rate=100.0)
    with pytest.raises(LogError, match="below half the log's sample rate"):
        derive_states(log, cutoff=60.0)
