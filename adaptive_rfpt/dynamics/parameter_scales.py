"""The physical scale of every parameter of a space (docs/method.md §18).

A link of mass ``m`` and inertia ``I_o`` about its joint frame has the radius of
gyration ``r = sqrt(tr I_o / (2 m))``; its ten parameters ``[m, m c, I_o]`` have
the scales ``[m, m r (3×), m r² (6×)]``, the size a change of that parameter has
when the link's own values change by their order. A base parameter
``Θ_i = Σ_k K_ik φ_k`` has the scale ``Σ_k |K_ik| s_k``. The composite law's
initial gain takes its shape from these (``gains.gain_shape``): a finger's
parameters, 1e-4 of a torso's, then move 1e-4 as far on the first samples.
"""

from __future__ import annotations

import numpy as np

from .parameter_spaces import AugmentedSpace, BaseSpace, FullSpace, SplitGravitySpace

#: Per link, the entry of ``[m, mcx, mcy, mcz, Ixx, Ixy, Iyy, Ixz, Iyz, Izz]`` that
#: each scale multiplies: 0 the mass, 1 ``m r``, 2 ``m r²``.
_ORDER = np.array([0, 1, 1, 1, 2, 2, 2, 2, 2, 2])


def link_scales(phi: np.ndarray) -> np.ndarray:
    """The scales of Pinocchio's stacked link parameters ``phi`` (10 L,), shape (10 L,):
    per link ``[m, m r, m r, m r, m r², ...]`` with ``r² = tr I_o / (2 m)``; 0 for a
    link without mass."""
    links = np.asarray(phi, dtype=float).reshape(-1, 10)
    m = np.abs(links[:, 0])
    trace = links[:, 4] + links[:, 6] + links[:, 9]
    r2 = np.divide(np.abs(trace), 2.0 * m, out=np.zeros_like(m), where=m > 0.0)
    powers = np.stack([m, m * np.sqrt(r2), m * r2], axis=1)
    return powers[:, _ORDER].ravel()


def parameter_scales(space) -> np.ndarray | None:
    """The physical scale of each parameter of ``space`` (dim,), from the links of its
    own model (``space.dynamics``: for a scenario, the controller's initial model);
    NaN for a joint column (armature, friction, offset: no link scale). None for a
    space without link parameters (a closed form, a linear combination such as the
    paper's)."""
    if isinstance(space, FullSpace):  # and the log-cholesky space, its subclass
        return link_scales(space.dynamics.inertial_parameters())
    if isinstance(space, SplitGravitySpace):
        s = link_scales(space.dynamics.inertial_parameters())
        return np.concatenate([s, s])
    if isinstance(space, BaseSpace):
        parent = parameter_scales(space.parent)
        return None if parent is None else base_scales(space.K, parent)
    if isinstance(space, AugmentedSpace):
        parent = parameter_scales(space.parent)
        if parent is None:
            return None
        return np.concatenate([parent, np.full(len(space.own_columns), np.nan)])
    return None


def base_scales(K: np.ndarray, scales: np.ndarray) -> np.ndarray:
    """The scales of the combinations ``K Θ`` (K (m, dim)) of parameters with the
    scales ``scales`` (dim,): ``Σ_k |K_ik| s_k``, NaN for a combination that holds a
    parameter without a scale (a joint column)."""
    free = np.isnan(scales)
    out = np.abs(K[:, ~free]) @ scales[~free]
    out[np.abs(K[:, free]).sum(axis=1) > 0.0] = np.nan
    return out


__all__ = ["base_scales", "link_scales", "parameter_scales"]
