"""The four paper scenarios against an independent implementation of the paper's method.

Everything below the imports is written from the paper's equations alone (the
closed-form plant of eq. 10, the metric of section 2.1, the Gram-Schmidt tuning
of 2.2, the RFPT of eq. 9, LuGre friction, explicit Euler in the order of the
method's loop), in paper joint order, with no code of the package. The
package's runs of the built-in scenarios (URDF plant, paper parameter space)
must agree with it: this pins the initial state (at rest), the gains, the
order of operations and the logging convention, not only the physics.
"""

from __future__ import annotations

import numpy as np
import pytest

from adaptive_rfpt.robots import PAPER_FROM_MODEL
from adaptive_rfpt.scenarios import get_scenario

DT, LAM, ALPHA, KD, KC, BC, AC = 1e-4, 10.0, 1.0, 100.0, -1e7, 1.0, 1e-8
EPS, H_MIN = 1e-6, 1e-10
M, m, th, L, g = 30.0, 10.0, 20.0, 2.0, 10.0
THETA_INI = np.array([50.0, 175.0, 50.0, 80.0, 400.0])
# LuGre at the cart (paper axle 3).
S0, S1, S2, FC, FS, VS = 1e5, np.sqrt(1e5), 0.4, 10.0, 15.0, 0.01
AMP = np.array([[0.3, 0.1], [0.5, 0.3], [0.5, 0.3]])
OMEGA = np.array([[0.7, 2.3], [1.1, 3.1], [0.5, 1.7]])


def nominal(t):
    s, c = np.sin(OMEGA * t), np.cos(OMEGA * t)
    return (AMP * s).sum(1), (AMP * OMEGA * c).sum(1), -(AMP * OMEGA**2 * s).sum(1)


def Y(q, dq, v, a):
    """H(q) a + C(q, dq) v + g(q) = Y Θ for the paper's Θ (paper order)."""
    c1, s1 = np.cos(q[0]), np.sin(q[0])
    return np.array([[c1 * a[2], a[0], a[1], 0.0, -s1],
                     [0.0, 0.0, a[0] + a[1], 0.0, 0.0],
                     [c1 * a[0] - s1 * dq[0] * v[0], 0.0, 0.0, a[2], 0.0]])


def plant_acceleration(q, dq, tau):
    c1, s1 = np.cos(q[0]), np.sin(q[0])
    H = np.array([[m * L**2 + th, th, m * L * c1], [th, th, 0.0], [m * L * c1, 0.0, m + M]])
    rhs = tau - np.array([-m * g * L * s1, 0.0, -m * L * s1 * dq[0] ** 2])
    return np.linalg.solve(H, rhs)


def gram_schmidt(Z, b):
    rows, bt, norms = [z.copy() for z in Z], list(b), []
    for i in range(len(rows)):
        for j in range(i):
            if norms[j] > EPS:
                c = rows[i] @ rows[j] / norms[j]
                rows[i] = rows[i] - c * rows[j]
                bt[i] -= c * bt[j]
        norms.append(rows[i] @ rows[i])
    return sum(r * bi / (n + EPS) for r, bi, n in zip(rows, bt, norms, strict=True))


def independent_run(duration, rfpt, lugre):
    q, dq, xi, z = np.zeros(3), np.zeros(3), np.zeros(3), 0.0
    theta = THETA_INI.copy()
    r = f_prev = None
    log = []
    for k in range(int(round(duration / DT))):
        qN, dqN, ddqN = nominal(k * DT)
        e, de = qN - q, dqN - dq
        S = de + 2 * LAM * e + LAM**2 * xi
        v = dqN + 2 * LAM * e + LAM**2 * xi
        dv = ddqN + 2 * LAM * de + LAM**2 * e
        ddq_des = dv + LAM * S
        if not rfpt:
            a = dv
        elif r is None:
            a = r = ddq_des.copy()
        else:
            h = f_prev - ddq_des
            nh = np.linalg.norm(h)
            if nh > H_MIN:
                B = BC * (AC * nh) / (1 + abs(AC * nh))
                r = (1 + B) * r + B * KC * h / nh
            a = r
        tau = Y(q, dq, v, a) @ theta + KD * S
        friction, dz = np.zeros(3), 0.0
        if lugre:
            G = FC + (FS - FC) * np.exp(-((dq[2] / VS) ** 2))
            dz = dq[2] - S0 * abs(dq[2]) * z / G
            friction[2] = S0 * z + S1 * dz + S2 * dq[2]
        ddq = plant_acceleration(q, dq, tau - friction)
        log.append((e.copy(), theta.copy()))
        Z = Y(q, dq, dq, ddq)
        theta = theta + DT * ALPHA * gram_schmidt(Z, tau - Z @ theta)
        xi, q, dq, z = xi + DT * e, q + DT * dq, dq + DT * ddq, z + DT * dz
        f_prev = ddq
    return np.array([x[0] for x in log]), np.array([x[1] for x in log])


SCENARIOS = {"paper-nominal": (False, False), "paper-nominal-rfpt": (True, False),
             "paper-lugre": (False, True), "paper-lugre-rfpt": (True, True)}


@pytest.mark.parametrize("name", list(SCENARIOS))
def test_builtin_paper_scenario_matches_the_independent_implementation(name):
    duration = 0.5
    e_ref, theta_ref = independent_run(duration, *SCENARIOS[name])
    result = get_scenario(name).run(duration=duration)
    e = result.e[:, list(PAPER_FROM_MODEL)]
    assert e.shape == e_ref.shape
    # The URDF plant and the closed form differ by ~1e-14 (tests/dynamics), which the
    # RFPT's K_c = -1e7 amplifies to ~1e-6 over 0.5 s; starting on the nominal motion
    # instead of at rest changes e by 100 % and Θ^ by several per cent.
    np.testing.assert_allclose(e, e_ref, rtol=0, atol=1e-6 * np.max(np.abs(e_ref)))
    np.testing.assert_allclose(result.theta_hat, theta_ref, rtol=1e-5)
