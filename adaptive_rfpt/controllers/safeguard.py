"""Physically safe tuning: keep the model's inertia matrix positive definite.

The geometric (and the Lyapunov) tuning move Θ^ wherever the data push it;
nothing stops them at estimates whose inertia matrix ``H^(q)`` is no longer
positive definite (on the paper plant: ``Θ2^ < Θ3^`` or
``Θ1^² cos² q1 > Θ4^ (Θ2^ − Θ3^)``). There the torque ``H^ a`` points the
wrong way in some direction, the RFPT's fixed-point iteration loses its
contraction and the tracking error grows to the size of the motion.

:class:`InertiaSafeguard` limits each tuning step so that

    H^(q) ⪰ μ I            (``mu``, absolute, [kg m² or kg])   and/or
    H^(q) ⪰ ρ H^_0(q)      (``relative`` ρ, unit-free; H^_0: the initial model)

at the configuration where the new estimate is used. The second form implies
``λ_min(H^(q)) ≥ ρ λ_min(H^_0(q))`` and needs no units, so it is the default
(ρ = 0.1). Both conditions are linear matrix inequalities in Θ^, because
``H^(q)`` is linear in Θ^ and is read off the parameter space's regressor:

    H^(q) e_j = Z(q, 0, e_j) Θ^ − Z(q, 0, 0) Θ^       (n + 1 regressor calls)

so the set of admissible Θ^ is convex and every search below is a search on a
segment whose admissible part is one interval. At a check, with ``Θ_c`` the
estimate after the previous check and ``Θ_new`` the candidate:

1. ``Θ_new`` admissible: keep it.
2. else, ``Θ_c`` admissible: backtrack the step ``Θ_new − Θ_c`` by halving it
   (at most ``halvings`` times; none of it if no fraction is admissible).
3. else (the configuration moved the old estimate out): project towards the
   anchor ``Θ^_0`` along the segment ``Θ_new → Θ^_0``, bisecting for the
   smallest move that is admissible (``bisections`` steps). If ``Θ^_0``
   itself is not admissible there (a user-given, non-physical start), the
   candidate is kept and the check is counted as failed.

Admissibility is tested with a Cholesky factorisation of ``H^(Θ) − μ I`` and
of ``H^(Θ − ρ Θ^_0)``. Checks run every ``every`` cycles (default 10, i.e.
1 ms at δt = 1e-4 s; the regressor calls are the cost) at the configuration
predicted for the next cycle, ``q + δt dq`` (exact for explicit Euler);
between checks the steps pass unchecked (they are δt α small).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .gains import positive_scalar


class InertiaSafeguard:
    """Limit tuning steps so that ``H^(q) ⪰ μ I`` and ``H^(q) ⪰ ρ H^_0(q)``.

    ``mu`` [kg m² / kg] absolute bound (None or 0: off), ``relative`` ρ in
    [0, 1) (None or 0: off; at least one must be on), ``every`` cycles
    between checks, ``halvings`` of a rejected step, ``bisections`` of the
    projection towards Θ^_0.
    """

    def __init__(
        self,
        *,
        mu: float | None = None,
        relative: float | None = 0.1,
        every: int = 10,
        halvings: int = 12,
        bisections: int = 20,
    ):
        self.mu = 0.0 if mu is None else positive_scalar(mu, "safeguard mu", allow_zero=True)
        self.relative = (
            0.0 if relative is None else positive_scalar(relative, "safeguard relative",
                                                         allow_zero=True)
        )
        if self.relative >= 1.0:
            raise ValueError(f"safeguard relative must be < 1, got {relative!r}")
        if self.mu == 0.0 and self.relative == 0.0:
            raise ValueError("the safeguard needs mu > 0 or relative > 0")
        if int(every) != every or every < 1:
            raise ValueError(f"safeguard every must be a whole number >= 1, got {every!r}")
        self.every = int(every)
        self.halvings = int(halvings)
        self.bisections = int(bisections)
        self.space = None
        self.anchor: np.ndarray | None = None
        self.reset_statistics()

    # -- set-up ----------------------------------------------------------------------
    def reset(self, space, theta0: np.ndarray) -> None:
        """Start a run: the space's regressor gives ``H^``; ``theta0`` is the anchor."""
        self.space = space
        self.n = space.dynamics.n
        self.anchor = np.array(theta0, dtype=float)
        self._eye = np.eye(self.n)
        self._zero = np.zeros(self.n)
        self._cycle = 0
        self._checked = self.anchor.copy()
        self.reset_statistics()

    def reset_statistics(self) -> None:
        """Clear the counters (:meth:`diagnostics`)."""
        self.checks = 0
        self.interventions = 0
        self.backtracks = 0
        self.projections = 0
        self.failures = 0
        self.min_lambda = np.inf
        self.min_bound = np.inf
        self.min_margin = np.inf
        #: (λ_min(H^), μ(q)) at every check, in order.
        self.history: list[tuple[float, float]] = []

    # -- the model's inertia matrix ----------------------------------------------------
    def inertia_basis(self, q: np.ndarray) -> np.ndarray:
        """``B`` of shape (n, n, dim) with ``H^(q) = B @ Θ^`` (column j: ``B[:, j]``)."""
        space, zero = self.space, self._zero
        z0 = space.regressor(q, zero, zero)
        return np.stack([space.regressor(q, zero, e) - z0 for e in self._eye], axis=1)

    def model_inertia(self, q: np.ndarray, theta: np.ndarray) -> np.ndarray:
        """``H^(q)`` of the estimate ``theta`` (symmetrised), shape (n, n)."""
        return _sym(self.inertia_basis(q) @ theta)

    def bound(self, q: np.ndarray) -> float:
        """``μ(q)``: the lower bound on ``λ_min(H^(q))`` the conditions imply."""
        return self._bound(self.inertia_basis(q))

    def _bound(self, B: np.ndarray) -> float:
        b = self.mu
        if self.relative > 0.0:
            lam0 = float(np.linalg.eigvalsh(_sym(B @ self.anchor))[0])
            b = max(b, self.relative * lam0)
        return b

    def _admissible(self, B: np.ndarray, theta: np.ndarray) -> bool:
        if self.mu > 0.0 and not _positive_definite(_sym(B @ theta) - self.mu * self._eye):
            return False
        if self.relative > 0.0 and not _positive_definite(
            _sym(B @ (theta - self.relative * self.anchor))
        ):
            return False
        return True

    # -- the hook ----------------------------------------------------------------------
    def limit(self, theta: np.ndarray, candidate: np.ndarray, *, q, dq, dt: float) -> np.ndarray:
        """The admissible estimate to use instead of ``candidate`` (the tuning's
        ``Θ^_{n+1}``; ``theta`` is ``Θ^_n``); ``q, dq`` this cycle's state, ``dt``
        the control period."""
        if self.anchor is None:
            raise RuntimeError("InertiaSafeguard.limit() needs reset(space, theta0) first")
        self._cycle += 1
        if self._cycle % self.every:
            return candidate
        q_next = np.asarray(q, dtype=float) + dt * np.asarray(dq, dtype=float)
        B = self.inertia_basis(q_next)
        self.checks += 1
        out = candidate
        if not self._admissible(B, candidate):
            self.interventions += 1
            out = self._repair(B, candidate)
        self._checked = np.array(out, dtype=float)
        lam = float(np.linalg.eigvalsh(_sym(B @ out))[0])
        bound = self._bound(B)
        self.history.append((lam, bound))
        self.min_lambda = min(self.min_lambda, lam)
        self.min_bound = min(self.min_bound, bound)
        self.min_margin = min(self.min_margin, lam - bound)
        return out

    def _repair(self, B: np.ndarray, candidate: np.ndarray) -> np.ndarray:
        start = self._checked
        if self._admissible(B, start):
            self.backtracks += 1
            step = candidate - start
            for _ in range(self.halvings):
                step = 0.5 * step
                if self._admissible(B, start + step):
                    return start + step
            return start.copy()
        if not self._admissible(B, self.anchor):
            self.failures += 1
            return candidate
        self.projections += 1
        lo, hi = 0.0, 1.0  # fraction of the way to the anchor: hi admissible
        direction = self.anchor - candidate
        for _ in range(self.bisections):
            mid = 0.5 * (lo + hi)
            if self._admissible(B, candidate + mid * direction):
                hi = mid
            else:
                lo = mid
        return candidate + hi * direction

    def diagnostics(self) -> dict[str, Any]:
        """Counters of the run (JSON-able)."""
        return {
            "mu": self.mu,
            "relative": self.relative,
            "every": self.every,
            "checks": self.checks,
            "interventions": self.interventions,
            "backtracks": self.backtracks,
            "projections": self.projections,
            "failures": self.failures,
            "min_lambda": _finite_or_none(self.min_lambda),
            "min_bound": _finite_or_none(self.min_bound),
            "min_margin": _finite_or_none(self.min_margin),
        }

    def to_dict(self) -> dict[str, Any]:
        """The settings (a scenario's ``safeguard`` table)."""
        return {
            "mu": self.mu,
            "relative": self.relative,
            "every": self.every,
            "halvings": self.halvings,
            "bisections": self.bisections,
        }


def _sym(H: np.ndarray) -> np.ndarray:
    return 0.5 * (H + H.T)


def _positive_definite(M: np.ndarray) -> bool:
    try:
        np.linalg.cholesky(M)
    except np.linalg.LinAlgError:
        return False
    return True


def _finite_or_none(x: float) -> float | None:
    return float(x) if np.isfinite(x) else None


__all__ = ["InertiaSafeguard"]
