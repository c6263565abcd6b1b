"""One integration step of the plant with the torque held over the cycle.

Each integrator receives the cycle's state ``(q, dq, z)`` and the derivative
already evaluated there (``ddq``, ``dz``: the controller has seen that
``ddq``) and returns the next state.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

State = tuple[np.ndarray, np.ndarray, np.ndarray]


def explicit_euler(plant, t, dt, q, dq, z, tau, ddq, dz) -> State:
    """``q += δt dq; dq += δt ddq; z += δt dz`` (the paper's scheme, SPEC section 5)."""
    return q + dt * dq, dq + dt * ddq, z + dt * dz


def semi_implicit_euler(plant, t, dt, q, dq, z, tau, ddq, dz) -> State:
    """``dq += δt ddq; q += δt dq_new; z += δt dz`` (symplectic Euler)."""
    dq_next = dq + dt * ddq
    return q + dt * dq_next, dq_next, z + dt * dz


def rk4(plant, t, dt, q, dq, z, tau, ddq, dz) -> State:
    """Classic fourth-order Runge-Kutta with ``tau`` held constant."""
    h = 0.5 * dt
    k1 = (dq, ddq, dz)
    a2, _, d2 = plant.acceleration(t + h, q + h * k1[0], dq + h * k1[1], z + h * k1[2], tau)
    k2 = (dq + h * k1[1], a2, d2)
    a3, _, d3 = plant.acceleration(t + h, q + h * k2[0], dq + h * k2[1], z + h * k2[2], tau)
    k3 = (dq + h * k2[1], a3, d3)
    a4, _, d4 = plant.acceleration(t + dt, q + dt * k3[0], dq + dt * k3[1], z + dt * k3[2], tau)
    k4 = (dq + dt * k3[1], a4, d4)
    w = dt / 6.0
    return tuple(
        x + w * (a + 2.0 * b + 2.0 * c + d)
        for x, a, b, c, d in zip((q, dq, z), k1, k2, k3, k4, strict=True)
    )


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
