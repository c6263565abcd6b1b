"""Parameter tuning laws of the adaptive controllers (docs/method.md §8, §16).

The laws are :func:`gram_schmidt_projection` (with
:func:`geometric_rate_of_residual`), :func:`lyapunov_rate`, the natural
law's gradient ``Yᵀ S`` (its step is in :mod:`.parametrization`) and the
composite law :func:`composite_rate` (docs/method.md §18: the prediction of
:mod:`.prediction`, the gain of :mod:`.least_squares_gain`, the stack of
:mod:`.data_stack`; in the log-Cholesky coordinates over the base parameters,
with ``η`` following the law's estimate, :func:`base_step_in_coordinates`);
:func:`tuning_rate` applies the one a tuning
record names, in two phases (:func:`tuning_residual` in the estimate's own
coordinates, :func:`tuning_law_rate` in the law's, which differ in the
log-Cholesky space). :class:`GeometricTuning`, :class:`LyapunovTuning` and
:class:`NaturalTuning` own the settings and the work arrays.
"""

from __future__ import annotations

import math

import numpy as np

from ..declarations import Component, Setting, StateField
from ..dynamics.log_cholesky import log_cholesky_parameters_into
from ..dynamics.symmetric_matrices import cholesky
from ..kernels import as_array, kernel, named_struct, record, struct_values
from .data_stack import stack_offer, stack_step
from .gains import GainError, diagonal_or_none, gain_matrix
from .least_squares_gain import cholesky_solve, gain_floor, gain_norm, gain_shape, gain_update
from .parametrization import LINK, LOG_CHOLESKY, parametrized_rows
from .prediction import prediction_sample
from .row_projections import orthogonalise_rows, rows_times
from .slow_rows import kept_sample, slow_rows


def memory_state(rows: str) -> tuple[StateField, ...]:
    """The state of a memory of data (:mod:`.data_stack`) whose samples are the rows
    ``rows`` (``Z`` of the geometric law, ``W`` of the composite law)."""
    return (
        StateField("count", np.int64, "samples in the memory"),
        StateField("stack_min", np.float64, f"λ_min(Σ {rows}_jᵀ {rows}_j) of the memory "
                   "(0: not of full rank)"),
        StateField("stack_kept", np.int64, "offered samples the memory kept"),
    )


#: The laws' declarations (their scenario keys are gains: ``gains.alpha``).
GEOMETRIC_DECLARATION = Component(
    "geometric tuning",
    doc="The modified Slotine-Li tuning: Gram-Schmidt projections of b = Q − Z Θ^ "
        "(optionally also of a memory of data: history > 0).",
    section="§8",
    error=GainError,
    settings=(
        Setting("alpha", np.float64, 1.0, "the rate of the projections", unit="1/s",
                low=0.0, strict=True),
        Setting("epsilon", np.float64, 1e-6, "the regulariser of the rows' norms ‖z~‖² + ε, "
                "in their units (which depend on the space) [choice]", low=0.0, strict=True),
        Setting("scaling", np.bool_, False, "run in the coordinates Θ = diag(|Θ^_0|) p "
                "[choice]"),
        Setting("history", np.int64, 0, "samples (Z_j, Q_j) of the memory of data "
                "(0: off)", low=0.0, high=4096.0),
        Setting("select_every", np.int64, 200, "cycles between two offers of the current "
                "sample to the memory (its projection's period)", low=1.0, high=1e6),
    ),
    state=(
        StateField("cycle", np.int64, "cycles done (counted with a memory only)"),
        *memory_state("Z"),
        StateField("refused", np.int64, "samples not offered (not finite)"),
        StateField("memory_steps", np.int64, "projections of the memory done"),
    ),
)
LYAPUNOV_DECLARATION = Component(
    "lyapunov tuning",
    doc="The classic ASLRC tuning dΘ^/dt = Γ⁻¹ Yᵀ(q, dq, v, dv) S.",
    section="§8",
    error=GainError,
    settings=(Setting("Gamma", np.float64, 1.0, "the gain Γ (positive definite, one per "
                      "parameter of the space; its units: those of Θ's entries)", low=0.0,
                      strict=True, array=True),),
)
NATURAL_DECLARATION = Component(
    "natural tuning",
    doc="The natural adaptation law dĴ_i/dt = (1/γ_i) Ĵ_i W_i Ĵ_i (log-cholesky space).",
    section="§16",
    error=GainError,
    settings=(
        Setting("gamma", np.float64, 1.0, "the weight γ_i of link i's log-det divergence "
                "(one per link with a mass)", unit="J", low=0.0, strict=True, array=True),
        Setting("Gamma", np.float64, 1.0, "the Lyapunov gain of the free (joint) columns "
                "(one per free column, diagonal)", low=0.0, strict=True, array=True),
    ),
)
COMPOSITE_DECLARATION = Component(
    "composite tuning",
    doc="The composite law: dΘ^/dt = P (w_t Yᵀ S + Wᵀ(τ_f − W Θ^) + Σ_j W_jᵀ(τ_f,j − W_j Θ^)), "
        "a least-squares gain P with bounded-gain forgetting and a memory of data.",
    section="§18",
    error=GainError,
    settings=(
        Setting("bandwidth", np.float64, 20.0, "λ of the prediction's filter λ/(s + λ)",
                unit="1/s", low=0.0, strict=True),
        Setting("forgetting", np.float64, 1.0, "β0 of the bounded-gain forgetting "
                "β = β0 (1 − ‖P‖/k0), ‖P‖ = tr P / dim", unit="1/s", low=0.0),
        Setting("gain_start", np.float64, 1e7, "P(0) = gain_start · diag(shape), tr P(0) / "
                "dim = gain_start, in Θ² / (N m)² s (in the log-cholesky space: of its base "
                "parameters, §18): the prior's weight 1/gain_start against the data's "
                "[choice]", low=0.0, strict=True),
        Setting("gain_shape", np.int64, "auto", "the diagonal of P(0): each parameter's "
                "physical scale squared, from the links of the space's model (physical; "
                "joint columns and spaces without links: 1), or 1 for every parameter "
                "(identity); auto: physical, but identity in the log-cholesky space, whose "
                "links stay physical by themselves [choice]",
                choices=("auto", "physical", "identity")),
        Setting("gain_bound", np.float64, 1e8, "k0: the bound of ‖P‖ = tr P / dim "
                "(≥ gain_start)", low=0.0, strict=True),
        Setting("gain_floor", np.float64, 1e-9, "the floor of λ_min(P), lifted to every "
                "gain_check cycles (< gain_start)", low=0.0, strict=True),
        Setting("gain_check", np.int64, 100, "cycles between two checks of λ_min(P)",
                low=1.0, high=1e6),
        Setting("history", np.int64, 16, "samples (W_j, τ_f,j) of the memory of data "
                "(0: off)", low=0.0, high=4096.0),
        Setting("select_every", np.int64, 200, "cycles between two offers of the current "
                "sample to the memory (its step's period)", low=1.0, high=1e6),
        Setting("tracking", np.float64, 0.0, "the weight of the tracking term Yᵀ S "
                "(with P up to gain_bound, 1 would be a gain of 1e7 on it) [choice]", low=0.0),
        Setting("friction_min_speed", np.float64, 0.1, "v_min: the row of a joint with "
                "friction columns is left out of the law while over 0.1 % of its filtered "
                "sample comes from cycles with |dq_j| < v_min (and at the start; 0: off; "
                "without friction columns it changes nothing) [choice]",
                unit="rad/s or m/s", low=0.0),
    ),
    state=(
        StateField("started", np.bool_, "the prediction's filters have started"),
        StateField("cycle", np.int64, "cycles done"),
        *memory_state("W"),
        StateField("gain_min", np.float64, "λ_min(P) at the last check"),
        StateField("floor_lifts", np.int64, "checks that lifted P to its floor"),
        StateField("gain_failures", np.int64, "steps of P refused (a non-finite sample)"),
        StateField("step_failures", np.int64, "memory steps refused (P not positive "
                   "definite)"),
        StateField("rows_left_out", np.int64, "rows of slow friction joints left out "
                   "(summed over the cycles; friction_min_speed)"),
        StateField("map_failures", np.int64, "log-cholesky coordinates: steps of η not "
                   "made (G Gᵀ not positive definite)"),
        StateField("map_refused", np.int64, "log-cholesky coordinates: steps of η refused "
                   "(they did not bring Kb π(η) closer to Θ^_b)"),
        StateField("map_damping", np.float64, "log-cholesky coordinates: the damping μ of "
                   "the steps of η"),
    ),
)
#: The memory has full rank when ``λ_min(A) > FULL_RANK · tr A`` (and it has at least
#: ``dim`` rows): below, ``λ_min`` is the eigenvalue routine's rounding (measured
#: 1e-11 against ``tr A`` = 9e3 for 30 rows in 36 parameters) [choice].
FULL_RANK = 1e-12


def memory_full_rank(A: np.ndarray, rows: int, stack_min: float) -> bool:
    """Whether a memory of data with sums ``A`` (m, m), ``rows`` kept rows and
    ``λ_min(A) = stack_min`` has full rank: at least ``m`` rows, a finite ``A`` and
    ``λ_min > FULL_RANK · tr A``."""
    return bool(A.size and rows >= A.shape[0] and np.all(np.isfinite(A))
                and stack_min > FULL_RANK * np.trace(A))


#: Regulariser of the Gram-Schmidt tuning (docs/method.md §8 [choice]).
EPSILON = GEOMETRIC_DECLARATION.default("epsilon")
#: Tuning kinds of the :data:`TUNING` record (NATURAL: docs/method.md §16, COMPOSITE: §18).
NO_TUNING, GEOMETRIC, LYAPUNOV, NATURAL, COMPOSITE = range(5)

#: Settings of a tuning law: ``kind`` (:data:`NO_TUNING`, :data:`GEOMETRIC`,
#: :data:`LYAPUNOV`, :data:`NATURAL`, :data:`COMPOSITE`), the geometric law's
#: settings (the record of :data:`GEOMETRIC_DECLARATION`: ``alpha`` [1/s],
#: ``epsilon``, ``scaling``, ``history``, ``select_every``) and the composite law's
#: (:data:`COMPOSITE_DECLARATION`); a record holds one law's settings, so the
#: memory's ``history`` and ``select_every``, which both laws declare, are one field
#: each; the other laws' gains are arrays.
TUNING = np.dtype([("kind", np.int64), *[
    field for field in GEOMETRIC_DECLARATION.settings_dtype.descr
    if field[0] not in COMPOSITE_DECLARATION.settings_dtype.names],
    *COMPOSITE_DECLARATION.settings_dtype.descr])
#: The composite law's state record (:data:`COMPOSITE_DECLARATION`'s state).
COMPOSITE_STATE = COMPOSITE_DECLARATION.state_dtype
#: The composite law's arrays, by name (:class:`CompositeTuning`; empty for the other laws), ``dim``
#: the space's parameters, ``m`` the coordinates of the gain and the memory (``m = dim`` but in the
#: log-Cholesky coordinates, docs/method.md §16, §18, where they are the ``m`` base parameters
#: ``Θ_b = Kb Θ``) and ``c`` the estimate's coordinates (``η`` and the free columns there):
#: ``state`` (:data:`COMPOSITE_STATE`); the gain ``P`` (m, m); the prediction's filtered
#: sample ``W`` (n, dim) and ``tau_f`` (n,), the previous cycle's ``q_prev``, ``dq_prev``,
#: ``tau_prev`` (n,) and the torque's G-block ``GT_prev`` (g_width, n) there, ``ddq_prev`` (n,)
#: the velocity's forward difference, work ``Z`` (n, dim); the space's prediction block
#: ``PreviousT`` (r_width, n; ``Z(q_prev, dq_prev, ddq_prev)``'s R-block, :mod:`.prediction`);
#: the memory ``SW`` (h, n, m), ``Stau`` (h, n), its sums ``A`` (m, m), ``b`` (m,);
#: work ``K``, ``X`` (n, m), ``M``, ``Ln`` (n, n), ``residual`` (n,), ``g`` (dim,), ``x``, ``r``
#: (m,), ``delta`` (m,; also the gain step's work), ``trial``, ``V``, ``L``, ``T``, ``U`` (m, m);
#: in the log-Cholesky coordinates (empty in Θ itself): the base map ``Kb`` (m, dim), its
#: ``independent`` columns (m,) (``W_b = W[:, independent]``, ``W = W_b Kb``) and the
#: ``blocks`` (m, L + 1) each of its rows touches (the links' blocks of 10 columns, then the
#: free columns), the rows touching each block ``block_rows[block_start[l]:block_start[l + 1]]``
#: (increasing), work ``Wm`` (n, m), the base law's ``rate_b`` and its estimate ``theta_b`` (m,),
#: the start ``eta0`` (c,) of the coordinates, the step of ``η`` towards ``theta_b``: ``G`` (m, c)
#: ``= Kb ∂π/∂η``, ``GG``, ``LG`` (m, m), ``y`` (m,); the slow friction rows (:mod:`.slow_rows`):
#: ``keep`` (n,) this cycle's kept rows (1.0) and left-out ones (0.0), state ``slow_share``,
#: ``slow_last``, ``friction`` (n,) int (found in the first cycle) and the sample with the
#: left-out rows zeroed,
#: ``W_kept`` (n, dim), ``tau_kept`` (n,).
CompositeArrays = named_struct("CompositeArrays", (
    "state", "P", "W", "tau_f", "q_prev", "dq_prev", "tau_prev", "GT_prev", "ddq_prev", "Z",
    "PreviousT",
    "SW", "Stau", "A", "b",
    "K", "M", "Ln", "X", "residual", "g", "x", "r", "delta", "trial", "V", "L", "T", "U",
    "Kb", "independent", "blocks", "block_rows", "block_start", "Wm", "rate_b", "theta_b", "y",
    "row_scale", "eta0", "G", "GG", "LG",
    "keep", "slow_share", "slow_last", "friction", "W_kept", "tau_kept",
), __name__)
#: The geometric law's memory state record (:data:`GEOMETRIC_DECLARATION`'s state).
GEOMETRIC_STATE = GEOMETRIC_DECLARATION.state_dtype
#: The geometric law's memory of data, by name (:class:`GeometricTuning`; empty
#: without one): ``state`` (:data:`GEOMETRIC_STATE`); the kept samples ``SZ`` (h, n,
#: dim) (rows ``Z(q, dq, ddq_n)``) and ``SQ`` (h, n) (the torques the plant
#: received), their sums ``A`` (dim, dim), ``b`` (dim,) (:func:`~.data_stack.stack_offer`);
#: work ``trial``, ``L`` (dim, dim), ``x`` (dim,), the stacked rows ``rows`` (h n, dim)
#: with their ``residual`` and ``norms2`` (h n,), the projection ``step`` (dim,).
GeometricMemory = named_struct("GeometricMemory", (
    "state", "SZ", "SQ", "A", "b", "trial", "L", "x", "rows", "residual", "norms2", "step",
), __name__)
#: Per-parameter arrays of a law: the geometric law's ``scale``, a ``work``
#: vector and the ``rate`` ``dΘ^/dt`` it computes.
TUNING_PARAMETER = np.dtype([("scale", np.float64), ("work", np.float64), ("rate", np.float64)])
#: Per-joint work of the geometric law: the carried ``b`` and the row norms ``norms2``.
TUNING_JOINT = np.dtype([("b", np.float64), ("norms2", np.float64)])
#: A law's arrays, by name (:attr:`TuningLaw.kernel_data`): ``parameters`` (dim,)
#: :data:`TUNING_PARAMETER`, ``joints`` (n,) :data:`TUNING_JOINT`, ``Gamma_inv``
#: (dim, dim) (the Lyapunov law's Γ⁻¹; empty for the others), ``composite`` (the
#: composite law's :data:`CompositeArrays`), ``memory`` (the geometric law's
#: :data:`GeometricMemory`).
TuningArrays = named_struct("TuningArrays", ("parameters", "joints", "Gamma_inv",
                                             "composite", "memory"), __name__)


@kernel
def _new_arrays(*values):
    return TuningArrays(*values)


@kernel
def _new_composite(*values):
    return CompositeArrays(*values)


def composite_arrays(n: int, dim: int, history: int, blocks: tuple | None = None,
                     gain_start: float = 1.0, coordinates: int | None = None,
                     base: tuple | None = None,
                     columns: tuple | None = None,
                     shape: np.ndarray | None = None) -> dict[str, np.ndarray]:
    """The arrays of a :data:`CompositeArrays` by name, for ``n`` joints, ``dim``
    parameters and a memory of ``history`` samples, ``P = gain_start · diag(shape)``
    (``shape`` (m,), None: ones); ``blocks``: the space's prediction block
    ``PreviousT`` and its torque's G-block ``GT`` (the shape of ``GT_prev``) (None:
    empty stand-ins); ``coordinates``: the size ``c`` of the estimate's coordinates
    when they are not Θ (the log-Cholesky ones), with ``base = (K, independent)`` the
    base map of the space (:class:`~adaptive_rfpt.dynamics.BaseSpace`: the
    coordinates of the gain and the memory) and ``columns = (link_columns,
    free_columns)`` those of the parametrization (:func:`base_row_blocks`); None: Θ
    itself. :func:`composite_struct` makes the struct."""
    if blocks is None:
        blocks = (np.zeros((0, n)), np.zeros((0, n)))
    state = COMPOSITE_DECLARATION.state_record()
    pulled = coordinates is not None
    c = int(coordinates) if pulled else dim
    if pulled:
        Kb = np.ascontiguousarray(base[0], dtype=float)
        independent = np.ascontiguousarray(base[1], dtype=np.int64)
        touched = base_row_blocks(Kb, *columns)
    else:
        Kb, independent = np.zeros((0, 0)), np.zeros(0, dtype=np.int64)
        touched = np.zeros((0, 0), dtype=np.bool_)
    rows_of = [np.flatnonzero(touched[:, l]) for l in range(touched.shape[1])]  # noqa: E741
    block_rows = np.concatenate(rows_of).astype(np.int64) if rows_of else \
        np.zeros(0, dtype=np.int64)
    block_start = np.cumsum([0] + [r.size for r in rows_of]).astype(np.int64)
    m = Kb.shape[0] if pulled else dim
    pull = 1 if pulled else 0  # the map's arrays, empty in Θ itself
    nd = lambda: np.zeros((n, dim))  # noqa: E731
    mm = lambda: np.zeros((m, m))  # noqa: E731
    pm = lambda: np.zeros(pull * m)  # noqa: E731
    values = dict(
        state=state, P=gain_start * np.diag(np.ones(m) if shape is None else shape),
        W=nd(), tau_f=np.zeros(n), q_prev=np.zeros(n), dq_prev=np.zeros(n),
        tau_prev=np.zeros(n), GT_prev=np.zeros(blocks[1].shape), ddq_prev=np.zeros(n),
        Z=nd(), PreviousT=blocks[0],
        SW=np.zeros((history, n, m)), Stau=np.zeros((history, n)), A=mm(), b=np.zeros(m),
        K=np.zeros((n, m)), M=np.zeros((n, n)), Ln=np.zeros((n, n)), X=np.zeros((n, m)),
        residual=np.zeros(n), g=np.zeros(dim), x=np.zeros(m), r=np.zeros(m),
        delta=np.zeros(m), trial=mm(), V=mm(), L=mm(), T=mm(), U=mm(),
        Kb=Kb, independent=independent, blocks=touched, block_rows=block_rows,
        block_start=block_start, Wm=np.zeros((pull * n, pull * m)),
        rate_b=pm(), theta_b=pm(), y=pm(), row_scale=pm(), eta0=np.zeros(pull * c),
        G=np.zeros((pull * m, pull * c)),
        GG=np.zeros((pull * m, pull * m)), LG=np.zeros((pull * m, pull * m)),
        keep=np.ones(n), slow_share=np.zeros(n), slow_last=np.zeros(n),
        friction=np.zeros(n, dtype=np.int64), W_kept=nd(), tau_kept=np.zeros(n))
    return values


def base_row_blocks(Kb: np.ndarray, link_columns: np.ndarray,
                    free_columns: np.ndarray) -> np.ndarray:
    """Which blocks of the log-Cholesky coordinates each row of the base map ``Kb``
    (m, dim) touches, (m, L + 1): column ``l < L`` the link whose 10 parameters start
    at ``link_columns[l]``, column ``L`` the ``free_columns``."""
    links = len(link_columns)
    touched = np.zeros((Kb.shape[0], links + 1), dtype=np.bool_)
    nonzero = Kb != 0.0
    for l, column in enumerate(link_columns):  # noqa: E741
        touched[:, l] = nonzero[:, column:column + 10].any(axis=1)
    touched[:, links] = nonzero[:, np.asarray(free_columns, dtype=np.int64)].any(axis=1)
    return touched


def composite_struct(values: dict[str, np.ndarray]) -> CompositeArrays:
    """The :data:`CompositeArrays` of the arrays ``values`` (:func:`composite_arrays`)."""
    return _new_composite(*struct_values(CompositeArrays, values))


@kernel
def _new_memory(*values):
    return GeometricMemory(*values)


def memory_arrays(n: int, dim: int, history: int,
                  coordinates: int | None = None) -> dict[str, np.ndarray]:
    """The arrays of a :data:`GeometricMemory` by name, for ``n`` joints, ``dim``
    parameters (the kept rows' width), ``history`` samples (0: no memory) and the
    law's ``coordinates`` (the width of the projected rows and the step; default
    ``dim``; the log-cholesky coordinates differ)."""
    rows = history * n
    width = dim if coordinates is None else coordinates
    return dict(state=GEOMETRIC_DECLARATION.state_record(), SZ=np.zeros((history, n, dim)),
                SQ=np.zeros((history, n)), A=np.zeros((dim, dim)), b=np.zeros(dim),
                trial=np.zeros((dim, dim)), L=np.zeros((dim, dim)), x=np.zeros(dim),
                rows=np.zeros((rows, width)), residual=np.zeros(rows),
                norms2=np.zeros(rows), step=np.zeros(width))


@kernel
def transposed_times(A, x, out):
    """``out = Aᵀ x`` for ``A`` (n, p), ``x`` (n,), summed over the rows in order."""
    n, p = A.shape
    for k in range(p):
        out[k] = 0.0
    for i in range(n):  # row by row (contiguous), each out[k] still summed over i in order
        xi = x[i]
        for k in range(p):
            out[k] += A[i, k] * xi


@kernel
def gram_schmidt_projection(Z, b, epsilon, norms2, out):
    """``out = Σ_i z~_i b~_i / (‖z~_i‖² + ε)`` over the Gram-Schmidt rows of ``Z``.

    ``b`` is carried along the orthogonalisation so that ``b~_i = z~_i · (Θ − Θ^)``
    when ``b = Z (Θ − Θ^)`` (paper 2.2, docs/method.md §8). Works in place:
    ``Z`` (n, p) becomes the rows ``z~``, ``b`` (n,) the weights
    ``b~_i / (‖z~_i‖² + ε)``; ``norms2`` (n,) work, ``out`` (p,).
    """
    n = Z.shape[0]
    orthogonalise_rows(Z, b, epsilon, norms2)  # four rows at a time, the same numbers
    for i in range(n):
        b[i] = b[i] / (norms2[i] + epsilon)
    transposed_times(Z, b, out)


@kernel
def response_residual(Z, tau, theta, b):
    """``b = Q − Z(q, dq, ddq_n) Θ^_n`` (n,): what the geometric law projects
    (docs/method.md §8); ``Z`` (n, p) in the coordinates of ``theta``."""
    rows_times(Z, theta, b)  # Z Θ^, each row summed in order
    for i in range(Z.shape[0]):
        b[i] = tau[i] - b[i]


@kernel
def geometric_rate_of_residual(settings, scale, Z, b, norms2, rate):
    """``dΘ^/dt`` of the modified Slotine-Li tuning into ``rate`` (p,) for a residual
    ``b`` (:func:`response_residual`): :func:`gram_schmidt_projection` with rate
    ``alpha``; with ``scaling``, in coordinates ``Θ = diag(s) p``: ``Z diag(s)``
    in the Gram-Schmidt and the step times ``α s``. ``Z`` (n, p) and ``b`` are
    overwritten. ``Z`` may be the regressor in other coordinates than the
    residual's (docs/method.md §16: ``Z ∂π/∂η``)."""
    s = settings[0]
    n, p = Z.shape
    alpha = s["alpha"]
    if s["scaling"]:
        for i in range(n):
            for k in range(p):
                Z[i, k] = Z[i, k] * scale[k]
        gram_schmidt_projection(Z, b, s["epsilon"], norms2, rate)
        for k in range(p):
            rate[k] = (alpha * scale[k]) * rate[k]
    else:
        gram_schmidt_projection(Z, b, s["epsilon"], norms2, rate)
        if alpha != 1.0:  # 1 * x == x
            for k in range(p):
                rate[k] = alpha * rate[k]


@kernel
def lyapunov_rate(Gamma_inv, Y, S, work, rate):
    """``dΘ^/dt = Γ⁻¹ Yᵀ(q, dq, v, dv) S`` (classic ASLRC, paper 2.1) into ``rate``;
    ``work`` (dim,)."""
    p = Y.shape[1]
    transposed_times(Y, S, work)
    for k in range(p):
        acc = 0.0
        for j in range(p):
            acc += Gamma_inv[k, j] * work[j]
        rate[k] = acc


#: The smallest damping of the steps of ``η`` towards the base law's estimate
#: (docs/method.md §18), relative to each row's scale: ``G Gᵀ + μ D``; ``μ`` grows ×10
#: after a refused step (up to :data:`MAP_DAMPING_MAX`) and shrinks ÷3 after an accepted
#: one (Levenberg-Marquardt) [choice].
MAP_DAMPING = 1e-10
MAP_DAMPING_MAX = 1e12
#: The trust region of that step: no link coordinate of ``η`` moves by more than this
#: in one cycle (the whole step is scaled down when one would) [choice].
MAP_RADIUS = 0.5
#: The log entries of each link's ``η`` (``α``, ``d_1..d_3``) stay above their start
#: minus this: a link's mass shrinks at most ``e^(2·2)`` ≈ 55 times, the diagonal of its
#: factor ``U`` ``e^2`` times (no underflow to a singular body) [choice].
MAP_LOG_RANGE = 2.0
#: Solves of that step at most: each holds the log entries the last one would take
#: below their bound [choice].
MAP_HOLD_PASSES = 4


@kernel
def _weighted_gap(Kb, target, theta, D, gap):
    """``Σ_a (target_a − (Kb θ)_a)² / D_a``; ``gap`` (m,) gets ``target − Kb θ``."""
    rows_times(Kb, theta, gap)
    total = 0.0
    for a in range(gap.shape[0]):
        e = target[a] - gap[a]
        gap[a] = e
        total += e * e / D[a]
    return total


@kernel
def _damped_step(G, block_rows, block_start, links, mu, target, Kb, theta, D, GG, LG, gap, y,
                 rate):
    """``rate = Gᵀ (G Gᵀ + μ D)⁻¹ e`` (c,) with ``D = diag(G Gᵀ)`` into ``D`` (m,)
    and the gap ``e = target − Kb θ`` into ``gap``; returns ``Σ e_a² / D_a``, or -1
    when ``G Gᵀ + μ D`` is not positive definite (``rate`` zero). ``G Gᵀ`` is summed
    block by block over the rows that touch the block (``block_rows[block_start[l]:
    block_start[l + 1]]``, increasing: the lower triangle)."""
    m, c = G.shape
    for a in range(m):
        for b in range(a + 1):
            GG[a, b] = 0.0
    for l in range(links + 1):  # noqa: E741  G Gᵀ block by block, over the rows touching it
        stop = LINK * (l + 1) if l < links else c
        rows = block_rows[block_start[l]:block_start[l + 1]]  # increasing
        for i in range(rows.shape[0]):
            a = rows[i]
            for j in range(i + 1):
                b = rows[j]
                acc = 0.0
                for k in range(LINK * l, stop):
                    acc += G[a, k] * G[b, k]
                GG[a, b] += acc
    for a in range(m):
        for b in range(a):
            GG[b, a] = GG[a, b]
        d = GG[a, a]
        if not d > 0.0:  # a row of fixed links only: no step along it
            d = 1.0
        D[a] = d
        GG[a, a] = d + mu * d
    before = _weighted_gap(Kb, target, theta, D, gap)
    for k in range(c):
        rate[k] = 0.0
    if not cholesky(GG, 0.0, LG):
        return -1.0
    for a in range(m):
        y[a] = gap[a]
    cholesky_solve(LG, y)
    transposed_times(G, y, rate)
    return before


@kernel
def base_step_in_coordinates(param, comp, theta, dt, rate):
    """The step of the log-Cholesky coordinates towards the base law's estimate
    ``comp.theta_b`` (m,) into ``rate`` (c,) (docs/method.md §18): with the gap
    ``e = Θ^_b − Kb π(η)`` (``theta = π(η)``), ``G = Kb ∂π/∂η`` and each row's scale
    ``D = diag(G Gᵀ)``, the Levenberg-Marquardt step of ``min Σ_a e_a² / D_a``

        δη = Gᵀ (G Gᵀ + μ D)⁻¹ e

    (the smallest ``δη`` with ``G δη = e`` as ``μ → 0``). The log entries stay above
    their start minus :data:`MAP_LOG_RANGE`: those the step would take below are held
    this cycle (their columns of ``G`` left out, the step solved again, up to
    :data:`MAP_HOLD_PASSES` times; what still passes is cut at the bound). The step,
    scaled so that no link coordinate moves by more than :data:`MAP_RADIUS`, is taken
    (``rate = δη / δt``) when it reduces the gap (``μ`` then shrinks ÷3, down to
    :data:`MAP_DAMPING`), else refused (``rate = 0``, ``μ`` ×10, up to
    :data:`MAP_DAMPING_MAX`; counted in the state's ``map_refused``; ``μ`` is the
    state's ``map_damping``). ``G`` is assembled by the blocks each row of ``Kb``
    touches (``comp.blocks``), ``G Gᵀ`` over the shared ones. Returns False (``rate``
    zero) when ``G Gᵀ + μ D`` is not positive definite (a non-finite ``G``)."""
    Kb, G, GG, LG, y, blocks = comp.Kb, comp.G, comp.GG, comp.LG, comp.y, comp.blocks
    D, gap, trial, eta0 = comp.row_scale, comp.x, comp.g, comp.eta0
    st = comp.state[0]
    m, c = G.shape
    link_columns, free_columns = param.link_columns, param.free_columns
    links = link_columns.shape[0]
    mu = max(st["map_damping"], MAP_DAMPING)
    eta = param.eta
    parametrized_rows(param, Kb, theta, blocks, G)
    before = _damped_step(G, comp.block_rows, comp.block_start, links, mu, comp.theta_b, Kb,
                          theta, D, GG, LG, gap, y, rate)
    if before < 0.0:
        return False
    for _ in range(MAP_HOLD_PASSES):
        held = False
        for l in range(links):  # noqa: E741  α, d_1..d_3 that would pass their bound: held
            for k in range(4):
                j = LINK * l + k
                if eta[l, k] + rate[j] < eta0[j] - MAP_LOG_RANGE:
                    held = True
                    for a in range(m):
                        G[a, j] = 0.0
        if not held:
            break
        before = _damped_step(G, comp.block_rows, comp.block_start, links, mu, comp.theta_b,
                              Kb, theta, D, GG, LG, gap, y, rate)
        if before < 0.0:
            return False
    largest = 0.0
    for k in range(LINK * links):
        largest = max(largest, abs(rate[k]))
    scale = 1.0 if largest <= MAP_RADIUS else MAP_RADIUS / largest
    eta_trial, phi_trial, cell = param.eta_next, param.phi_next, param.work
    for k in range(c):
        rate[k] = scale * rate[k]
    for l in range(links):  # noqa: E741  the trial θ = π(η + δη), free columns θ + δη
        for k in range(LINK):
            j = LINK * l + k
            x = eta[l, k] + rate[j]
            if k < 4 and x < eta0[j] - MAP_LOG_RANGE:  # (after the second solve)
                x = eta0[j] - MAP_LOG_RANGE
                rate[j] = x - eta[l, k]
            eta_trial[l, k] = x
    log_cholesky_parameters_into(eta_trial, phi_trial, cell[0], cell[1])
    for k in range(theta.shape[0]):
        trial[k] = theta[k]
    for l in range(links):  # noqa: E741
        for k in range(LINK):
            trial[link_columns[l] + k] = phi_trial[l, k]
    for f in range(free_columns.shape[0]):
        trial[free_columns[f]] += rate[LINK * links + f]
    after = _weighted_gap(Kb, comp.theta_b, trial, D, gap)
    accepted = after < before
    if accepted:
        st["map_damping"] = max(mu / 3.0, MAP_DAMPING)
    else:
        st["map_damping"] = min(10.0 * mu, MAP_DAMPING_MAX)
        st["map_refused"] += 1
    for k in range(c):
        rate[k] = rate[k] / dt if accepted else 0.0
    return True


@kernel
def composite_rate(settings, tuning, param, nonzeros, extras, GT, q, dq, tau, theta, Y, S,
                   dt):
    """The rate of the composite law (docs/method.md §18) into ``parameters['rate']``:

        P ← the gain's step with this cycle's sample W (:func:`gain_update`),
        rate = P (tracking · Yᵀ S + Wᵀ (τ_f − W Θ^)) + Δ / δt,

    ``Δ`` the memory's implicit step (every ``select_every`` cycles, once it holds a
    sample). ``Y`` (n, dim) the Slotine-Li regressor ``Y(q, dq, v, dv)``; ``q, dq``
    (n,) the measured state, ``tau`` the torque the plant received in this cycle; the
    space's prediction block holds ``Z(q_prev, dq_prev, ddq_prev)``'s R-block (after
    the tuning blocks, :mod:`.prediction`).
    ``nonzeros, extras, GT``: the space's column map and G-block. In the
    log-Cholesky coordinates of ``param`` (:data:`~.parametrization.LOG_CHOLESKY`)
    the same law runs over the base parameters ``Θ_b = Kb Θ``, as in the base space:
    its sample ``W_b = W[:, independent]``, its gradient ``g[independent]``, ``P`` and
    the memory in ``Θ_b`` and its own estimate ``comp.theta_b`` (from ``Kb Θ^_0``),
    stepped by that rate; the rate written is that of ``η`` towards it
    (:func:`base_step_in_coordinates`). With
    ``friction_min_speed > 0`` the rows of slow friction joints are zeroed in the
    sample the law uses (:mod:`.slow_rows`); with 0 the sample is ``W``, ``τ_f`` itself."""
    s = settings[0]
    comp = tuning.composite
    st = comp.state[0]
    pulled = param.record[0]["kind"] == LOG_CHOLESKY
    started = st["started"]
    decay = math.exp(-s["bandwidth"] * dt)
    prediction_sample(comp, nonzeros, extras, GT, q, dq, tau, decay, started)
    st["started"] = True
    P, W, tau_f, residual, g = comp.P, comp.W, comp.tau_f, comp.residual, comp.g
    n = W.shape[0]
    min_speed = s["friction_min_speed"]
    if min_speed > 0.0 and slow_rows(extras, dq, min_speed, decay, started, comp.slow_share,
                                     comp.slow_last, comp.friction, comp.keep) > 0:
        # the law's sample: W, τ_f without the slow friction rows (all rows kept: W itself)
        st["rows_left_out"] += kept_sample(W, tau_f, comp.keep, comp.W_kept, comp.tau_kept)
        W, tau_f = comp.W_kept, comp.tau_kept
    dim = theta.shape[0]
    cycle = st["cycle"]
    st["cycle"] = cycle + 1
    sample = W
    if pulled:  # the base law's sample W_b = W[:, independent]
        Wm, independent = comp.Wm, comp.independent
        for i in range(n):
            for a in range(independent.shape[0]):
                Wm[i, a] = W[i, independent[a]]
        sample = Wm
    if started:
        if not gain_update(P, sample, dt, s["forgetting"], s["gain_bound"], comp.K, comp.M,
                           comp.Ln, comp.X, comp.delta):
            st["gain_failures"] += 1
    if cycle % s["gain_check"] == 0:
        lam = gain_floor(P, s["gain_floor"], comp.L, comp.x)
        st["gain_min"] = lam
        if lam < s["gain_floor"]:
            st["floor_lifts"] += 1
    law_theta = theta
    if pulled:  # the base law's own estimate Θ^_b, from Kb Θ^_0
        law_theta = comp.theta_b
        if not started:
            rows_times(comp.Kb, theta, law_theta)
            eta = param.eta
            for l in range(eta.shape[0]):  # noqa: E741
                for k in range(LINK):
                    comp.eta0[LINK * l + k] = eta[l, k]
    law_dim = law_theta.shape[0]
    for i in range(n):
        acc = tau_f[i]
        for k in range(law_dim):
            acc -= sample[i, k] * law_theta[k]
        residual[i] = acc
    tracking = s["tracking"]
    for k in range(dim):
        g[k] = 0.0
    for i in range(n):  # g = Wᵀ r + w_t Yᵀ S, row by row (each g[k] summed over i in order)
        ri, si = residual[i], S[i]
        for k in range(dim):
            g[k] += W[i, k] * ri + tracking * (Y[i, k] * si)
    law_g = g
    rate = tuning.parameters["rate"]
    law_rate = rate
    if pulled:  # over Θ_b: g_b = g[independent] (Kb[:, independent] = 1)
        independent = comp.independent
        for a in range(independent.shape[0]):
            comp.x[a] = g[independent[a]]
        law_g = comp.x
        law_rate = comp.rate_b
    c = P.shape[0]
    for k in range(c):
        law_rate[k] = 0.0
    for j in range(c):  # rate = P g by the rows of the symmetric P (each summed over j in order)
        gj = law_g[j]
        for k in range(c):
            law_rate[k] += P[j, k] * gj
    every = s["select_every"]
    if comp.SW.shape[0] > 0 and started and cycle % every == 0:
        count, lam, kept = stack_offer(comp.SW, comp.Stau, st["count"], comp.A, comp.b,
                                       sample, tau_f, comp.trial, comp.V, comp.x,
                                       st["stack_min"])
        st["count"] = count
        st["stack_min"] = lam
        if kept:
            st["stack_kept"] += 1
        delta = comp.delta
        for k in range(c):
            delta[k] = 0.0
        if stack_step(P, comp.A, comp.b, law_theta, every * dt, comp.L, comp.T, comp.U,
                      comp.r, delta):
            for k in range(c):
                law_rate[k] += delta[k] / dt
        else:
            st["step_failures"] += 1
    if pulled:  # Θ^_b's step, then η towards it
        for k in range(c):
            law_theta[k] += dt * law_rate[k]
        if not base_step_in_coordinates(param, comp, theta, dt, rate):
            st["map_failures"] += 1


@kernel
def memory_offer(settings, tuning, Z, Q):
    """Every ``select_every`` cycles, offer the sample ``(Z, Q)`` (``Z(q, dq, ddq_n)``
    (n, dim) and the torque the plant received (n,)) to the geometric law's memory
    (:func:`~.data_stack.stack_offer`: kept when it raises ``λ_min(Σ Z_jᵀ Z_j)``),
    before the Gram-Schmidt overwrites ``Z``. Returns whether the memory's
    projection is due in this cycle (:func:`memory_step`); nothing (False) without a
    memory (docs/method.md §8). A sample with a non-finite entry is not offered
    (counted in ``refused``)."""
    memory = tuning.memory
    if memory.SZ.shape[0] == 0:
        return False
    st = memory.state[0]
    cycle = st["cycle"]
    st["cycle"] = cycle + 1
    if cycle % settings[0]["select_every"] != 0:
        return False
    n, p = Z.shape
    for i in range(n):  # a non-finite sample would stay in the sums A, b for good
        finite = math.isfinite(Q[i])
        for k in range(p):
            finite = finite and math.isfinite(Z[i, k])
        if not finite:
            st["refused"] += 1
            return True
    count, lam, kept = stack_offer(memory.SZ, memory.SQ, st["count"], memory.A, memory.b, Z,
                                   Q, memory.trial, memory.L, memory.x, st["stack_min"])
    st["count"] = count
    st["stack_min"] = lam
    if kept:
        st["stack_kept"] += 1
    return True


@kernel
def memory_rows(settings, tuning):
    """The rows the memory's projection takes, in the law's coordinates Θ: the kept
    ``Z_j`` stacked into ``rows`` (with ``scaling``: ``Z_j diag(s)``). (In the
    log-cholesky coordinates the controller pulls them back instead, ``Z_j ∂π/∂η``.)"""
    memory = tuning.memory
    SZ, rows = memory.SZ, memory.rows
    n, p = SZ.shape[1], SZ.shape[2]
    scaling = settings[0]["scaling"]
    scale = tuning.parameters["scale"]
    for j in range(memory.state[0]["count"]):
        for i in range(n):
            r = j * n + i
            for k in range(p):
                z = SZ[j, i, k]
                rows[r, k] = z * scale[k] if scaling else z


@kernel
def memory_step(settings, tuning, theta, dt):
    """The memory's projection, added to ``parameters['rate']`` (docs/method.md §8):
    :func:`gram_schmidt_projection` of the stacked ``rows`` of every kept sample
    (:func:`memory_rows`) with ``b_j = Q_j − Z_j Θ^`` (in Θ; with ``scaling`` the
    step times ``s``), times ``(1 − exp(−α h)) / δt``, ``h = select_every · δt`` [s]:
    over ``h`` the exact step of ``dΘ^/dt = α GS(stack)``."""
    memory = tuning.memory
    st = memory.state[0]
    count = st["count"]
    if count == 0:
        return
    s = settings[0]
    SZ, SQ, residual = memory.SZ, memory.SQ, memory.residual
    n, p = SZ.shape[1], SZ.shape[2]
    for j in range(count):
        for i in range(n):
            acc = SQ[j, i]
            for k in range(p):
                acc -= SZ[j, i, k] * theta[k]
            residual[j * n + i] = acc
    m = count * n
    step = memory.step
    gram_schmidt_projection(memory.rows[:m], residual[:m], s["epsilon"], memory.norms2[:m],
                            step)
    gain = -math.expm1(-s["alpha"] * (s["select_every"] * dt)) / dt
    rate = tuning.parameters["rate"]
    scaling = s["scaling"]
    scale = tuning.parameters["scale"]
    for k in range(step.shape[0]):
        d = gain * step[k]
        rate[k] += d * scale[k] if scaling else d
    st["memory_steps"] += 1


@kernel
def tuning_residual(settings, tuning, R, tau, theta):
    """The geometric law's residual ``b = Q − Z Θ^`` into the law's ``joints['b']``
    (nothing for the other laws); ``R`` the regressor in the coordinates of ``theta``."""
    if settings[0]["kind"] == GEOMETRIC:
        response_residual(R, tau, theta, tuning.joints["b"])


@kernel
def tuning_law_rate(settings, tuning, R, S):
    """The law's rate into ``parameters['rate']`` of ``tuning`` from its regressor ``R``
    (n, p) in the law's coordinates (after :func:`tuning_residual`): geometric
    (``R = Z``, overwritten), Lyapunov ``Γ⁻¹ Rᵀ S``, natural ``Rᵀ S`` (the gradient
    that the natural step preconditions, docs/method.md §16)."""
    parameters, joints = tuning.parameters, tuning.joints
    kind = settings[0]["kind"]
    if kind == GEOMETRIC:
        geometric_rate_of_residual(settings, parameters["scale"], R, joints["b"],
                                   joints["norms2"], parameters["rate"])
    elif kind == LYAPUNOV:
        lyapunov_rate(tuning.Gamma_inv, R, S, parameters["work"], parameters["rate"])
    elif kind == NATURAL:
        transposed_times(R, S, parameters["rate"])


@kernel
def tuning_rate(settings, tuning, R, S, tau, theta):
    """``dΘ^/dt`` of the law of ``settings`` (:data:`TUNING`) into ``parameters['rate']``
    of ``tuning`` (the law's :data:`TuningArrays`, :attr:`TuningLaw.kernel_data`);
    ``R`` the law's regressor (Z for the geometric law, which overwrites it; Y
    for Lyapunov and the natural law's gradient ``Yᵀ S``)."""
    tuning_residual(settings, tuning, R, tau, theta)
    tuning_law_rate(settings, tuning, R, S)


class TuningLaw:
    """A rule ``Θ^_{n+1} = Θ^_n + δt · rate`` applied after the plant's response.

    ``settings`` (:data:`TUNING`) and the work arrays sized by :meth:`reset`
    are what the compiled cycle passes to :func:`tuning_rate`
    (:attr:`kernel_data`; a controller keeps ``settings`` in a field of its
    own record, so ``settings`` may be a view). The laws are compiled: a
    subclass chooses one by its ``kind``, it does not override :meth:`step`.
    """

    #: True when the law needs ``Z(q, dq, ddq_n)`` (the realised acceleration).
    needs_response_regressor: bool = False
    kind = NO_TUNING
    #: The key of the result's metadata that gets :meth:`summary` (None: no summary).
    summary_key: str | None = None

    def __init__(self):
        self.settings = record(TUNING)
        self.settings[0]["kind"] = self.kind
        self._allocate(0, 0)

    def reset(self, theta0: np.ndarray, n: int | None = None) -> None:
        """Start a run from the initial estimate ``theta0`` (``n`` joints: the size of
        the work arrays; default: as before)."""
        theta0 = np.asarray(theta0, dtype=float)
        self._start(theta0)
        self._allocate(self.joints.size if n is None else n, theta0.size)

    def _start(self, theta0: np.ndarray) -> None:
        """The law's own preparation from Θ^_0 (nothing by default)."""

    def _allocate(self, n: int, dim: int) -> None:
        """``parameters`` (dim,) :data:`TUNING_PARAMETER`, ``joints`` (n,)
        :data:`TUNING_JOINT` and ``Gamma_inv``."""
        self.parameters = np.zeros(dim, dtype=TUNING_PARAMETER)
        self.parameters["scale"] = 1.0
        self.joints = np.zeros(n, dtype=TUNING_JOINT)
        self.Gamma_inv = np.zeros((0, 0))
        #: The composite law's arrays by name (empty for the other laws).
        self.composite = composite_arrays(n, 0, 0)
        #: The geometric law's memory by name (empty without one).
        self.memory = memory_arrays(n, 0, 0)

    @property
    def kernel_data(self) -> TuningArrays:
        """A :data:`TuningArrays` of the current arrays: the ``tuning`` of
        :func:`tuning_rate`."""
        return _new_arrays(*struct_values(TuningArrays, {
            "parameters": self.parameters, "joints": self.joints, "Gamma_inv": self.Gamma_inv,
            "composite": composite_struct(self.composite),
            "memory": _new_memory(*struct_values(GeometricMemory, self.memory))}))

    def step(self, theta, *, Y, S, Z, tau) -> np.ndarray:
        """The law's rate for this cycle, shape (dim,): ``dΘ^/dt`` of the geometric
        (``Z`` and ``tau``, the torque the plant received) and the Lyapunov law
        (``Y`` and ``S``); for the natural law the gradient ``Yᵀ S``, not a rate
        (its step is :func:`~.parametrization.natural_step`)."""
        if self.memory["SZ"].shape[0]:
            raise TypeError("the geometric law's memory of data (history > 0) needs the "
                            "control period of every cycle: run it in a RobotController "
                            "(modified-slotine-li), not through TuningLaw.step")
        theta = as_array(theta)
        R = np.array(Z if self.needs_response_regressor else Y, dtype=float)  # overwritten
        n = R.shape[0]
        if self.joints.shape != (n,) or self.parameters.shape != theta.shape:
            self._allocate(n, theta.size)
        zeros = np.zeros(n)
        tuning_rate(self.settings, self.kernel_data, R, zeros if S is None else as_array(S),
                    zeros if tau is None else as_array(tau), theta)
        return self.parameters["rate"].copy()


def no_tuning(n: int, dim: int) -> TuningLaw:
    """The placeholder law of a controller without tuning (its kernel data only)."""
    law = TuningLaw()
    law.reset(np.zeros(dim), n)
    return law


def gram_schmidt_step(Z: np.ndarray, b: np.ndarray, epsilon: float = EPSILON) -> np.ndarray:
    """:func:`gram_schmidt_projection` of ``Z`` (n, p) and ``b`` (n,) (copies), shape (p,)."""
    Z = np.array(Z, dtype=float)
    b = np.array(b, dtype=float)
    out = np.empty(Z.shape[1])
    gram_schmidt_projection(Z, b, float(epsilon), np.empty(Z.shape[0]), out)
    return out


class LyapunovTuning(TuningLaw):
    """Classic ASLRC (paper 2.1): ``dΘ^/dt = Γ⁻¹ Yᵀ(q, dq, v, dv) S``.

    ``Gamma``: scalar, per-parameter vector or positive-definite matrix.
    """

    kind = LYAPUNOV

    def __init__(self, Gamma=LYAPUNOV_DECLARATION.defaults["Gamma"]):
        if np.ndim(Gamma) == 0:
            LYAPUNOV_DECLARATION.check({"Gamma": Gamma})
        self.Gamma = Gamma
        super().__init__()

    def _allocate(self, n: int, dim: int) -> None:
        super()._allocate(n, dim)
        if dim:
            self.Gamma_inv = np.linalg.inv(gain_matrix(
                self.Gamma, dim, "Gamma", entries="one per parameter of the space"))


class GeometricTuning(TuningLaw):
    """Modified Slotine-Li tuning (paper 2.2): Gram-Schmidt projections of
    ``b = Q − Z(q, dq, ddq_n) Θ^_n`` with rate ``alpha`` [1/s].

    With ``scaling`` (docs/method.md §8 [choice]) the rule runs in coordinates
    ``Θ = diag(s) p``: ``Z diag(s)`` in the Gram-Schmidt and the step times
    ``diag(s)``; ``s = |Θ^_0|`` (entries that are zero count as 1) unless
    ``scale`` gives ``s``. A controller in the log-cholesky coordinates refuses
    ``scaling`` (``|η^_0|`` is no scale of them, docs/method.md §16).

    With ``history > 0`` it keeps a memory of data (docs/method.md §8): every
    ``select_every`` cycles the current sample ``(Z, Q)`` is offered to a stack of
    ``history`` samples (:func:`memory_offer`, the composite law's selection) and
    the stack is projected (:func:`memory_step`). It runs inside a
    :class:`~.adaptive.RobotController` (the step needs the control period), in
    every space (in the log-cholesky coordinates the kept rows are pulled back
    at the current estimate, :meth:`set_sample_width`).
    """

    needs_response_regressor = True
    kind = GEOMETRIC

    def __init__(
        self,
        alpha: float = GEOMETRIC_DECLARATION.defaults["alpha"],
        epsilon: float = EPSILON,
        scaling: bool = GEOMETRIC_DECLARATION.defaults["scaling"],
        scale: np.ndarray | None = None,
        history: int = GEOMETRIC_DECLARATION.defaults["history"],
        select_every: int = GEOMETRIC_DECLARATION.defaults["select_every"],
    ):
        self.scale: np.ndarray | None = None
        self.history = 0
        self._sample_width: int | None = None
        super().__init__()
        values = GEOMETRIC_DECLARATION.check({"alpha": alpha, "epsilon": epsilon,
                                              "scaling": bool(scaling) or scale is not None,
                                              "history": history,
                                              "select_every": select_every})
        self.alpha = float(values["alpha"])
        self.epsilon = float(values["epsilon"])
        self.scaling = values["scaling"]
        self.history = int(values["history"])
        self.select_every = int(values["select_every"])
        self._given_scale = None if scale is None else np.asarray(scale, dtype=float)
        s = self.settings[0]
        s["alpha"], s["epsilon"], s["scaling"] = self.alpha, self.epsilon, self.scaling
        s["history"], s["select_every"] = self.history, self.select_every

    @property
    def summary_key(self) -> str | None:
        """``"geometric_memory"`` with a memory (None without: nothing to report)."""
        return "geometric_memory" if self.history else None

    def summary(self) -> dict:
        """What the run did to the memory (for the result's metadata): the state
        record's values, ``history`` and ``stack_full_rank`` (False: the memory has not
        reached full rank, :data:`FULL_RANK`)."""
        state = self.memory["state"][0]
        out = {f.name: state[f.name].item() for f in GEOMETRIC_DECLARATION.state}
        out["history"] = self.history
        out["stack_full_rank"] = memory_full_rank(
            self.memory["A"], out["count"] * self.memory["SZ"].shape[1], out["stack_min"])
        return out

    def _start(self, theta0: np.ndarray) -> None:
        if not self.scaling:
            self.scale = None
            return
        s = np.abs(theta0) if self._given_scale is None else np.abs(self._given_scale)
        if s.shape != theta0.shape:
            raise ValueError(f"scale needs {theta0.size} entries, got {s.size}")
        self.scale = np.where(s > 0.0, s, 1.0)

    def _allocate(self, n: int, dim: int) -> None:
        super()._allocate(n, dim)
        if self.scale is not None and self.scale.size == dim:
            self.parameters["scale"] = self.scale
        if dim and self.history:
            width = dim if self._sample_width is None else self._sample_width
            self.memory = memory_arrays(n, width, self.history, dim)

    def set_sample_width(self, width: int | None) -> None:
        """The width of the memory's kept rows ``Z`` (the space's dim) for the next
        :meth:`reset`, when the law's coordinates are others (log-cholesky: ``Z ∂π/∂η``
        is pulled back from the kept ``Z``); None: the coordinates' own."""
        self._sample_width = width


class NaturalTuning(TuningLaw):
    """The natural adaptation law (Lee, Kwon, Park, IROS 2018; docs/method.md §16):
    the Slotine-Li gradient ``g = Yᵀ(q, dq, v, dv) S`` preconditioned per link by
    the inverse Hessian of the log-det divergence of its pseudo-inertia,
    ``dĴ_i/dt = (1/γ_i) Ĵ_i W_i(g) Ĵ_i``, stepped by
    :func:`~.parametrization.natural_step`.

    ``gamma`` [J: ``γ D`` is an energy, the log-det divergence ``D`` is
    dimensionless]: a positive scalar or one per link
    with a mass; ``Gamma``: the ordinary Lyapunov gain of the columns outside
    every link (the joint columns of docs/method.md §15 on the log-cholesky
    space: armature, friction, offsets), ``Θ_k += δt g_k / Γ_k``: a positive
    scalar, one positive value per free column, or a diagonal positive-definite
    matrix (the free columns step one by one: a matrix with off-diagonal
    entries is refused).
    """

    kind = NATURAL

    def __init__(self, gamma=NATURAL_DECLARATION.defaults["gamma"],
                 Gamma=NATURAL_DECLARATION.defaults["Gamma"]):
        gamma_array = np.asarray(gamma, dtype=float)
        if gamma_array.ndim > 1 or not np.all(np.isfinite(gamma_array)) or \
                not np.all(gamma_array > 0.0):
            raise ValueError(f"gamma must be a positive number or one positive number per "
                             f"link, got {gamma!r}")
        Gamma_array = np.asarray(Gamma, dtype=float)
        if Gamma_array.ndim == 0:
            NATURAL_DECLARATION.check({"Gamma": Gamma})
        elif Gamma_array.ndim == 1 and not (np.all(np.isfinite(Gamma_array))
                                            and np.all(Gamma_array > 0.0)):
            raise GainError(f"Gamma of the natural law's free columns must be positive "
                            f"(one positive value per free column), got {Gamma!r}")
        self.gamma = gamma_array
        self.Gamma = Gamma
        super().__init__()

    def link_gains(self, links: int) -> np.ndarray:
        """``1/γ_i`` for ``links`` links, shape (links,)."""
        gamma = self.gamma
        if gamma.ndim == 1 and gamma.size != links:
            raise ValueError(f"gamma has {gamma.size} values, the space has {links} links "
                             "with a mass: give one per link or a scalar")
        return 1.0 / np.broadcast_to(gamma, (links,)).astype(float)

    def free_gains(self, free: int) -> np.ndarray:
        """``1/Γ_k`` of the ``free`` columns outside every link, shape (free,)."""
        if free == 0 and np.ndim(self.Gamma) == 0:
            return np.zeros(0)
        M = gain_matrix(self.Gamma, free, "Gamma",
                        entries="one per free column of the space: its joint columns")
        d = diagonal_or_none(M)
        if d is None:
            raise GainError(
                "Gamma of the natural law must be a scalar, one value per free column or a "
                "diagonal matrix: its free columns (armature, friction) step one by one, "
                "Θ_k += δt g_k / Γ_k; give the diagonal")
        return 1.0 / d


class CompositeTuning(TuningLaw):
    """The composite law (Slotine and Li 1989, with the memory of data of Chowdhary and
    Johnson 2011; docs/method.md §18):

        dΘ^/dt = P (tracking · Yᵀ S + Wᵀ (τ_f − W Θ^) + Σ_j W_jᵀ (τ_f,j − W_j Θ^)),
        dP/dt = β P − P Wᵀ W P,  β = β0 (1 − ‖P‖ / k0),

    ``W, τ_f`` the filtered prediction sample of :mod:`.prediction` (no acceleration),
    ``(W_j, τ_f,j)`` the memory of :mod:`.data_stack`. Settings: those of
    :data:`COMPOSITE_DECLARATION` as keywords. It runs inside a
    :class:`~.adaptive.RobotController` (the prediction needs the space's blocks,
    which the controller hands over with :meth:`attach`).
    """

    kind = COMPOSITE
    summary_key = "composite"

    def __init__(self, **settings):
        values = COMPOSITE_DECLARATION.check(settings)
        if values["gain_bound"] < values["gain_start"]:
            raise GainError(f"composite tuning: gain_bound (k0 = {values['gain_bound']:g}) "
                            f"must be >= gain_start ({values['gain_start']:g}): P(0) would "
                            "start beyond its bound")
        if values["gain_floor"] >= values["gain_start"]:
            raise GainError(f"composite tuning: gain_floor ({values['gain_floor']:g}) must "
                            f"be < gain_start ({values['gain_start']:g})")
        self.values = values
        self._blocks = None
        self._space_dim: int | None = None
        self._base: tuple | None = None
        self._columns: tuple | None = None
        self._scales: np.ndarray | None = None
        super().__init__()
        s = self.settings[0]
        for key in COMPOSITE_DECLARATION.keys:
            s[key] = COMPOSITE_DECLARATION[key].stored(values[key])

    def attach(self, blocks: tuple, space_dim: int | None = None,
               base: tuple | None = None, columns: tuple | None = None,
               scales: np.ndarray | None = None) -> None:
        """The space's prediction block and G-block ``(PreviousT, GT)``
        (:meth:`~adaptive_rfpt.dynamics.RegressorTerms.prediction_arrays`, ``GT``) for
        the next :meth:`reset`; ``space_dim``: the space's parameters (None: those
        of :meth:`reset`'s start); ``base``: ``(K, independent)`` of the space's
        :class:`~adaptive_rfpt.dynamics.BaseSpace` when the start is in other
        coordinates than Θ (the log-Cholesky ones, docs/method.md §16), with
        ``columns = (link_columns, free_columns)`` of the parametrization: ``P`` and
        the memory are then over the base parameters and the rate is mapped to the
        coordinates (§18); ``scales``: the physical scale of each of the gain's
        coordinates (:func:`~adaptive_rfpt.dynamics.parameter_scales.parameter_scales`;
        None: no link structure), the shape of ``P(0)`` with ``gain_shape =
        "physical"``."""
        self._blocks = blocks
        self._space_dim = None if space_dim is None else int(space_dim)
        self._base = base
        self._columns = columns
        self._scales = None if scales is None else np.asarray(scales, dtype=float)

    def _allocate(self, n: int, dim: int) -> None:
        super()._allocate(n, dim)
        if dim:
            space_dim = dim if self._space_dim is None else self._space_dim
            pulled = self._base is not None
            shape = None
            kind = self.values["gain_shape"]
            if kind == "physical" or (kind == "auto" and not pulled):
                # P is (m, m): m = dim in Θ itself, the base parameters in log-cholesky
                shape = gain_shape(self._scales, len(self._base[1]) if pulled else dim)
            self.composite = composite_arrays(
                n, space_dim, int(self.values["history"]), self._blocks,
                float(self.values["gain_start"]), dim if pulled else None, self._base,
                self._columns, shape)

    def step(self, theta, *, Y, S, Z, tau) -> np.ndarray:
        raise TypeError("the composite law needs the space's prediction blocks of every "
                        "cycle: run it in a RobotController (composite-slotine-li), not "
                        "through TuningLaw.step")

    def summary(self) -> dict:
        """What the run did to the gain and the memory (for the result's metadata):
        the state record's values, ``gain_norm`` (‖P‖ = tr P / dim), ``history``, and
        ``stack_full_rank`` (False: the memory never reached full rank)."""
        state = self.composite["state"][0]
        out = {f.name: state[f.name].item() for f in COMPOSITE_DECLARATION.state}
        P = self.composite["P"]
        out["gain_norm"] = float(gain_norm(P)) if P.size else 0.0
        out["gain_finite"] = bool(np.all(np.isfinite(P)))
        out["history"] = int(self.values["history"])
        out["stack_full_rank"] = bool(out["stack_min"] > 0.0)
        return out
