"""Physically safe tuning: keep the model's inertia matrix positive definite (docs/method.md §9).

The geometric (and the Lyapunov) tuning move Θ^ wherever the data push it;
nothing stops them at estimates whose inertia matrix ``H^(q)`` is no longer
positive definite (on the paper plant: ``Θ2^ < Θ3^`` or
``Θ1^² cos² q1 > Θ4^ (Θ2^ − Θ3^)``). There the torque ``H^ a`` points the
wrong way in some direction, the RFPT's fixed-point iteration loses its
contraction and the tracking error grows to the size of the motion.

:class:`InertiaSafeguard` limits each tuning step so that

    H^(q) ⪰ μ I            (``mu``, absolute, [kg m² or kg])   and/or
    H^(q) ⪰ ρ H^_0(q)      (``relative`` ρ, unit-free; H^_0: the initial model)
    H^(q) ⪯ κ H^_0(q)      (``upper`` κ > 1, unit-free; 0: off)

at the configuration where the new estimate is used. The upper bound keeps
the RFPT's ``H⁻¹ H^`` below κ times its start (the iteration contracts only
for eigenvalues below ``2 / (B_c A_c |K_c|)`` = 20, docs/method.md §7): a
tuning step that is small for the heavy links can multiply the inertia of a
light wrist (docs/method.md §9). The second form implies
``λ_min(H^(q)) ≥ ρ λ_min(H^_0(q))`` and needs no units, so it is the default
(ρ = 0.1). Both conditions are linear matrix inequalities in Θ^, because
``H^(q) = B(q) @ Θ^`` with the parameter space's inertia basis ``B``
(``inertia_basis_into``), so the set of admissible Θ^ is convex and every
search below is a search on a segment whose admissible part is one interval.
At a check, with ``Θ_c`` the estimate after the previous check and ``Θ_new``
the candidate (the law :func:`safeguard_limit`):

1. ``Θ_new`` admissible: keep it.
2. else, ``Θ_c`` admissible: backtrack the step ``Θ_new − Θ_c`` by halving it
   (at most ``halvings`` times; none of it if no fraction is admissible).
3. else (the configuration moved the old estimate out): project towards the
   anchor ``Θ^_0`` along the segment ``Θ_new → Θ^_0``, bisecting for the
   smallest move that is admissible (``bisections`` steps). If ``Θ^_0``
   itself is not admissible there (a user-given, non-physical start), the
   candidate is kept and the check is counted as failed.

Admissibility is tested with a Cholesky factorisation of ``H^(Θ) − μ I`` and
of ``H^(Θ) − ρ H^_0`` (:mod:`adaptive_rfpt.dynamics.symmetric_matrices`). Checks run every ``every``
cycles (default 10, i.e. 1 ms at δt = 1e-4 s; the basis's ``n`` regressor
calls are the cost) at the configuration predicted for the next cycle,
``q + δt dq`` (exact for explicit Euler); between checks the steps pass
unchecked (they are δt α small).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..declarations import Component, Setting, StateField
from ..dynamics.inertia_basis import InertiaBasis
from ..dynamics.symmetric_matrices import cholesky, smallest_eigenvalue
from ..kernels import as_array, kernel, named_struct, record, struct_values
from .gains import GainError
from .model_inertia import model_inertia

#: The safeguard's declaration: its settings and its state (docs/settings.md).
DECLARATION = Component(
    "safeguard",
    doc="The inertia safeguard: it limits tuning steps so that H^(q) ⪰ μ I and/or "
        "H^(q) ⪰ ρ H^_0(q) (at least one of mu, relative on).",
    section="§9",
    error=GainError,
    settings=(
        Setting("mu", np.float64, None, "the absolute bound μ on λ_min(H^) (none or 0: off)",
                unit="kg m^2 or kg", low=0.0, off=0.0),
        Setting("relative", np.float64, 0.1, "the relative bound ρ: H^ ⪰ ρ H^_0 (none or 0: off)",
                low=0.0, high=1.0, strict_high=True, off=0.0),
        Setting("upper", np.float64, 10.0, "the upper bound κ: H^ ⪯ κ H^_0, which keeps the "
                "RFPT in its region on a light wrist (none or 0: off; else > 1) [choice]",
                low=0.0, off=0.0),
        Setting("every", np.int64, 10, "cycles between checks", unit="cycles", low=1,
                high=10**6),
        Setting("halvings", np.int64, 12, "halvings of a rejected step", low=0, high=10**6),
        Setting("bisections", np.int64, 20, "bisections of the projection towards Θ^_0",
                low=0, high=10**6),
    ),
    state=(
        StateField("cycle", np.int64, "tuning steps seen"),
        StateField("checks", np.int64, "checks made"),
        StateField("interventions", np.int64, "checks that changed the step"),
        StateField("backtracks", np.int64, "interventions that halved the step"),
        StateField("projections", np.int64, "interventions that projected towards Θ^_0"),
        StateField("failures", np.int64, "checks where not even Θ^_0 was admissible"),
        StateField("min_lambda", np.float64, "the smallest λ_min(H^) checked", reset=math.inf),
        StateField("min_bound", np.float64, "the smallest bound μ(q) checked", reset=math.inf),
        StateField("min_margin", np.float64, "the smallest margin λ_min − μ(q)",
                   reset=math.inf),
    ),
)
#: The default upper bound κ of ``H^ ⪯ κ H^_0`` (docs/method.md §9 [choice]): with the
#: arms' 1.5× model it keeps ``H⁻¹ H^`` below 15, inside the RFPT's region (< 20).
UPPER = DECLARATION.default("upper")
#: Settings (``mu``, ``relative``, ``upper``, ``every``, ``halvings``, ``bisections``) and
#: state (``cycle``: tuning steps seen, the counters and minima of
#: :meth:`InertiaSafeguard.diagnostics`) of a safeguard: one record, the fields of
#: :data:`DECLARATION`'s settings and then of its state.
SAFEGUARD = np.dtype(DECLARATION.settings_dtype.descr + DECLARATION.state_dtype.descr)
#: Per parameter: the ``anchor`` Θ^_0, the estimate ``checked`` at the last check,
#: and the repair's work vectors.
SAFEGUARD_PARAMETER = np.dtype([(k, np.float64) for k in (
    "anchor", "checked", "candidate", "step", "trial")])
#: Per entry of the inertia matrix: ``H0`` = H^_0(q) of the anchor, ``H`` of the
#: estimate tested, and work: ``D`` (H − ρ H0) and a Cholesky factor ``L``.
SAFEGUARD_MATRIX = np.dtype([("H0", np.float64), ("H", np.float64), ("D", np.float64),
                             ("L", np.float64)])


@kernel
def _copy(src, dst):
    for k in range(src.shape[0]):
        dst[k] = src[k]


@kernel
def _positive_difference(a, A, b, B, D, L):
    """Whether ``D = a A − b B`` (n, n) is positive definite (``L`` its Cholesky work);
    ``a = 1`` or ``b = 1`` gives the plain difference bit for bit (``1 · x == x``)."""
    n = A.shape[0]
    for i in range(n):
        for j in range(n):
            D[i, j] = a * A[i, j] - b * B[i, j]
    return cholesky(D, 0.0, L)


@kernel
def admissible(rec, B, theta, H0, H, D, L):
    """Whether ``H^(Θ) ⪰ μ I``, ``H^(Θ) ⪰ ρ H^_0`` and ``H^(Θ) ⪯ κ H^_0`` hold strictly
    (the enabled ones); ``H`` holds ``H^(Θ) = sym(B @ Θ)`` afterwards, ``H0`` is ``H^_0``."""
    s = rec[0]
    model_inertia(B, theta, H)
    if s["mu"] > 0.0 and not cholesky(H, s["mu"], L):
        return False
    rho = s["relative"]
    if rho > 0.0 and not _positive_difference(1.0, H, rho, H0, D, L):  # H^ − ρ H^_0 ≻ 0
        return False
    kappa = s["upper"]
    if kappa > 0.0 and not _positive_difference(kappa, H0, 1.0, H, D, L):  # κ H^_0 − H^ ≻ 0
        return False
    return True


@kernel
def inertia_bound(rec, H0, L):
    """``μ(q)``: the lower bound on ``λ_min(H^(q))`` that the conditions imply
    (``H0`` = H^_0(q))."""
    s = rec[0]
    b = s["mu"]
    if s["relative"] > 0.0:
        b = max(b, s["relative"] * smallest_eigenvalue(H0, L))
    return b


@kernel
def _repair(rec, B, anchor, start, candidate, out, H0, H, D, L, step, trial):
    """Steps 2 and 3 of the module docstring: the admissible estimate into ``out``."""
    s = rec[0]
    p = candidate.shape[0]
    if admissible(rec, B, start, H0, H, D, L):
        s["backtracks"] += 1
        for k in range(p):
            step[k] = candidate[k] - start[k]
        for _ in range(s["halvings"]):
            for k in range(p):
                step[k] = 0.5 * step[k]
                trial[k] = start[k] + step[k]
            if admissible(rec, B, trial, H0, H, D, L):
                _copy(trial, out)
                return
        _copy(start, out)
        return
    if not admissible(rec, B, anchor, H0, H, D, L):
        s["failures"] += 1
        _copy(candidate, out)
        return
    s["projections"] += 1
    lo, hi = 0.0, 1.0  # fraction of the way to the anchor: hi admissible
    for k in range(p):
        step[k] = anchor[k] - candidate[k]
    for _ in range(s["bisections"]):
        mid = 0.5 * (lo + hi)
        for k in range(p):
            trial[k] = candidate[k] + mid * step[k]
        if admissible(rec, B, trial, H0, H, D, L):
            hi = mid
        else:
            lo = mid
    for k in range(p):
        out[k] = candidate[k] + hi * step[k]


#: The safeguard's arrays its law takes, by name: ``q_next`` (n,), ``parameters``
#: (dim,) :data:`SAFEGUARD_PARAMETER`, the inertia ``basis`` at ``q_next`` (the
#: :data:`~adaptive_rfpt.dynamics.inertia_basis.InertiaBasisArrays` of the space's
#: :class:`~adaptive_rfpt.dynamics.inertia_basis.InertiaBasis`), ``matrices`` (n, n)
#: :data:`SAFEGUARD_MATRIX`.
SafeguardArrays = named_struct("SafeguardArrays", ("q_next", "parameters", "basis",
                                                   "matrices"), __name__)


@kernel
def _new_arrays(*values):
    return SafeguardArrays(*values)


@kernel
def safeguard_limit(rec, guard, theta_next):
    """Replace the tuning's candidate ``theta_next`` (dim,) by the admissible estimate.

    ``rec`` (:data:`SAFEGUARD`), ``guard`` the safeguard's :data:`SafeguardArrays`
    with ``basis`` the inertia basis at ``q_next``
    (:attr:`InertiaSafeguard.kernel_data`).
    """
    parameters, B, matrices = guard.parameters, guard.basis, guard.matrices
    anchor, checked, candidate = parameters["anchor"], parameters["checked"], \
        parameters["candidate"]
    step, trial = parameters["step"], parameters["trial"]
    H0, H, D, L = matrices["H0"], matrices["H"], matrices["D"], matrices["L"]
    s = rec[0]
    s["checks"] += 1
    model_inertia(B, anchor, H0)
    _copy(theta_next, candidate)
    if not admissible(rec, B, candidate, H0, H, D, L):
        s["interventions"] += 1
        _repair(rec, B, anchor, checked, candidate, theta_next, H0, H, D, L, step, trial)
        model_inertia(B, theta_next, H)
    _copy(theta_next, checked)
    lam = smallest_eigenvalue(H, L)
    bound = inertia_bound(rec, H0, L)
    s["min_lambda"] = min(s["min_lambda"], lam)
    s["min_bound"] = min(s["min_bound"], bound)
    s["min_margin"] = min(s["min_margin"], lam - bound)


class InertiaSafeguard:
    """Limit tuning steps so that ``H^(q) ⪰ μ I``, ``H^(q) ⪰ ρ H^_0(q)`` and
    ``H^(q) ⪯ κ H^_0(q)``.

    ``mu`` [kg m² / kg] absolute bound (None or 0: off), ``relative`` ρ in
    [0, 1) (None or 0: off; at least one of the two must be on), ``upper`` κ > 1
    (default :data:`UPPER`; None or 0: off), ``every`` cycles
    between checks, ``halvings`` of a rejected step, ``bisections`` of the
    projection towards Θ^_0.

    State: ``record`` (:data:`SAFEGUARD`; a controller keeps it in a field of
    its own record, so it may be a view) and, after :meth:`reset`,
    ``parameters`` (dim,) :data:`SAFEGUARD_PARAMETER` (``anchor`` Θ^_0,
    ``checked``: the estimate after the last check), ``q_next`` and ``basis``
    (where the next check looks) and ``matrices`` (n, n) :data:`SAFEGUARD_MATRIX`.
    """

    def __init__(
        self,
        *,
        mu: float | None = DECLARATION.default("mu"),
        relative: float | None = DECLARATION.default("relative"),
        upper: float | None = DECLARATION.default("upper"),
        every: int = DECLARATION.default("every"),
        halvings: int = DECLARATION.default("halvings"),
        bisections: int = DECLARATION.default("bisections"),
    ):
        settings = DECLARATION.settings_record({"mu": mu, "relative": relative, "upper": upper,
                                                "every": every,
                                                "halvings": halvings,
                                                "bisections": bisections})
        if settings[0]["mu"] == 0.0 and settings[0]["relative"] == 0.0:
            raise GainError("the safeguard needs mu > 0 or relative > 0")
        if 0.0 < settings[0]["upper"] <= 1.0:
            raise GainError(f"safeguard upper must be > 1 (0 or none: off), got {upper!r}")
        self.record = record(SAFEGUARD)
        s = self.record[0]
        for key in DECLARATION.keys:
            s[key] = settings[0][key]
        self.space = None
        self.anchor: np.ndarray | None = None
        self._allocate(0, 0)
        self.reset_statistics()

    mu = property(lambda self: float(self.record[0]["mu"]))
    relative = property(lambda self: float(self.record[0]["relative"]))
    upper = property(lambda self: float(self.record[0]["upper"]))
    every = property(lambda self: int(self.record[0]["every"]))
    halvings = property(lambda self: int(self.record[0]["halvings"]))
    bisections = property(lambda self: int(self.record[0]["bisections"]))
    checks = property(lambda self: int(self.record[0]["checks"]))
    interventions = property(lambda self: int(self.record[0]["interventions"]))
    backtracks = property(lambda self: int(self.record[0]["backtracks"]))
    projections = property(lambda self: int(self.record[0]["projections"]))
    failures = property(lambda self: int(self.record[0]["failures"]))
    min_lambda = property(lambda self: float(self.record[0]["min_lambda"]))
    min_bound = property(lambda self: float(self.record[0]["min_bound"]))
    min_margin = property(lambda self: float(self.record[0]["min_margin"]))

    # -- set-up ----------------------------------------------------------------------
    def _allocate(self, n: int, dim: int) -> None:
        self.q_next = np.zeros(n)
        self.parameters = np.zeros(dim, dtype=SAFEGUARD_PARAMETER)
        self.checked = self.parameters["checked"]
        self.basis = InertiaBasis([[]] * dim, n) if self.space is None else \
            self.space.new_inertia_basis()
        self.matrices = np.zeros((n, n), dtype=SAFEGUARD_MATRIX)

    def reset(self, space, theta0: np.ndarray) -> None:
        """Start a run: the space's inertia basis gives ``H^``; ``theta0`` is the anchor."""
        self.space = space
        self.n = space.dynamics.n
        theta0 = np.array(theta0, dtype=float)
        self._allocate(self.n, theta0.size)
        self.parameters["anchor"] = theta0
        self.anchor = self.parameters["anchor"]
        self.checked[:] = theta0
        self.record[0]["cycle"] = 0
        self.reset_statistics()

    def reset_statistics(self) -> None:
        """Clear the counters (:meth:`diagnostics`)."""
        s = self.record[0]
        for key in ("checks", "interventions", "backtracks", "projections", "failures"):
            s[key] = 0
        s["min_lambda"] = s["min_bound"] = s["min_margin"] = math.inf

    @property
    def kernel_data(self) -> SafeguardArrays:
        """A :data:`SafeguardArrays` of the current arrays: the ``guard`` of
        :func:`safeguard_limit` (``basis`` filled at ``q_next``, where the tuning step
        says the next check looks)."""
        return _new_arrays(*struct_values(SafeguardArrays, {
            "q_next": self.q_next, "parameters": self.parameters,
            "basis": self.basis.kernel_data, "matrices": self.matrices}))

    # -- the model's inertia matrix ----------------------------------------------------
    def inertia_basis(self, q: np.ndarray) -> np.ndarray:
        """``B`` of shape (n, n, dim) with ``H^(q) = B @ Θ^`` (the space's inertia basis)."""
        return self.space.inertia_basis(as_array(q))

    def _basis_at(self, q: np.ndarray):
        return self.space.inertia_basis_at(as_array(q)).kernel_data

    def model_inertia(self, q: np.ndarray, theta: np.ndarray) -> np.ndarray:
        """``H^(q)`` of the estimate ``theta`` (symmetrised), shape (n, n)."""
        H = np.empty((self.n, self.n))
        model_inertia(self._basis_at(q), as_array(theta), H)
        return H

    def bound(self, q: np.ndarray) -> float:
        """``μ(q)``: the lower bound on ``λ_min(H^(q))`` the conditions imply."""
        H0, L = self.matrices["H0"], self.matrices["L"]
        model_inertia(self._basis_at(q), self.anchor, H0)
        return float(inertia_bound(self.record, H0, L))

    # -- the hook ----------------------------------------------------------------------
    def limit(self, theta: np.ndarray, candidate: np.ndarray, *, q, dq, dt: float) -> np.ndarray:
        """The admissible estimate to use instead of ``candidate`` (the tuning's
        ``Θ^_{n+1}``; ``theta`` is ``Θ^_n``); ``q, dq`` this cycle's state, ``dt``
        the control period. Not a check cycle: ``candidate`` itself."""
        if self.anchor is None:
            raise RuntimeError("InertiaSafeguard.limit() needs reset(space, theta0) first")
        s = self.record[0]
        s["cycle"] += 1
        if s["cycle"] % s["every"]:
            return candidate
        self.q_next[:] = as_array(q) + dt * as_array(dq)
        self.space.inertia_basis_into(self.q_next, self.basis)
        out = np.array(candidate, dtype=float)
        safeguard_limit(self.record, self.kernel_data, out)
        return out

    def diagnostics(self) -> dict[str, Any]:
        """Counters of the run (JSON-able)."""
        return {
            "mu": self.mu,
            "relative": self.relative,
            "upper": self.upper,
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
            "upper": self.upper,
            "every": self.every,
            "halvings": self.halvings,
            "bisections": self.bisections,
        }


def _finite_or_none(x: float) -> float | None:
    return float(x) if np.isfinite(x) else None


__all__ = ["SAFEGUARD", "UPPER", "InertiaSafeguard", "admissible", "inertia_bound",
           "safeguard_limit"]
