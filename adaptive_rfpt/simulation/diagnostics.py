"""Physical consistency of a run's estimates, after the run (docs/method.md §16).

:func:`physical_consistency` looks at a bounded number of logged rows (at most
:data:`DIAGNOSTIC_ROWS`, evenly spaced, the last one always): the smallest
eigenvalue of the controller's model inertia ``H^(q_k) = B(q_k) Θ^_k`` at the
logged state, and for a space whose parameters are per-link inertial
parameters (full, split-gravity, log-cholesky) the smallest eigenvalue of each
link's pseudo-inertia ``J(Θ^_k)`` (a link is a physical body iff ``J ≻ 0``).
Base, linear and paper spaces have no links: their per-link consistency is a
feasibility question over the parameters they do not see (see
``benchmarks/physical_sweep.py``), not answered here.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..dynamics.physical_space import link_blocks_of, link_min_eigenvalues, singular_links

#: Most logged rows the diagnostics evaluate.
DIAGNOSTIC_ROWS = 200


def diagnostic_rows(count: int, rows: int = DIAGNOSTIC_ROWS) -> np.ndarray:
    """Indices of at most ``rows`` evenly spaced rows of ``count``, the last included."""
    if count <= 0:
        return np.zeros(0, dtype=int)
    return np.unique(np.linspace(0, count - 1, min(rows, count)).round().astype(int))


def min_eig_model_inertia_rows(space, q: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """``λ_min(sym H^(q_k))`` for rows ``q`` (rows, n) and ``theta`` (rows, dim)."""
    out = np.full(len(q), np.nan)
    for k, (qk, tk) in enumerate(zip(q, theta, strict=True)):
        if np.all(np.isfinite(qk)) and np.all(np.isfinite(tk)):
            H = space.inertia_basis(np.asarray(qk, dtype=float)) @ tk
            if np.all(np.isfinite(H)):
                out[k] = np.linalg.eigvalsh(0.5 * (H + H.T))[0]
    return out


def physical_consistency(result, space, controller=None,
                         rows: int = DIAGNOSTIC_ROWS) -> dict[str, Any]:
    """The run's physical-consistency report (JSON-able): ``rows`` evaluated,
    ``min_eig_H_hat`` (smallest over them, [kg m², kg]) and its time ``[s]``,
    ``H_hat_definite``; for spaces with links ``min_eig_J_hat`` per link (its
    smallest over the rows), ``links_consistent`` (every ``J ≻ 0`` at every row),
    ``singular_true_links`` (links whose true ``J`` is singular: reachable only in
    the limit); the controller's ``parametrization`` (kind, fixed links, starts
    moved inside the cone)."""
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
        J_eig = link_min_eigenvalues(theta, blocks.link_columns) if len(index) else \
            np.zeros((0, blocks.links))
        report["min_eig_J_hat"] = {name: (float(np.min(J_eig[:, i])) if len(index) else None)
                                   for i, name in enumerate(blocks.link_names)}
        report["links_consistent"] = bool(np.all(J_eig > 0.0)) if len(index) else None
        truth = result.metadata.get("theta_true")
        if truth is not None and len(truth) == space.dim:
            report["singular_true_links"] = singular_links(np.asarray(truth), blocks)
    parametrization = getattr(controller, "parametrization", None)
    if parametrization is not None:
        report["parametrization"] = parametrization.describe()
    return report


__all__ = ["DIAGNOSTIC_ROWS", "diagnostic_rows", "min_eig_model_inertia_rows",
           "physical_consistency"]
