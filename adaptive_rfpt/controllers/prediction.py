"""The composite law's torque prediction without acceleration (docs/method.md §18).

The discrete momentum form: with ``p_k = H(q_k) dq_k = Y_H(q_k, dq_k) Θ`` and
``N_k = Z(q_k, dq_k, 0)`` (Coriolis, gravity and the joint columns), the torque
of cycle ``k − 1`` of a plant whose velocity steps ``dq_k = dq_{k−1} + δt ddq_{k−1}``
is exactly

    τ_{k−1} = (p_k − p_{k−1}) / δt − D_k Θ + N_{k−1} Θ,
    D_k = (Y_H(q_k, dq_k) − Y_H(q_{k−1}, dq_k)) / δt,

(``(H_k − H_{k−1}) dq_k / δt``: the discrete ``Ḣ dq``). Both sides go through
the same first-order filter ``F[u]_k = a F[u]_{k−1} + (1 − a) u_k``,
``a = exp(−λ δt)``, the momentum's difference telescoped:
``F[(p_k − p_{k−1})/δt]_k = ((1 − a)/δt) (p_k − F[p]_{k−1})`` with ``F[p]``
started at ``p_0``. So ``τ_f = W Θ`` holds to rounding from the first
sample on, with ``W = ((1 − a)/δt)(Y_H,k − F[Y_H]_{k−1}) + F[N_{k−1} − D_k]``.
No acceleration and no difference of ``dq`` enter: only differences of ``q``.
"""

from __future__ import annotations

from ..dynamics.column_maps import ARMATURE, assemble_columns, extra_values
from ..kernels import kernel


@kernel
def _momentum_extras(extras, dq):
    """The X-block values of ``Y_H(q, dq)``: armature ``dq_j``, the other kinds 0 (they
    are not inertia)."""
    for m in range(extras.shape[0]):
        x = extras[m]
        x["value"] = dq[x["joint"]] if x["kind"] == ARMATURE else 0.0


@kernel
def _no_extras(extras):
    for m in range(extras.shape[0]):
        extras[m]["value"] = 0.0


@kernel
def prediction_sample(pred, nonzeros, extras, GT, dq, tau, a, dt, started):
    """Advance the filters by one cycle and write this cycle's filtered sample
    ``pred.W`` (n, dim), ``pred.tau_f`` (n,) for the torque of the previous cycle;
    ``tau`` the torque the plant received in this cycle (kept for the next).
    ``pred``: :data:`~.tuning.CompositeArrays`; the prediction blocks must hold
    this cycle's ``q, dq`` and the previous ``q``. ``a = exp(−λ δt)``.
    Without ``started`` (the first cycle) the filters start: ``F[Y_H] = Y_H``,
    ``W = 0``, ``τ_f = 0`` (so that ``τ_f = W Θ`` holds)."""
    WH, WN, W, E, Y_H, D = pred.WH, pred.WN, pred.W, pred.E, pred.Y_H, pred.D
    tau_f, tau_prev = pred.tau_f, pred.tau_prev
    n, dim = W.shape
    _momentum_extras(extras, dq)
    assemble_columns(nonzeros, extras, pred.MomentumT, pred.MomentumT, pred.GT_zero,
                     False, Y_H)
    if not started:
        for i in range(n):
            tau_f[i] = 0.0
            for k in range(dim):
                WH[i, k] = Y_H[i, k]
                WN[i, k] = 0.0
                W[i, k] = 0.0
    else:
        _no_extras(extras)  # armature: H_k − H_{k−1} has none
        assemble_columns(nonzeros, extras, pred.MomentumT, pred.MomentumPrevT, pred.GT_zero,
                         True, D)
        b = 1.0 - a
        c = b / dt
        for i in range(n):
            tau_f[i] = a * tau_f[i] + b * tau_prev[i]
            for k in range(dim):
                WN[i, k] = a * WN[i, k] + b * (E[i, k] - D[i, k] / dt)
                W[i, k] = c * (Y_H[i, k] - WH[i, k]) + WN[i, k]
                WH[i, k] = a * WH[i, k] + b * Y_H[i, k]
    # This cycle's N_k = Z(q_k, dq_k, 0) and τ_k for the next sample.
    zero = pred.zero
    extra_values(extras, dq, dq, zero)
    assemble_columns(nonzeros, extras, pred.VelocityT, pred.VelocityT, GT, False, E)
    for i in range(n):
        tau_prev[i] = tau[i]


__all__ = ["prediction_sample"]
