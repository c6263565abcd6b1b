"""The URDF's joint damping and friction as the plant's viscous and Coulomb friction.

A URDF's ``<dynamics damping="b" friction="Fc">`` becomes, at that joint, the
plant friction ``F = b v + Fc tanh(v / v_eps)``
(:class:`~adaptive_rfpt.disturbances.ViscousCoulombFriction`), as MuJoCo's
URDF importer turns them into joint damping and friction loss
(docs/method.md §10). The smoothing speed ``v_eps`` is the default
:data:`COULOMB_V_EPS` unless the Coulomb term's slope ``Fc / v_eps`` would
make an explicit step stiff: with ``m_j = (H⁻¹)_jj`` at the neutral
configuration, ``v_eps`` grows until ``(Fc / v_eps) m_j δt <=``
:data:`COULOMB_STIFFNESS` (an explicit Euler step of ``dv = −k m v δt`` is
stable for ``k m δt < 2``). The damping itself is the URDF's; where
``b m_j δt >=`` :data:`DAMPING_STIFFNESS` the step cannot resolve it and a
:class:`StiffDampingWarning` says to lower ``dt``.
"""

from __future__ import annotations

import warnings

import numpy as np

from ..disturbances import ViscousCoulombFriction

#: Smoothing speed of the Coulomb term [rad/s or m/s] where it is not stiff.
COULOMB_V_EPS = 1e-3
#: Largest ``(Fc / v_eps) (H⁻¹)_jj δt`` of the smoothed Coulomb term at a joint.
COULOMB_STIFFNESS = 0.25
#: ``b (H⁻¹)_jj δt`` from which the URDF's damping is too stiff for the step.
DAMPING_STIFFNESS = 1.5


class StiffDampingWarning(UserWarning):
    """A URDF's joint damping is too stiff for the run's step on a light joint."""


def urdf_joint_friction(robot, dt: float, dynamics=None) -> list[ViscousCoulombFriction]:
    """One :class:`~adaptive_rfpt.disturbances.ViscousCoulombFriction` per joint whose
    URDF has damping or friction (model order; empty when none has).

    ``robot``: a :class:`~adaptive_rfpt.robots.Robot`; ``dt`` [s] the run's
    step; ``dynamics`` (with ``inertia(q)``) the plant's, for ``v_eps``
    (default: :class:`~adaptive_rfpt.dynamics.RigidBodyDynamics` of ``robot``).
    """
    damping = np.asarray(robot.joint_damping, dtype=float)
    friction = np.asarray(robot.joint_friction, dtype=float)
    active = [j for j in range(robot.n) if damping[j] > 0.0 or friction[j] > 0.0]
    if not active:
        return []
    for name, values in (("damping", damping), ("friction", friction)):
        bad = [robot.joint_names[j] for j in active if not np.isfinite(values[j])]
        if bad:
            raise ValueError(f"the URDF's <dynamics {name}> of {', '.join(bad)} is not finite")
    if dynamics is None:
        from ..dynamics import RigidBodyDynamics

        dynamics = RigidBodyDynamics(robot)
    mobility = np.diag(np.linalg.inv(np.asarray(dynamics.inertia(robot.neutral()))))
    models, stiff = [], []
    for j in active:
        b, fc = max(float(damping[j]), 0.0), max(float(friction[j]), 0.0)
        v_eps = max(COULOMB_V_EPS, fc * mobility[j] * dt / COULOMB_STIFFNESS)
        models.append(ViscousCoulombFriction([j], viscous=b, coulomb=fc, v_eps=v_eps))
        if b * mobility[j] * dt >= DAMPING_STIFFNESS:
            stiff.append(f"{robot.joint_names[j]} ({b:g} N m s/rad, "
                         f"b (H^-1)_jj dt = {b * mobility[j] * dt:.3g})")
    if stiff:
        warnings.warn(
            f"the URDF's joint damping is too stiff for dt = {dt:g} s at the light joints "
            f"{', '.join(stiff)}: an explicit step needs b (H^-1)_jj dt < 2 and resolves the "
            f"motion only well below; lower dt (by {DAMPING_STIFFNESS:g} / that number at "
            "least)", StiffDampingWarning, stacklevel=3)
    return models

__all__ = ["COULOMB_STIFFNESS", "COULOMB_V_EPS", "DAMPING_STIFFNESS", "StiffDampingWarning",
           "urdf_joint_friction"]
