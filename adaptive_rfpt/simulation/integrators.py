"""One integration step of the plant with the torque held over the cycle (docs/method.md §12).

Each integrator receives the cycle's state ``(q, dq, z)`` and the derivative
already evaluated there (``ddq``, ``dz``: the controller has seen that
``ddq``) and returns the next state. The laws (:func:`euler_update`,
:func:`semi_implicit_euler_update`, :func:`rk4_stage_state`,
:func:`rk4_combine`) work in place; the functions of :data:`INTEGRATORS`
return new arrays.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from ..kernels import as_array, kernel

State = tuple[np.ndarray, np.ndarray, np.ndarray]


@kernel
def euler_update(dt, q, dq, ddq, z, dz):
    """``q += δt dq; dq += δt ddq; z += δt dz`` (the paper's scheme), in place."""
    for i in range(q.shape[0]):
        qi = q[i] + dt * dq[i]
        dq[i] = dq[i] + dt * ddq[i]
        q[i] = qi
    for i in range(z.shape[0]):
        z[i] = z[i] + dt * dz[i]


@kernel
def semi_implicit_euler_update(dt, q, dq, ddq, z, dz):
    """``dq += δt ddq; q += δt dq_new; z += δt dz`` (symplectic Euler), in place."""
    for i in range(q.shape[0]):
        dq[i] = dq[i] + dt * ddq[i]
        q[i] = q[i] + dt * dq[i]
    for i in range(z.shape[0]):
        z[i] = z[i] + dt * dz[i]


@kernel
def rk4_stage_state(x, h, k, out):
    """``out = x + h k``: the state at which a Runge-Kutta stage is evaluated."""
    for i in range(x.shape[0]):
        out[i] = x[i] + h * k[i]


@kernel
def rk4_combine(x, w, k1, k2, k3, k4):
    """``x += w (k1 + 2 k2 + 2 k3 + k4)`` (``w = δt / 6``), in place."""
    for i in range(x.shape[0]):
        x[i] = x[i] + w * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])


@kernel
def within_bound(q, dq, z, bound):
    """Whether every ``|q|, |dq|`` is at most ``bound`` and every ``z`` is finite
    (not a number fails)."""
    for i in range(q.shape[0]):
        if not (abs(q[i]) <= bound and abs(dq[i]) <= bound):
            return False
    for i in range(z.shape[0]):
        if not math.isfinite(z[i]):
            return False
    return True


def _copies(*arrays) -> list[np.ndarray]:
    return [np.array(as_array(x)) for x in arrays]


def explicit_euler(plant, t, dt, q, dq, z, tau, ddq, dz) -> State:
    """``q += δt dq; dq += δt ddq; z += δt dz`` (the paper's scheme, docs/method.md §12)."""
    q, dq, z = _copies(q, dq, z)
    euler_update(float(dt), q, dq, as_array(ddq), z, as_array(dz))
    return q, dq, z


def semi_implicit_euler(plant, t, dt, q, dq, z, tau, ddq, dz) -> State:
    """``dq += δt ddq; q += δt dq_new; z += δt dz`` (symplectic Euler)."""
    q, dq, z = _copies(q, dq, z)
    semi_implicit_euler_update(float(dt), q, dq, as_array(ddq), z, as_array(dz))
    return q, dq, z


def rk4(plant, t, dt, q, dq, z, tau, ddq, dz) -> State:
    """Classic fourth-order Runge-Kutta with ``tau`` held constant."""
    x = _copies(q, dq, z)
    k = [tuple(_copies(dq, ddq, dz))]
    for h in (0.5 * dt, 0.5 * dt, dt):
        prev = k[-1]
        stage = [np.empty_like(v) for v in x]
        for v, kv, out in zip(x, prev, stage, strict=True):
            rk4_stage_state(v, h, kv, out)
        a, _, d = plant.acceleration(t + h, stage[0], stage[1], stage[2], tau)
        k.append((stage[1], as_array(a), as_array(d)))
    w = dt / 6.0
    for i, v in enumerate(x):
        rk4_combine(v, w, k[0][i], k[1][i], k[2][i], k[3][i])
    return tuple(x)


#: Integrator names -> step functions.
INTEGRATORS: dict[str, Callable[..., State]] = {
    "euler": explicit_euler,
    "semi-implicit-euler": semi_implicit_euler,
    "rk4": rk4,
}


def get_integrator(name: str) -> Callable[..., State]:
    """An integrator by name (see :data:`INTEGRATORS`)."""
    try:
        return INTEGRATORS[name]
    except KeyError:
        raise ValueError(
            f"unknown integrator {name!r}: choose one of {', '.join(INTEGRATORS)}"
        ) from None
