"""The torque of the Slotine-Li family and of computed torque (docs/method.md §6)."""

from __future__ import annotations

import math

import numpy as np

from ..declarations import Component, Setting
from ..kernels import kernel
from .gains import GainError
from .row_projections import rows_times

#: The Slotine-Li torque's declaration: its damping gain (a scenario's ``gains.K_D``;
#: also ``{relative = κ}``, κ [1/s] times the model's inertia matrix at the start).
DECLARATION = Component(
    "torque",
    doc="The Slotine-Li torque τ = Y(q, dq, v, a) Θ^ + K_D S (computed torque has no gain).",
    section="§6",
    error=GainError,
    settings=(Setting("K_D", np.float64, 100.0, "the damping gain K_D of S (positive "
                      "definite; a scenario may give {relative = κ})",
                      unit="N m s/rad or N s/m", low=0.0, strict=True, array=True),),
)


@kernel
def control_torque(slotine_li, diagonal_gain, Y, theta, K_D, S, tau):
    """``τ = Y Θ^ + K_D S`` (``slotine_li``) or ``τ = Y Θ^`` into ``tau`` (n,).

    With the Slotine-Li regressor ``Y(q, dq, v, a)`` this is
    ``H^ a + C^(q, dq) v + g^ + K_D S``; with ``Y = Z(q, dq, a)`` computed
    torque ``H^ a + C^ dq + g^``. ``K_D`` (n, n); ``diagonal_gain``: use its
    diagonal only (the same numbers when it is diagonal). Returns whether
    every entry of ``tau`` is finite.
    """
    n = Y.shape[0]
    finite = True
    rows_times(Y, theta, tau)  # Y Θ^, each row summed in order
    for i in range(n):
        acc = tau[i]
        if slotine_li:
            if diagonal_gain:
                damping = K_D[i, i] * S[i]
            else:
                damping = 0.0
                for j in range(n):
                    damping += K_D[i, j] * S[j]
            acc = acc + damping
        tau[i] = acc
        if not math.isfinite(acc):
            finite = False
    return finite
