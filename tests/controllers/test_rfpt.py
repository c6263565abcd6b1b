"""The RFPT deformation of docs/method.md §7 (paper eq. 9)."""

import numpy as np
import pytest

from adaptive_rfpt.controllers import GainError, RFPTDeformation, sigmoid


def test_sigmoid():
    assert sigmoid(0.0) == 0.0
    assert sigmoid(1.0) == pytest.approx(0.5)
    assert sigmoid(-3.0) == pytest.approx(-0.75)


def test_first_command_is_desired_and_step_formula(rng):
    rfpt = RFPTDeformation(K_c=-1e3, B_c=0.7, A_c=1e-2)
    d0, d1, f0 = rng.standard_normal((3, 4))
    r0 = rfpt.command(d0)
    np.testing.assert_array_equal(r0, d0)  # r_0 = ddq_des_0
    rfpt.observe(f0)
    r1 = rfpt.command(d1)
    h = f0 - d1
    B = 0.7 * sigmoid(1e-2 * np.linalg.norm(h))
    np.testing.assert_allclose(r1, (1 + B) * d0 + B * (-1e3) * h / np.linalg.norm(h), rtol=1e-14)
    assert rfpt.h_norm == pytest.approx(np.linalg.norm(h))


def test_fixed_point_keeps_command(rng):
    """If the response equals the desired value (h = 0), r_{n+1} = r_n."""
    rfpt = RFPTDeformation()
    d = rng.standard_normal(3)
    r0 = rfpt.command(d).copy()
    rfpt.observe(d)
    np.testing.assert_array_equal(rfpt.command(d), r0)


def test_converges_on_a_scalar_linear_plant():
    """On f(r) = 0.5 r + 1 the iteration finds the r with f(r) = desired."""
    rfpt = RFPTDeformation(K_c=-100.0, B_c=1.0, A_c=1e-3)
    desired = np.array([3.0])
    for _ in range(20000):
        r = rfpt.command(desired)
        rfpt.observe(0.5 * r + 1.0)
    np.testing.assert_allclose(0.5 * r + 1.0, desired, atol=1e-6)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"A_c": 0.0}, "A_c"),
        ({"A_c": -1e-8}, "A_c"),
        ({"K_c": 0.0}, "K_c"),
        ({"B_c": np.inf}, "B_c"),
        ({"K_c": "x"}, "K_c"),
    ],
)
def test_invalid_parameters(kwargs, match):
    with pytest.raises(GainError, match=match):
        RFPTDeformation(**kwargs)


def _diverging(rfpt, cycles=60, n=2):
    """Feed responses that grow 1.8x a cycle away from the desired zero: the monitor
    detects the divergence; returns the commands."""
    rfpt.reset()
    out = [rfpt.command(np.zeros(n))]
    for k in range(cycles):
        rfpt.observe(np.array([1e-3 * 1.8**k] + [0.0] * (n - 1)))
        out.append(rfpt.command(np.full(n, 0.25)))
    return np.array(out)


@pytest.mark.parametrize("fallback", ["none", "reset", "off"])
def test_fallbacks_after_a_detection(fallback):
    rfpt = RFPTDeformation(K_c=-1e3, B_c=1.0, A_c=1e-2, fallback=fallback)
    commands = _diverging(rfpt)
    report = rfpt.diagnostics(1e-4)
    assert report["count"] >= 1 and report["fallback"] == fallback
    first = report["warnings"][0]["cycle"]  # the index of the detecting command
    if fallback == "none":  # the deformation goes on
        assert not np.allclose(commands[first], 0.25)
    elif fallback == "reset":  # r restarts from ddq_des, then deforms again
        np.testing.assert_array_equal(commands[first], [0.25, 0.25])
        assert not np.allclose(commands[first + 1], 0.25)
    else:  # switched off: ddq_des itself from then on, until reset()
        np.testing.assert_array_equal(commands[first:], np.full((len(commands) - first, 2), 0.25))
        assert report["count"] == 1
        rfpt.reset()
        assert rfpt.warning_count == 0 and rfpt.r is None and rfpt.realized is None
