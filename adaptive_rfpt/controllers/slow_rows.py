"""Which rows of the composite law's sample a slow friction joint leaves out (docs/method.md §18).

A joint with friction columns (viscous or Coulomb, docs/method.md §15) holds its
friction as ``F_v dq + F_c σ(dq)``; a real joint that sticks or reverses does not
(LuGre's presliding, §10: while the bristle sticks, ``σ0 z + σ1 dz`` with
``dz ≈ dq``). With ``friction_min_speed = v_min > 0`` the row ``j`` of the filtered
sample ``(W, τ_f)`` of such a joint is left out of the composite law's step (its
gain step, its rate and the memory's offer) while the joint's **slow share**
is above :data:`SLOW_SHARE`: the share of the filtered sample's weight that
comes from cycles where ``|dq_j| < v_min``,

    s_k = a s_{k−1} + (1 − a) [|dq_j,k−1| < v_min],   s_0 = 1,   a = exp(−λ δt),

the flag through the prediction's own filter, one cycle late like ``τ_f``, so a
sample is left out as long as its filter window (``~ln(1/SLOW_SHARE)/λ`` after a
long slow stretch) holds slow cycles. The time before the run counts as slow
(``s_0 = 1``): the friction's state at the start is unknown (a LuGre bristle that
starts unloaded on a moving joint gives a presliding spike, ``σ1 dz`` with
``dz ≈ dq``), so a friction row enters only once the joint has slid for
``ln(1/SLOW_SHARE)/λ`` (0.35 s at λ = 20/s). Rows of joints without friction columns
are always kept. :func:`slow_rows` advances the shares and marks the rows;
:func:`kept_sample` writes the sample with the left-out rows zeroed (a zero row adds
nothing to ``WᵀW``, ``Wᵀ(τ_f − W Θ^)`` or the memory's sums).
"""

from __future__ import annotations

from ..dynamics.column_maps import COULOMB, VISCOUS
from ..kernels import kernel

#: A friction joint's row is left out while its slow share is above this: 0.1 % of the
#: filtered sample's weight from slow cycles [choice, measured on ``ur5-lugre`` with
#: ``friction_min_speed = 0.1``, composite + RFPT, the memory on: 0.017 % off at 5 s
#: against 0.32 % with 1 %].
SLOW_SHARE = 0.001


@kernel
def friction_joints(extras, out):
    """``out[j] = 1`` (n,) for the joints with a viscous or Coulomb column among the
    column map's ``extras``, 0 for the others."""
    for j in range(out.shape[0]):
        out[j] = 0
    for m in range(extras.shape[0]):
        kind = extras[m]["kind"]
        if kind == VISCOUS or kind == COULOMB:
            out[extras[m]["joint"]] = 1


@kernel
def slow_rows(extras, dq, min_speed, a, started, share, last, friction, keep):
    """Advance the slow shares by one cycle and mark this cycle's rows: ``keep[j]`` 1.0
    (the row enters the law) or 0.0 (left out). ``dq`` (n,) this cycle's velocity,
    ``min_speed`` ``v_min`` [rad/s or m/s], ``a = exp(−λ δt)``; without ``started``
    (the first cycle, whose sample is zero) the shares start at 1 (the time before the
    run counts as slow). State ``share``,
    ``last`` (the previous cycle's flag) (n,) and ``friction`` (n,) int (the joints with
    friction columns, :func:`friction_joints`, found in the first cycle: the column map
    does not change). Returns the number of rows left out in this cycle."""
    if not started:
        friction_joints(extras, friction)
    out = 0
    for j in range(dq.shape[0]):
        if friction[j] == 0:
            keep[j] = 1.0
            continue
        share[j] = a * share[j] + (1.0 - a) * last[j] if started else 1.0
        last[j] = 1.0 if abs(dq[j]) < min_speed else 0.0
        keep[j] = 0.0 if share[j] > SLOW_SHARE else 1.0
        if keep[j] == 0.0:
            out += 1
    return out


@kernel
def kept_sample(W, tau_f, keep, W_kept, tau_kept):
    """``W_kept``, ``tau_kept``: the sample ``W`` (n, dim), ``tau_f`` (n,) with the rows
    ``keep[j] == 0`` zeroed. Returns the number of rows left out."""
    n, dim = W.shape
    out = 0
    for i in range(n):
        kept = keep[i] != 0.0
        if not kept:
            out += 1
        tau_kept[i] = tau_f[i] if kept else 0.0
        for k in range(dim):
            W_kept[i, k] = W[i, k] if kept else 0.0
    return out


__all__ = ["SLOW_SHARE", "friction_joints", "kept_sample", "slow_rows"]
