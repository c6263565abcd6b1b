"""Why a run with LuGre friction diverged: a bristle too stiff for the step.

LuGre's ``F = σ0 z + σ1 dz + σ2 v`` acts on a joint of mobility
``m_j = (H⁻¹)_jj`` as a spring ``σ0`` and a damper ``σ1 + σ2`` (while the
bristle sticks, ``dz ≈ v``). An explicit step of ``δt`` resolves them only
while ``δt √(σ0 m_j)`` and ``δt (σ1 + σ2) m_j`` stay well below 2. The
paper's values (σ0 = 1e5, σ1 = √1e5) are for a 4.5 kg cart; on a light
joint they are far beyond (docs/method.md §10).
"""

from __future__ import annotations

import numpy as np

from ..disturbances import LuGreFriction

#: From this value of either number on, the LuGre friction is named as the likely cause.
STIFF = 1.0


def lugre_stiffness_hint(plant, q: np.ndarray, dt: float) -> str | None:
    """``likely cause: ...`` naming the LuGre joints too stiff for ``dt`` at ``q``
    (n,), or None when none is (or the plant has no LuGre friction)."""
    models = [f for f in plant.friction if isinstance(f, LuGreFriction)]
    if not models:
        return None
    try:
        mobility = np.diag(np.linalg.inv(np.asarray(plant.dynamics.inertia(q), dtype=float)))
    except (np.linalg.LinAlgError, ValueError, AttributeError):
        return None
    names = list(plant.dynamics.joint_names)
    stiff = []
    for model in models:
        for j in model.joints:
            spring = dt * float(np.sqrt(model.sigma0 * max(mobility[j], 0.0)))
            damper = dt * (model.sigma1 + model.sigma2) * float(mobility[j])
            if max(spring, damper) >= STIFF:
                stiff.append(f"{names[j]!r} (dt sqrt(sigma0 m) = {spring:.3g}, "
                             f"dt (sigma1 + sigma2) m = {damper:.3g}, m = (H^-1)_jj = "
                             f"{mobility[j]:.3g})")
    if not stiff:
        return None
    return ("likely cause: the LuGre friction at " + ", ".join(stiff) + f" is too stiff for "
            f"dt = {dt:g} s (an explicit step needs both numbers well below 2): lower dt, or "
            "scale sigma0 and sigma1 down to the joint")


__all__ = ["STIFF", "lugre_stiffness_hint"]
