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
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..controllers.model_inertia import min_eig_model_inertia
from ..dynamics.parameter_spaces import ParameterSpace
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


__all__ = ["DIAGNOSTIC_ROWS", "diagnostic_rows", "min_eig_model_inertia_rows",
           "physical_consistency"]
