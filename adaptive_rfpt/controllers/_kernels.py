"""Compiled arithmetic of the controllers for the fast control cycle (issue 7).

The same mathematics as :mod:`.error_metric` (diagonal Λ), :mod:`.rfpt`
(monitor with fallback ``"none"``) and :mod:`.tuning` (Gram-Schmidt), written
as scalar loops over preallocated arrays. With numba (the ``fast`` extra)
they are compiled with ``@njit(cache=True)``; without it, or with the
environment variable ``ADAPTIVE_RFPT_NO_NUMBA=1``, they are the plain Python
functions (slow, but the same arithmetic: ``NUMBA_DISABLE_JIT=1`` runs them
as Python with numba installed, which the tests compare bit for bit).
"""

from __future__ import annotations

import math
import os

#: Environment variable that switches numba off (the NumPy loop runs).
NO_NUMBA_ENV = "ADAPTIVE_RFPT_NO_NUMBA"

try:
    if os.environ.get(NO_NUMBA_ENV, "") not in ("", "0"):
        raise ImportError(f"{NO_NUMBA_ENV} is set")
    import numba as _numba

    HAVE_NUMBA = True
except ImportError:
    _numba = None
    HAVE_NUMBA = False


def jit(func):
    """``numba.njit(cache=True)`` when numba is available, else ``func`` itself."""
    if _numba is None:
        return func
    return _numba.njit(cache=True)(func)


#: Slots of the RFPT state vector (the attributes of RFPTDeformation).
RS_CYCLE, RS_H_LAST, RS_H_START, RS_ENVELOPE, RS_RISING, RS_H_NORM, RS_HAS_PREV, RS_COUNT = range(8)
RS_SIZE = 8
#: Constants vector of the RFPT: K_c, B_c, A_c, h_min, window, growth, decay, fraction.
RC_SIZE = 8


@jit
def error_signals(q, dq, qN, dqN, ddqN, xi, lam, lam2, two_lam, e, de, S, v, dv, ddq_des):
    """:meth:`ErrorMetric.signals` with diagonal Λ, into the output arrays."""
    for i in range(q.shape[0]):
        ei = qN[i] - q[i]
        dei = dqN[i] - dq[i]
        integral = lam2[i] * xi[i]
        two_le = two_lam[i] * ei
        Si = (dei + two_le) + integral
        dvi = (ddqN[i] + two_lam[i] * dei) + lam2[i] * ei
        e[i] = ei
        de[i] = dei
        S[i] = Si
        v[i] = (dqN[i] + two_le) + integral
        dv[i] = dvi
        ddq_des[i] = dvi + lam[i] * Si


@jit
def rfpt_command(ddq_des, realized, r, state, const, warnings):
    """:meth:`RFPTDeformation.command` (fallback ``"none"``): updates ``r`` in place.

    Returns 1 when the monitor recorded a detection this cycle (its cycle,
    ‖h‖, growth and rising cycles in row ``state[RS_COUNT]`` of ``warnings``
    while there is room), else 0.
    """
    n = ddq_des.shape[0]
    state[RS_CYCLE] += 1.0
    if state[RS_HAS_PREV] == 0.0:
        for i in range(n):
            r[i] = ddq_des[i]
        state[RS_H_NORM] = 0.0
        return 0
    ss = 0.0
    for i in range(n):
        h = realized[i] - ddq_des[i]
        ss += h * h
    norm = math.sqrt(ss)
    state[RS_H_NORM] = norm
    detected = 0
    if norm > state[RS_H_LAST]:
        state[RS_RISING] += 1.0
        if state[RS_RISING] >= const[4] and norm >= const[5] * state[RS_H_START]:
            detected = 1
            h_start = state[RS_H_START]
            row = int(state[RS_COUNT])
            if row < warnings.shape[0]:
                warnings[row, 0] = state[RS_CYCLE] - 1.0
                warnings[row, 1] = norm
                warnings[row, 2] = norm / h_start if h_start > 0.0 else math.inf
                warnings[row, 3] = state[RS_RISING]
            state[RS_COUNT] = row + 1.0
            state[RS_RISING] = 0.0
            state[RS_H_START] = norm
    else:
        state[RS_RISING] = 0.0
        envelope = state[RS_ENVELOPE] * const[6]
        if norm > envelope:
            envelope = norm
        state[RS_ENVELOPE] = envelope
        floor = const[7] * envelope
        state[RS_H_START] = norm if norm > floor else floor
    state[RS_H_LAST] = norm
    if norm > const[3]:
        x = const[2] * norm
        B = const[1] * (x / (1.0 + abs(x)))
        c = B * const[0] / norm
        for i in range(n):
            r[i] = (1.0 + B) * r[i] + c * (realized[i] - ddq_des[i])
    return detected


@jit
def gram_schmidt_step(Z, b, epsilon, zt, bt, norms2, out):
    """:func:`~.tuning.gram_schmidt_step` into ``out`` (``zt``, ``bt``, ``norms2``: work)."""
    n, p = Z.shape
    for i in range(n):
        bt[i] = b[i]
        for k in range(p):
            zt[i, k] = Z[i, k]
    for i in range(n):
        for j in range(i):
            nj = norms2[j]
            if nj > epsilon:
                d = 0.0
                for k in range(p):
                    d += zt[i, k] * zt[j, k]
                c = d / nj
                for k in range(p):
                    zt[i, k] -= c * zt[j, k]
                bt[i] -= c * bt[j]
        d = 0.0
        for k in range(p):
            d += zt[i, k] * zt[i, k]
        norms2[i] = d
    for i in range(n):
        bt[i] = bt[i] / (norms2[i] + epsilon)
    for k in range(p):
        acc = 0.0
        for i in range(n):
            acc += zt[i, k] * bt[i]
        out[k] = acc


@jit
def geometric_tuning(Z, tau, theta, dt, alpha, epsilon, scale, scaled, work_z, work_b, norms2,
                     b, step, theta_next):
    """``Θ^ + δt · step`` of :class:`~.tuning.GeometricTuning` into ``theta_next``;
    ``scaled``: use ``scale`` (``Z diag(s)`` and the step times ``α s``)."""
    n, p = Z.shape
    for i in range(n):
        acc = 0.0
        for k in range(p):
            acc += Z[i, k] * theta[k]
        b[i] = tau[i] - acc
    if scaled:
        for i in range(n):
            for k in range(p):
                work_z[i, k] = Z[i, k] * scale[k]
        gram_schmidt_step(work_z, b, epsilon, work_z, work_b, norms2, step)
        for k in range(p):
            theta_next[k] = theta[k] + dt * ((alpha * scale[k]) * step[k])
    else:
        gram_schmidt_step(Z, b, epsilon, work_z, work_b, norms2, step)
        if alpha == 1.0:
            for k in range(p):
                theta_next[k] = theta[k] + dt * step[k]
        else:
            for k in range(p):
                theta_next[k] = theta[k] + dt * (alpha * step[k])
