"""The coordinates in which a tuning law moves the estimate (docs/method.md §16).

Every controller's estimate is ``Θ^`` in its parameter space: the torque,
the log and the parameter error use it. A tuning law computes a rate in the
coordinates of a :class:`Parametrization`, and :func:`parametrized_step`
turns it into ``Θ^_{n+1}``:

- ``IDENTITY`` (every space but log-cholesky): the law works on ``Θ`` itself,
  ``Θ^_{n+1} = Θ^_n + δt · rate``.
- ``LOG_CHOLESKY`` (the log-cholesky space with the Gram-Schmidt, the
  Lyapunov or the composite law): each link with a mass is ``φ = π(η)``; the
  law gets the rows ``Z ∂π/∂η`` (or ``Y ∂π/∂η``, :func:`parametrized_regressor`;
  the residual ``b = Q − Z Θ^`` stays in ``Θ``; the composite law runs over the
  base parameters and its rate is that of ``η`` towards its estimate,
  docs/method.md §18), steps ``η_{n+1} = η_n + δt · rate``, and
  ``Θ^_{n+1} = π(η_{n+1})``. Any ``η`` is a physical body.
- ``NATURAL`` (the natural law): the rate is the gradient ``g = Yᵀ S``; each
  link's pseudo-inertia moves by :func:`natural_step`, which keeps it
  positive definite (``Ĵ_{n+1} ⪰ ½ Ĵ_n``).

In both physical kinds the links without mass keep their parameters, and
columns outside every link ("free": armature, friction) step as
``Θ_k + δt · rate_k`` (LOG_CHOLESKY) or ``Θ_k + δt g_k / Γ_k`` (NATURAL: the
ordinary Lyapunov law).
"""

from __future__ import annotations

import numpy as np

from ..dynamics.log_cholesky import (
    log_cholesky_coordinates,
    log_cholesky_factor,
    log_cholesky_parameters,
    log_cholesky_parameters_into,
    log_cholesky_pullback,
)
from ..dynamics.physical_space import PhysicalBlocks
from ..dynamics.pseudo_inertia import (
    is_singular,
    parameters_of_pseudo_inertia_of_link,
    pseudo_inertia_adjoint,
    pseudo_inertia_of_link,
)
from ..dynamics.symmetric_matrices import matrix_product
from ..errors import InputError
from ..kernels import kernel, named_struct, record, struct_values

#: Kinds of the :data:`PARAMETRIZATION` record.
IDENTITY, LOG_CHOLESKY, NATURAL_STEP = range(3)
KINDS = ("identity", "log-cholesky", "natural")
#: Parameters per link.
LINK = 10
#: A start whose link has a singular pseudo-inertia (a flat disc, a point mass) is
#: moved inside the cone by ``Σ += BOUNDARY_MARGIN · tr(Σ)/3 · 1`` [kg m²]
#: (a point mass, ``tr(Σ) = 0``: ``BOUNDARY_MARGIN · m · 1 m²``).
BOUNDARY_MARGIN = 1e-6

#: Settings of a parametrization: its ``kind``, the number of ``links`` with a
#: mass and of the law's ``coordinates``.
PARAMETRIZATION = np.dtype([("kind", np.int64), ("links", np.int64),
                            ("coordinates", np.int64)])
#: The arrays the parametrization's laws take, by name (:attr:`Parametrization.kernel_data`):
#: ``record`` (:data:`PARAMETRIZATION`), ``link_columns`` (L,), ``free_columns`` (F,),
#: ``eta``, ``eta_next``, ``phi_next`` (L, 10), ``Rc`` (n, 10 L + F), ``link_gain`` (L,)
#: ``= 1/γ_i``, ``free_gain`` (F,) ``= 1/Γ_k``, ``work`` (6, 4, 4).
ParametrizationArrays = named_struct(
    "ParametrizationArrays", ("record", "link_columns", "free_columns", "eta", "eta_next",
                              "phi_next", "Rc", "link_gain", "free_gain", "work"), __name__)


@kernel
def _new_arrays(*values):
    return ParametrizationArrays(*values)


#: ``blocks`` of :func:`parametrized_rows` that stands for every block.
EVERY_BLOCK = np.zeros((0, 0), dtype=np.bool_)


@kernel
def parametrized_regressor(param, R, theta, Rc):
    """``Rc = R ∂π/∂η`` (m, 10 L + F) of the LOG_CHOLESKY kind: link blocks pulled back
    to ``η`` (:func:`~adaptive_rfpt.dynamics.log_cholesky.log_cholesky_pullback`,
    row by row), free columns copied. ``R`` (m, dim) (any number of rows: a
    regressor, or a gradient as one row) and ``theta = π(η)`` (dim,) in the
    space's coordinates. ``param``: :attr:`Parametrization.kernel_data`; ``Rc``
    e.g. its own ``param.Rc`` (n rows)."""
    parametrized_rows(param, R, theta, EVERY_BLOCK, Rc)


@kernel
def parametrized_rows(param, R, theta, blocks, Rc):
    """:func:`parametrized_regressor` of a sparse ``R`` (m, dim): ``blocks`` (m, L + 1)
    says which link blocks (then the free columns) of each row are not zero; the
    others are written 0 without a pull-back (the same numbers: a zero block pulls
    back to zero). :data:`EVERY_BLOCK` (empty): every block is pulled back."""
    link_columns, free_columns, eta, work = (param.link_columns, param.free_columns,
                                             param.eta, param.work)
    n = R.shape[0]
    links = link_columns.shape[0]
    every = blocks.shape[0] == 0
    U, W = work[0], work[1]
    for m in range(links):
        c = link_columns[m]
        log_cholesky_factor(eta[m], U)
        for i in range(n):
            if every or blocks[i, m]:
                g = R[i, c:c + LINK]
                pseudo_inertia_adjoint(g, W)
                g_phi = 0.0
                for k in range(LINK):
                    g_phi += g[k] * theta[c + k]
                log_cholesky_pullback(U, W, g_phi, Rc[i, LINK * m:LINK * m + LINK])
            else:
                for k in range(LINK):
                    Rc[i, LINK * m + k] = 0.0
    for f in range(free_columns.shape[0]):
        column = free_columns[f]
        for i in range(n):
            Rc[i, LINK * links + f] = R[i, column]


@kernel
def natural_step(param, g, dt, theta, theta_next):
    """The natural law's step of every link with a mass (docs/method.md §16):

        Ĵ_{n+1} = Ĵ + δ Ĵ W Ĵ + ½ δ² Ĵ W Ĵ W Ĵ,   δ = δt / γ_i,

    ``W`` the adjoint of the link's part of ``g = Yᵀ S``. It is
    ``Ĵ^½ (1 + X + ½ X²) Ĵ^½`` with ``X = δ Ĵ^½ W Ĵ^½``: the exponential-map step
    ``Ĵ^½ exp(X) Ĵ^½`` to second order, and since ``1 + x + x²/2 ≥ ½`` for every
    real ``x``, ``Ĵ_{n+1} ⪰ ½ Ĵ ≻ 0`` for any step. Free columns:
    ``Θ + δt g / Γ``; fixed columns are not written."""
    link_columns, free_columns, work = param.link_columns, param.free_columns, param.work
    link_gain, free_gain = param.link_gain, param.free_gain
    J, W, N, A, P, J_next = work[0], work[1], work[2], work[3], work[4], work[5]
    for m in range(link_columns.shape[0]):
        c = link_columns[m]
        pseudo_inertia_of_link(theta[c:c + LINK], J)
        pseudo_inertia_adjoint(g[c:c + LINK], W)
        matrix_product(W, J, N)
        matrix_product(J, N, A)  # Ĵ W Ĵ
        matrix_product(A, N, P)  # Ĵ W Ĵ W Ĵ
        delta = dt * link_gain[m]
        half = 0.5 * delta * delta
        for i in range(4):
            for j in range(i, 4):
                x = J[i, j] + delta * (0.5 * (A[i, j] + A[j, i])) \
                    + half * (0.5 * (P[i, j] + P[j, i]))
                J_next[i, j] = x
                J_next[j, i] = x
        parameters_of_pseudo_inertia_of_link(J_next, theta_next[c:c + LINK])
    for f in range(free_columns.shape[0]):
        column = free_columns[f]
        theta_next[column] = theta[column] + dt * (free_gain[f] * g[column])


@kernel
def parametrized_step(param, rate, dt, theta, theta_next):
    """``Θ^_{n+1}`` into ``theta_next`` from the law's ``rate`` (its coordinates)."""
    kind = param.record[0]["kind"]
    if kind == IDENTITY:
        for k in range(theta.shape[0]):
            theta_next[k] = theta[k] + dt * rate[k]
    elif kind == LOG_CHOLESKY:
        link_columns, free_columns = param.link_columns, param.free_columns
        eta, eta_next, phi_next, work = param.eta, param.eta_next, param.phi_next, param.work
        links = link_columns.shape[0]
        for m in range(links):
            for k in range(LINK):
                eta_next[m, k] = eta[m, k] + dt * rate[LINK * m + k]
        log_cholesky_parameters_into(eta_next, phi_next, work[0], work[1])
        for m in range(links):
            c = link_columns[m]
            for k in range(LINK):
                theta_next[c + k] = phi_next[m, k]
        for f in range(free_columns.shape[0]):
            column = free_columns[f]
            theta_next[column] = theta[column] + dt * rate[LINK * links + f]
    else:
        natural_step(param, rate, dt, theta, theta_next)


@kernel
def parametrization_finish(param):
    """After ``Θ^ ← Θ^_{n+1}``: the coordinates ``η ← η_{n+1}`` (LOG_CHOLESKY)."""
    if param.record[0]["kind"] == LOG_CHOLESKY:
        eta, eta_next = param.eta, param.eta_next
        for m in range(eta.shape[0]):
            for k in range(LINK):
                eta[m, k] = eta_next[m, k]


class Parametrization:
    """The coordinates of a controller's tuning law and their arrays.

    :meth:`reset` chooses the kind and the start; :attr:`kernel_data` is what
    the phase laws take: a :data:`ParametrizationArrays` of the arrays of the same
    names (attributes of the parametrization). ``moved_links``:
    the links whose start was moved inside the cone (:func:`interior_start`).
    """

    def __init__(self):
        self.record = record(PARAMETRIZATION)
        self.blocks = None
        self.moved_links: list[str] = []
        self._allocate(0, 0, 0, 0)

    @property
    def kind(self) -> str:
        return KINDS[int(self.record[0]["kind"])]

    def _allocate(self, n: int, links: int, free: int, coordinates: int) -> None:
        self.link_columns = np.zeros(links, dtype=np.int64)
        self.free_columns = np.zeros(free, dtype=np.int64)
        self.eta = np.zeros((links, LINK))
        self.eta_next = np.zeros((links, LINK))
        self.phi_next = np.zeros((links, LINK))
        self.Rc = np.zeros((n, coordinates))
        self.link_gain = np.zeros(links)
        self.free_gain = np.zeros(free)
        self.work = np.zeros((6, 4, 4))

    def reset(self, kind: int, n: int, theta0: np.ndarray, blocks: PhysicalBlocks | None = None,
              link_gain: np.ndarray | None = None,
              free_gain: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Start a run of ``kind`` for ``n`` joints from ``theta0`` (dim,); ``blocks``:
        the space's :class:`~adaptive_rfpt.dynamics.physical_space.PhysicalBlocks`
        (physical kinds). Returns ``(theta0, coordinates0)``: the start (moved
        inside the cone where a link is on its boundary) and the law's start
        coordinates (``η`` then the free columns; ``Θ`` for the other kinds).
        ``link_gain`` (L,), ``free_gain`` (F,): the natural kind's ``1/γ_i``, ``1/Γ_k``.
        A link whose start has no log-Cholesky coordinates raises
        :class:`~adaptive_rfpt.errors.InputError` naming it."""
        theta0 = np.array(theta0, dtype=float)
        s = self.record[0]
        s["kind"] = kind
        self.blocks = blocks
        self.moved_links = []
        if kind == IDENTITY:
            self._allocate(0, 0, 0, 0)
            s["links"], s["coordinates"] = 0, theta0.size
            return theta0, theta0
        links, free = blocks.links, blocks.free_columns.size
        coordinates = LINK * links + free if kind == LOG_CHOLESKY else theta0.size
        self._allocate(n if kind == LOG_CHOLESKY else 0, links, free, coordinates)
        self.link_columns[:] = blocks.link_columns
        self.free_columns[:] = blocks.free_columns
        s["links"], s["coordinates"] = links, coordinates
        theta0, self.moved_links = interior_start(theta0, blocks)
        if kind == NATURAL_STEP:
            self.link_gain[:] = link_gain
            self.free_gain[:] = free_gain
            return theta0, theta0
        phi = np.ascontiguousarray(theta0[self._link_index()])
        failed = log_cholesky_coordinates(phi, self.eta)
        if failed >= 0:
            raise InputError(
                f"the start of link {blocks.link_names[failed]!r} has no log-Cholesky "
                f"coordinates (its pseudo-inertia J is not numerically positive definite: "
                f"{theta0[self._link_index()[failed]].tolist()}): give model.theta from a "
                "physical model (e.g. a perturbed URDF) or use another parameter space")
        self.eta_next[:] = self.eta
        log_cholesky_parameters(self.eta, self.phi_next)  # θ_0 = π(η_0) to rounding
        theta0[self._link_index()] = self.phi_next
        start = np.concatenate([self.eta.reshape(-1), theta0[self.free_columns]])
        return theta0, start

    def _link_index(self) -> np.ndarray:
        return self.link_columns[:, None] + np.arange(LINK)

    @property
    def kernel_data(self) -> ParametrizationArrays:
        """A :data:`ParametrizationArrays` of the current arrays (a new one after a
        :meth:`reset` that allocates)."""
        names = ParametrizationArrays.fields
        return _new_arrays(*struct_values(ParametrizationArrays,
                                          {k: getattr(self, k) for k in names}))

    def describe(self) -> dict:
        """JSON-able description (result metadata)."""
        out: dict = {"kind": self.kind}
        if self.blocks is not None and self.kind != "identity":
            out.update(self.blocks.describe())
            out["moved_inside"] = list(self.moved_links)
            out["boundary_margin"] = BOUNDARY_MARGIN
        return out


def interior_start(theta0: np.ndarray, blocks: PhysicalBlocks) -> tuple[np.ndarray, list[str]]:
    """``theta0`` with every link of ``blocks`` strictly physical (``J ≻ 0``).

    A link whose ``J`` is positive semi-definite but singular (a flat disc, a
    point mass, a rod: ``λ_min ≤ SINGULAR_TOLERANCE · λ_max``,
    :func:`~adaptive_rfpt.dynamics.pseudo_inertia.is_singular`, rounding may
    leave ``λ_min`` a tiny positive number) gets
    ``Σ += BOUNDARY_MARGIN · tr(Σ)/3 · 1`` (a point mass:
    ``BOUNDARY_MARGIN · m · 1 m²``; its
    rotational inertia about the joint frame grows by ``2 · BOUNDARY_MARGIN ·
    tr(Σ)/3`` on the diagonal; mass and first moment unchanged). Returns the
    start and the names of the moved links; a link that is not physical even
    so raises :class:`~adaptive_rfpt.errors.InputError`."""
    theta0 = np.array(theta0, dtype=float)
    moved = []
    J = np.zeros((4, 4))
    for column, name in zip(blocks.link_columns, blocks.link_names, strict=True):
        block = theta0[column:column + LINK]
        pseudo_inertia_of_link(block, J)
        finite = bool(np.all(np.isfinite(block)))
        eig = np.linalg.eigvalsh(J) if finite else np.full(4, np.nan)
        if finite and not is_singular(eig):
            continue
        # tr(Σ) = 0 (a point mass): a margin of BOUNDARY_MARGIN · m · 1 m².
        spread = np.trace(J[:3, :3]) / 3.0
        margin = BOUNDARY_MARGIN * (spread if spread > 0.0 else J[3, 3])
        tolerance = 1e-9 * max(abs(eig[-1]), np.finfo(float).tiny)
        if finite and eig[0] >= -tolerance and margin > 0.0:
            J[:3, :3] += margin * np.eye(3)
            if not is_singular(np.linalg.eigvalsh(J)):
                parameters_of_pseudo_inertia_of_link(J, block)
                moved.append(name)
                continue
        raise InputError(
            f"the start of link {name!r} is not a physical rigid body (its pseudo-inertia J "
            f"has eigenvalues {np.round(eig, 9).tolist()}): the physically consistent "
            "adaptation needs a start with mass > 0 and a valid inertia; give model.theta "
            "from a physical model (e.g. a perturbed URDF) or use another parameter space")
    return theta0, moved


__all__ = [
    "BOUNDARY_MARGIN",
    "EVERY_BLOCK",
    "IDENTITY",
    "KINDS",
    "LOG_CHOLESKY",
    "NATURAL_STEP",
    "PARAMETRIZATION",
    "Parametrization",
    "interior_start",
    "natural_step",
    "parametrization_finish",
    "parametrized_regressor",
    "parametrized_rows",
    "parametrized_step",
]
