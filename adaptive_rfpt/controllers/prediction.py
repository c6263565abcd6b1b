"""The composite law's torque prediction without a measured acceleration (docs/method.md §18).

The torque of cycle ``k − 1`` of a plant whose velocity steps
``dq_k = dq_{k−1} + δt ddq_{k−1}`` is exactly

    τ_{k−1} = Z(q_{k−1}, dq_{k−1}, (dq_k − dq_{k−1}) / δt) Θ,

the regressor at the previous state with the velocity's forward difference as
acceleration. Written with the momentum ``p = H(q) dq`` it is the discrete
momentum form ``(p_k − p_{k−1})/δt − (H_k − H_{k−1}) dq_k/δt + N_{k−1}``: the
same numbers for any sequence of ``q, dq`` (noise included), from one regressor
call instead of three. Both sides go through the same first-order filter
``F[u]_k = a F[u]_{k−1} + (1 − a) u_k``, ``a = exp(−λ δt)``, started at 0, so
``τ_f = W Θ`` holds to rounding from the first sample on:
``W_k = F[Z_{k−1}]``, ``τ_f,k = F[τ_{k−1}]``.
"""

from __future__ import annotations

from ..dynamics.column_maps import assemble_regressor
from ..kernels import kernel


@kernel
def forward_difference(dq, dq_prev, dt, out):
    """``out = (dq − dq_prev) / dt`` (n,): the acceleration the prediction's regressor
    is taken at, written before the space fills its prediction block."""
    for i in range(dq.shape[0]):
        out[i] = (dq[i] - dq_prev[i]) / dt


@kernel
def prediction_sample(pred, nonzeros, extras, GT, q, dq, tau, a, started):
    """Advance the filters by one cycle and write this cycle's filtered sample
    ``pred.W`` (n, dim), ``pred.tau_f`` (n,) for the torque of the previous cycle,
    then keep this cycle's ``q, dq``, the torque ``tau`` the plant received and the
    torque's G-block ``GT`` (g_width, n; at this ``q``) for the next sample.
    ``pred``: :data:`~.tuning.CompositeArrays`; its block ``PreviousT`` must hold
    the R-block of ``Z(q_prev, dq_prev, ddq_prev)`` (:func:`forward_difference`).
    ``a = exp(−λ δt)``. Without ``started`` (the first cycle) the filters start at
    ``W = 0``, ``τ_f = 0`` (so that ``τ_f = W Θ`` holds)."""
    W, Z, tau_f, tau_prev, GT_prev = pred.W, pred.Z, pred.tau_f, pred.tau_prev, pred.GT_prev
    n, dim = W.shape
    if started:
        assemble_regressor(nonzeros, extras, pred.PreviousT, GT_prev, pred.dq_prev,
                           pred.ddq_prev, Z)
        b = 1.0 - a
        for i in range(n):
            tau_f[i] = a * tau_f[i] + b * tau_prev[i]
            for k in range(dim):
                W[i, k] = a * W[i, k] + b * Z[i, k]
    else:
        for i in range(n):
            tau_f[i] = 0.0
            for k in range(dim):
                W[i, k] = 0.0
    for i in range(n):
        pred.q_prev[i] = q[i]
        pred.dq_prev[i] = dq[i]
        tau_prev[i] = tau[i]
    for r in range(GT.shape[0]):
        for i in range(n):
            GT_prev[r, i] = GT[r, i]


__all__ = ["forward_difference", "prediction_sample"]
