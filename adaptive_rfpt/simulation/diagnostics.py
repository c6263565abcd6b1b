"""Physical consistency of a run's estimates, after the run (docs/method.md §16).

:func:`physical_consistency` looks at a bounded number of logged rows (at most
:data:`DIAGNOSTIC_ROWS`, evenly spaced, the last one always): the smallest
eigenvalue of the controller's model inertia ``H^(q_k) = B(q_k) Θ^_k`` at the
logged state, and for a space whose parameters are per-link inertial
parameters (full, split-gravity, log-cholesky, with or without joint columns)
the smallest eigenvalue of each link's pseudo-inertia ``J(Θ^_k)`` (a link is a
physical body iff ``J ≻ 0``; on the boundary, ``J`` singular, in the limit).
The log-cholesky space's coordinates keep every link with a mass at
``J ≻ 0`` (its massless links are fixed); in the other spaces every link's
estimate moves, massless ones included, and each must stay positive
semi-definite (``λ_min ≥ −SINGULAR_TOLERANCE · λ_max``; a singular start or
true value is reported apart, not as inconsistent).
Base, linear and paper spaces have no links: their per-link consistency is a
feasibility question over the parameters they do not see (see
``benchmarks/physical_sweep.py``), not answered here.

:func:`torque_prediction_error` measures what the estimate predicts: the
relative error of ``Z(q, dq, ddq) Θ^_k`` against ``Z Θ`` (the plant's
parameters in the space) on :data:`PREDICTION_STATES` seeded random states, at
a few dozen logged rows.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..controllers.model_inertia import min_eig_model_inertia
from ..dynamics.parameter_spaces import ParameterSpace, random_states
from ..dynamics.physical_space import (
    SINGULAR_TOLERANCE,
    has_physical_blocks,
    link_blocks_of,
    link_largest_eigenvalues,
    link_min_eigenvalues,
    singular_links,
)
from .result import SimulationResult

#: Most logged rows the diagnostics evaluate.
DIAGNOSTIC_ROWS = 200


def diagnostic_rows(count: int, rows: int = DIAGNOSTIC_ROWS) -> np.ndarray:
    """Indices of at most ``rows`` evenly spaced rows of ``count``, the last included."""
    if count <= 0:
        return np.zeros(0, dtype=int)
    return np.unique(np.linspace(0, count - 1, min(rows, count)).round().astype(int))


def min_eig_model_inertia_rows(space, q: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """``λ_min(sym H^(q_k))`` for rows ``q`` (rows, n) and ``theta`` (rows, dim)
    (:func:`~adaptive_rfpt.controllers.model_inertia.min_eig_model_inertia`)."""
    return np.array([min_eig_model_inertia(space, qk, tk)
                     for qk, tk in zip(q, theta, strict=True)], dtype=float)


def physical_consistency(result: SimulationResult, space: ParameterSpace, controller: object = None,
                         rows: int = DIAGNOSTIC_ROWS) -> dict[str, Any]:
    """The run's physical-consistency report (JSON-able): ``rows`` evaluated,
    ``min_eig_H_hat`` (smallest over them, [kg m², kg]) and its time ``[s]``,
    ``H_hat_definite``; for spaces with links ``min_eig_J_hat`` per checked link
    (its smallest over the rows; log-cholesky: the links with a mass, other
    spaces: every link), ``links_consistent`` (log-cholesky: every ``J ≻ 0``;
    other spaces: every ``J ⪰ 0`` to ``SINGULAR_TOLERANCE · λ_max``; at every
    row), ``singular_start_links`` and ``singular_true_links`` (links whose
    start or true ``J`` is singular: a flat body, a massless link); the
    controller's ``parametrization`` (kind, fixed links, starts moved inside
    the cone)."""
    index = diagnostic_rows(len(result.t), rows)
    q, theta = result.q[index], result.theta_hat[index]
    report: dict[str, Any] = {"rows": int(len(index))}
    eig = min_eig_model_inertia_rows(space, q, theta)
    if len(index) and np.any(np.isfinite(eig)):
        worst = int(np.nanargmin(eig))
        report["min_eig_H_hat"] = float(eig[worst])
        report["min_eig_H_hat_time"] = float(result.t[index[worst]])
        report["H_hat_definite"] = bool(np.all(eig > 0.0))
    else:
        report.update(min_eig_H_hat=None, min_eig_H_hat_time=None, H_hat_definite=None)
    blocks = link_blocks_of(space)
    if blocks is None:
        report["links_consistent"] = None
    else:
        physical = has_physical_blocks(space)
        checked = blocks if physical else blocks.every_link()
        columns = checked.link_columns
        J_eig = link_min_eigenvalues(theta, columns) if len(index) else \
            np.zeros((0, checked.links))
        report["min_eig_J_hat"] = {name: (float(np.min(J_eig[:, i])) if len(index) else None)
                                   for i, name in enumerate(checked.link_names)}
        if not len(index):
            report["links_consistent"] = None
        elif physical:
            report["links_consistent"] = bool(np.all(J_eig > 0.0))
        else:
            scale = np.maximum(np.abs(link_largest_eigenvalues(theta, columns)),
                               np.finfo(float).tiny)
            report["links_consistent"] = bool(np.all(J_eig >= -SINGULAR_TOLERANCE * scale))
        if len(index):
            report["singular_start_links"] = singular_links(theta[0], checked)
        truth = result.metadata.get("theta_true")
        if truth is not None and len(truth) == space.dim:
            report["singular_true_links"] = singular_links(np.asarray(truth), checked)
    parametrization = getattr(controller, "parametrization", None)
    if parametrization is not None:
        report["parametrization"] = parametrization.describe()
    return report


#: Seeded random states (q uniform in the limits, dq and ddq standard normal [rad/s,
#: rad/s²]) and evenly spaced logged rows of :func:`torque_prediction_error`.
PREDICTION_STATES = 200
PREDICTION_SEED = 0
PREDICTION_ROWS = 41


def truth_at_rows(result: SimulationResult, index: np.ndarray) -> np.ndarray | None:
    """The plant's parameters at the logged rows ``index`` (len(index), dim): the
    result's ``theta_true``, after each plant event that event's; None when unknown."""
    true = result.theta_true
    if true is None or true.size != result.theta_hat.shape[1]:
        return None
    truth = np.tile(true, (len(index), 1))
    t = result.t[index]
    for event in result.metadata.get("events", []):
        after = event.get("theta_true")
        if after is None:
            return None
        truth[t >= float(event["applied_at"]) - 1e-12] = after
    return truth


def prediction_regressor(space: ParameterSpace, states: int = PREDICTION_STATES,
                         seed: int = PREDICTION_SEED) -> np.ndarray:
    """The regressors ``Z(q, dq, ddq)`` of ``states`` seeded random states, stacked:
    shape (states · n, dim)."""
    return np.vstack([space.regressor(q, dq, ddq)
                      for q, dq, ddq in random_states(space.dynamics, states, seed=seed)])


def torque_prediction_error(result: SimulationResult, space: ParameterSpace, *,
                            times=None, rows: int = PREDICTION_ROWS,
                            states: int = PREDICTION_STATES, seed: int = PREDICTION_SEED,
                            regressor: np.ndarray | None = None) -> dict[str, Any] | None:
    """``‖W (Θ^_k − Θ_k)‖ / ‖W Θ_k‖`` at logged rows ``k`` (JSON-able): ``W`` the
    stacked regressor of ``states`` seeded random states
    (:func:`prediction_regressor`, or ``regressor`` given), ``Θ_k`` the plant's
    parameters in the space (:func:`truth_at_rows`). The rows: the logged rows
    nearest ``times`` [s] when given, else ``rows`` evenly spaced ones (the last
    included). Returns ``{"t": [...], "error": [...], "states", "seed"}``, or None
    when the result does not know the true parameters."""
    if times is None:
        index = diagnostic_rows(len(result.t), rows)
    else:
        times = np.atleast_1d(np.asarray(times, dtype=float))
        index = np.abs(result.t[None, :] - times[:, None]).argmin(axis=1) if len(result.t) \
            else np.zeros(0, dtype=int)
    truth = truth_at_rows(result, index)
    if truth is None:
        return None
    W = prediction_regressor(space, states, seed) if regressor is None else regressor
    true_torque = truth @ W.T
    wrong = (result.theta_hat[index] - truth) @ W.T
    scale = np.linalg.norm(true_torque, axis=1)
    error = np.where(scale > 0.0, np.linalg.norm(wrong, axis=1) / np.where(scale > 0.0, scale,
                                                                           1.0), np.nan)
    return {"t": result.t[index].tolist(),
            "error": [None if not np.isfinite(x) else float(x) for x in error],
            "states": int(states), "seed": int(seed)}


__all__ = ["DIAGNOSTIC_ROWS", "PREDICTION_ROWS", "PREDICTION_SEED", "PREDICTION_STATES",
           "diagnostic_rows", "min_eig_model_inertia_rows", "physical_consistency",
           "prediction_regressor", "torque_prediction_error", "truth_at_rows"]
