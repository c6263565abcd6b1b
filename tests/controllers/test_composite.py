"""The composite law (docs/method.md §18): the prediction's identity, the gain, the memory
of data, convergence, and its settings."""

from __future__ import annotations

import numpy as np
import pytest

from adaptive_rfpt.controllers import CompositeTuning, GainError, make_controller
from adaptive_rfpt.controllers.data_stack import stack_offer, stack_step
from adaptive_rfpt.controllers.least_squares_gain import gain_floor, gain_update
from adaptive_rfpt.dynamics import make_parameter_space
from adaptive_rfpt.dynamics.symmetric_matrices import smallest_eigenvalue
from adaptive_rfpt.kernels import NUMBA_ENABLED
from adaptive_rfpt.scenarios import Scenario, ScenarioError, get_scenario
from adaptive_rfpt.simulation import ClosedLoop, CycleLog

COMPOSITE = "composite-slotine-li-rfpt"


def _scenario(name: str, controller: str = COMPOSITE, **gains):
    sc = get_scenario(name)
    return sc.replace(controller=controller, gains={**sc.gains, **gains})


def _loop(built, trajectory=None, integrator=None):
    sc = built.scenario
    loop = ClosedLoop(built.plant, built.controller, trajectory or built.trajectory, dt=sc.dt,
                      integrator=integrator or sc.integrator, theta_true=built.theta_true)
    loop.reset(built.q0, built.dq0)
    return loop


@pytest.mark.parametrize("name, integrator", [("ur5", "euler"),
                                              ("ur5", "semi-implicit-euler"),
                                              ("paper-nominal", "euler")])
def test_the_filtered_torque_is_the_prediction_of_the_true_parameters(name, integrator):
    """τ_f = W Θ on the true plant (no friction), from the first sample on, to rounding:
    the discrete momentum form is exact for a plant whose velocity steps by δt ddq."""
    built = _scenario(name).replace(duration=0.05).build()
    loop = _loop(built, integrator=integrator)
    arrays = built.controller.tuning.composite
    theta = built.theta_true
    worst, largest = 0.0, 0.0
    for _ in range(300):
        loop.step()
        tau_f, W = arrays["tau_f"], arrays["W"]
        worst = max(worst, float(np.abs(tau_f - W @ theta).max()))
        largest = max(largest, float(np.abs(tau_f).max()))
    assert largest > 1e-3  # the filter has seen the torque
    assert worst <= 1e-9 * largest


def test_the_sample_is_the_filtered_discrete_momentum_form():
    """The one regressor call at the previous state with the velocity's forward difference
    gives the momentum form's sample, ((1 − a)/δt)(Y_H,k − F[Y_H]_{k−1}) + F[N_{k−1} − D_k],
    computed here from the space's regressor (docs/method.md §18), to rounding."""
    built = _scenario("ur5").replace(duration=0.05).build()
    loop = _loop(built)
    arrays, space = built.controller.tuning.composite, built.controller.space
    a = np.exp(-built.controller.tuning.values["bandwidth"] * built.scenario.dt)
    b, dt, zero = 1.0 - a, built.scenario.dt, np.zeros(6)

    def momentum(q, dq):
        return space.regressor(q, zero, dq) - space.regressor(q, zero, zero)

    worst, largest = 0.0, 0.0
    q_prev = N_prev = WH = WN = None  # the previous cycle's, kept by the loop
    for k in range(200):
        loop.step()
        q, dq = arrays["q_prev"].copy(), arrays["dq_prev"].copy()  # this cycle's, kept
        if k == 0:
            WH, WN, W = momentum(q, dq), np.zeros((6, space.dim)), np.zeros((6, space.dim))
        else:
            D = momentum(q, dq) - momentum(q_prev, dq)
            WN = a * WN + b * (N_prev - D / dt)
            W = (b / dt) * (momentum(q, dq) - WH) + WN
            WH = a * WH + b * momentum(q, dq)
        N_prev, q_prev = space.regressor(q, dq, zero), q
        worst = max(worst, float(np.abs(W - arrays["W"]).max()))
        largest = max(largest, float(np.abs(W).max()))
    assert largest > 1.0
    assert worst <= 1e-11 * largest  # measured 2.4e-13 over 400 cycles


def test_the_gain_step_is_the_information_form_and_stays_symmetric_positive_definite():
    rng = np.random.default_rng(3)
    dim, n, dt = 9, 3, 1e-3
    A = rng.normal(size=(dim, dim))
    P = A @ A.T + 0.1 * np.eye(dim)
    K, M, L, X = np.zeros((n, dim)), np.zeros((n, n)), np.zeros((n, n)), np.zeros((n, dim))
    work = np.zeros(dim)
    forgetting, bound = 2.0, 50.0
    for step in range(200):
        W = rng.normal(size=(n, dim)) * 5.0
        if step % 2:  # a regressor's zeros off a joint's subtree (skipped by the kernel)
            W *= rng.random((n, dim)) < 0.3
        beta = forgetting * max(0.0, 1.0 - np.trace(P) / dim / bound)
        expected = np.linalg.inv((1.0 - beta * dt) * np.linalg.inv(P) + dt * W.T @ W)
        assert gain_update(P, W, dt, forgetting, bound, K, M, L, X, work)
        np.testing.assert_allclose(P, expected, rtol=1e-7, atol=1e-9 * np.abs(P).max())
        np.testing.assert_array_equal(P, P.T)
        assert np.linalg.eigvalsh(P).min() > 0.0
    W[0, 0] = np.nan
    before = P.copy()
    assert not gain_update(P, W, dt, forgetting, bound, K, M, L, X, work)
    np.testing.assert_array_equal(P, before)


def test_the_floor_lifts_the_smallest_eigenvalue():
    rng = np.random.default_rng(4)
    Q, _ = np.linalg.qr(rng.normal(size=(6, 6)))
    P = Q @ np.diag([1e-6, 1e-3, 0.1, 1.0, 2.0, 5.0]) @ Q.T
    lam = smallest_eigenvalue(P, np.zeros((6, 6)))
    np.testing.assert_allclose(lam, 1e-6, rtol=1e-6)
    np.testing.assert_allclose(smallest_eigenvalue(np.diag([1.0, 0.0, 2.0]), np.zeros((3, 3))),
                               0.0, atol=1e-13)
    gain_floor(P, 1e-2, np.zeros((6, 6)), np.zeros(6))
    np.testing.assert_allclose(np.linalg.eigvalsh(P), [1e-2, 1e-2 + 1e-3 - 1e-6,
                                                      0.1 + 1e-2 - 1e-6, 1.0 + 1e-2 - 1e-6,
                                                      2.0 + 1e-2 - 1e-6, 5.0 + 1e-2 - 1e-6],
                               rtol=1e-6)


def test_the_memory_keeps_the_samples_that_raise_its_smallest_eigenvalue():
    rng = np.random.default_rng(5)
    h, n, dim = 3, 2, 4
    SW, Stau = np.zeros((h, n, dim)), np.zeros((h, n))
    A, b = np.zeros((dim, dim)), np.zeros(dim)
    work = (np.zeros((dim, dim)), np.zeros((dim, dim)), np.zeros(dim))
    count, lam = 0, 0.0
    theta = rng.normal(size=dim)
    for _ in range(3):
        W = rng.normal(size=(n, dim))
        count, lam, kept = stack_offer(SW, Stau, count, A, b, W, W @ theta, *work, lam)
        assert kept
    assert count == 3 and lam > 0.0
    np.testing.assert_allclose(A, sum(w.T @ w for w in SW), rtol=1e-12)
    np.testing.assert_allclose(b, sum(w.T @ t for w, t in zip(SW, Stau, strict=True)),
                               rtol=1e-12)
    np.testing.assert_allclose(lam, np.linalg.eigvalsh(A).min(), rtol=1e-6)
    # A sample of one direction only cannot raise λ_min when replacing a rich one...
    weak = np.zeros((n, dim))
    weak[0, 0] = 1e-3
    count, lam2, kept = stack_offer(SW, Stau, count, A, b, weak, weak @ theta, *work, lam)
    assert not kept and lam2 == lam
    # ...a strong one does, and the sums follow the replacement.
    strong = 10.0 * rng.normal(size=(n, dim))
    count, lam3, kept = stack_offer(SW, Stau, count, A, b, strong, strong @ theta, *work, lam)
    assert kept and lam3 > lam
    np.testing.assert_allclose(A, sum(w.T @ w for w in SW), rtol=1e-10)
    # The implicit step: (1 + h P A) Δ = h P (b − A Θ^), towards Θ (b = A Θ).
    P = np.diag([1e3, 2.0, 0.5, 1e-2])
    guess = np.zeros(dim)
    out = np.zeros(dim)
    assert stack_step(P, A, b, guess, 0.1, *(np.zeros((dim, dim)) for _ in range(3)),
                      np.zeros(dim), out)
    expected = np.linalg.solve(np.eye(dim) + 0.1 * P @ A, 0.1 * P @ (b - A @ guess))
    np.testing.assert_allclose(out, expected, rtol=1e-9)


def test_the_gain_stays_within_its_bounds_in_a_run():
    built = _scenario("ur5", gain_start=1e3, gain_bound=2e3, gain_floor=1e-3,
                      gain_check=1, forgetting=5.0).replace(duration=0.3).build()
    loop = _loop(built)
    arrays = built.controller.tuning.composite
    dim = built.controller.space.dim
    for k in range(3000):
        loop.step()
        if k % 100 == 0:
            P = arrays["P"]
            eig = np.linalg.eigvalsh(P)
            np.testing.assert_array_equal(P, P.T)
            assert eig.min() >= 0.99e-3  # the floor of an inverse-iteration estimate
            assert np.trace(P) / dim <= 2e3 * (1 + 1e-9)
    summary = built.controller.tuning.summary()
    assert summary["gain_failures"] == 0 and summary["gain_finite"]


@pytest.mark.slow
@pytest.mark.parametrize("robot", ["ur5", "panda"])
def test_the_arms_learn_their_base_parameters(robot):
    """The built-ins with composite-slotine-li-rfpt: ≤ 1 % at 2 s (measured: ur5 8e-8,
    panda 1e-4), tracking no worse than the modified law (ur5: 4.95e-4 rad)."""
    result = _scenario(robot).replace(duration=2.0).build().run()
    assert result.status == "completed"
    error = result.parameter_error()
    assert error[np.searchsorted(result.t, 2.0 - 1e-9) - 1] <= 1e-2
    assert np.abs(result.e[result.t >= 1.0]).max() <= 4.95e-4
    composite = result.metadata["composite"]
    assert composite["stack_full_rank"] and composite["gain_failures"] == 0


class _ExciteThenHold:
    """``q_i = q0_i + Σ_m a sin³(k_im π t / T)`` until ``T``, then ``q0`` held: position,
    velocity and acceleration continuous (``sin³`` and its two derivatives vanish at
    the multiples of π)."""

    def __init__(self, q0, T, amplitude=0.15):
        self.q0, self.T, self.a = np.asarray(q0, dtype=float), T, amplitude
        n = self.q0.size
        self.k = np.array([[1 + i, 3 + 2 * i] for i in range(n)], dtype=float)
        self.n = n

    def __call__(self, t):
        if t >= self.T:
            return self.q0.copy(), np.zeros(self.n), np.zeros(self.n)
        w = self.k * np.pi / self.T
        s, c = np.sin(w * t), np.cos(w * t)
        q = self.q0 + self.a * (s ** 3).sum(axis=1)
        dq = self.a * (3 * s ** 2 * c * w).sum(axis=1)
        ddq = self.a * (3 * w ** 2 * (2 * s * c ** 2 - s ** 3)).sum(axis=1)
        return q, dq, ddq


@pytest.mark.slow
def test_the_memory_keeps_learning_when_the_motion_stops():
    """A gentle excitation for 0.4 s, then 1.1 s still, with a cautious gain (P(0) = 1e3,
    the prior still weighs at the stop): with the memory Θ^ keeps converging (measured
    0.12 at the stop, 1e-8 at 1.5 s); without it Θ^ stays where the excitation left it
    (measured 0.158 and 0.155)."""
    errors = {}
    for history in (16, 0):
        built = _scenario("ur5", history=history, select_every=20, gain_start=1e3,
                          gain_bound=1e6, forgetting=5.0).replace(duration=1.5).build()
        q0 = built.trajectory(0.0)[0]
        loop = _loop(built, _ExciteThenHold(q0, 0.4, amplitude=0.02))
        theta = built.theta_true
        log = CycleLog(15000, 100, 6, theta.size)
        loop.run(4000, log)
        at_stop = np.linalg.norm(built.controller.theta - theta) / np.linalg.norm(theta)
        loop.run(11000, log)
        at_end = np.linalg.norm(built.controller.theta - theta) / np.linalg.norm(theta)
        errors[history] = (at_stop, at_end, built.controller.tuning.summary())
    at_stop, at_end, summary = errors[16]
    assert summary["stack_full_rank"]
    assert at_stop > 1e-2  # the excitation alone has not done it...
    assert at_end <= 1e-6  # ...the memory has, while the robot held still
    at_stop0, at_end0, summary0 = errors[0]
    assert not summary0["stack_full_rank"]
    assert at_stop0 > 1e-2 and at_end0 >= 0.5 * at_stop0


@pytest.mark.parametrize("settings, match", [
    ({"history": -1}, r"composite tuning\.history: must be >= 0"),
    ({"forgetting": -1.0}, r"composite tuning\.forgetting: must be >= 0"),
    ({"bandwidth": 0.0}, r"composite tuning\.bandwidth: must be > 0"),
    ({"gain_bound": 1.0, "gain_start": 10.0}, r"gain_bound .* must be >= gain_start"),
    ({"gain_floor": 10.0, "gain_start": 1.0}, r"gain_floor .* must be < gain_start"),
    ({"select_every": 0}, r"composite tuning\.select_every: must be >= 1"),
    ({"gain_shape": "uniform"}, r"composite tuning\.gain_shape: is 'uniform': choose one "
                                r"of .*auto.*physical.*identity"),
])
@pytest.mark.parametrize("space_name", ["base", "log-cholesky"])
def test_bad_settings_are_refused(settings, match, space_name, ur5_dyn):
    space = make_parameter_space(space_name, ur5_dyn)
    with pytest.raises(GainError, match=match):
        make_controller("composite-slotine-li", space, space.true_parameters(), **settings)
    with pytest.raises(GainError, match=match):
        CompositeTuning(**settings)


@pytest.mark.parametrize("gains, match", [
    ({"history": -2}, r"gains\.history: must be >= 0, got -2"),
    ({"forgetting": -0.5}, r"gains\.forgetting: must be >= 0 \[1/s\]"),
    ({"gain_bound": 0.0}, r"gains\.gain_bound: must be > 0"),
])
def test_scenario_keys_are_checked(gains, match):
    with pytest.raises(ScenarioError, match=match):
        Scenario.from_dict({"name": "x", "controller": COMPOSITE, "gains": gains})


@pytest.mark.parametrize("space_name", ["base", "full", "log-cholesky"])
def test_the_initial_gain_has_the_parameters_physical_scales(space_name, ur5_dyn):
    """P(0) = gain_start · diag(shape) with the physical scales (mean eigenvalue
    gain_start), over the base parameters in the log-cholesky space; 'identity':
    gain_start · I; 'auto' (the default): physical, identity in log-cholesky."""
    from adaptive_rfpt.controllers.least_squares_gain import gain_shape
    from adaptive_rfpt.dynamics import BaseSpace
    from adaptive_rfpt.dynamics.parameter_scales import base_scales, parameter_scales

    space = make_parameter_space(space_name, ur5_dyn)
    scales = parameter_scales(space)
    if space_name == "log-cholesky":
        scales = base_scales(BaseSpace(space).K, scales)
    physical = gain_shape(scales, len(scales))
    assert physical.max() / physical.min() > 1e4  # the ur5's shoulder against its wrist
    for shape in ("auto", "physical", "identity"):
        controller = make_controller(COMPOSITE, space, space.true_parameters(),
                                     gain_start=1e5, gain_shape=shape)
        controller.reset(1e-3)
        P = controller.tuning.composite["P"]
        shaped = shape == "physical" or (shape == "auto" and space_name != "log-cholesky")
        expected = physical if shaped else np.ones(len(physical))
        np.testing.assert_allclose(P, 1e5 * np.diag(expected), rtol=1e-15)
        np.testing.assert_allclose(np.trace(P) / len(P), 1e5, rtol=1e-12)


@pytest.mark.slow
def test_light_fingers_keep_tracking_with_the_physical_initial_gain():
    """alex_psyonic_hands (39 joints, fingers of grams) with the 1.5× model: with
    P(0) = gain_start · I the first samples move the fingers' parameters by 100× their
    size and a ring finger runs off by 4.6 rad within 0.05 s (measured); with the
    physical shape it stays within 4e-3 rad (measured 3.8e-3)."""
    from adaptive_rfpt.scenarios import robot_scenario

    errors = {}
    for shape in ("identity", "physical"):
        sc = robot_scenario("alex_psyonic_hands", duration=0.05, controller=COMPOSITE,
                            model={"mass_scale": 1.5})
        result = sc.replace(gains={**sc.gains, "gain_shape": shape}).build().run()
        errors[shape] = float(np.abs(result.e).max())
    assert errors["identity"] > 1.0
    assert errors["physical"] < 1e-2


def test_without_memory_the_summary_says_it_never_had_full_rank():
    built = _scenario("ur5", history=0).replace(duration=0.01).build()
    result = built.run()
    composite = result.metadata["composite"]
    assert composite["history"] == 0 and not composite["stack_full_rank"]
    assert composite["cycle"] == 100
    assert np.all(np.isfinite(result.theta_hat))


def _log_cholesky_step_case(ur5_dyn, shift: float):
    """A log-Cholesky composite controller on the ur5 (start 1.3x the plant), its
    arrays with the base law's estimate ``theta_b = K Θ^ + shift · K Θ``, and the
    Jacobian of ``Θ`` over the coordinates, (dim, c)."""
    from adaptive_rfpt.controllers.tuning import composite_arrays
    from adaptive_rfpt.dynamics import BaseSpace
    from adaptive_rfpt.dynamics.log_cholesky import log_cholesky_jacobian

    space = make_parameter_space("log-cholesky", ur5_dyn)
    controller = make_controller("composite-slotine-li", space, 1.3 * space.true_parameters())
    controller.reset(1e-3)
    param = controller.parametrization
    theta = controller.theta.copy()
    base = BaseSpace(space)
    K = base.K
    columns = (param.link_columns, param.free_columns)
    values = composite_arrays(6, space.dim, 0, coordinates=param.eta.size,
                              base=(K, base.independent), columns=columns)
    values["theta_b"][:] = K @ theta + shift * (K @ space.true_parameters())
    values["eta0"][:] = param.eta.reshape(-1)
    jac = np.empty((param.eta.shape[0], 10, 10))
    log_cholesky_jacobian(param.eta, jac)
    J = np.zeros((space.dim, param.eta.size))
    for i, column in enumerate(param.link_columns):
        J[column:column + 10, 10 * i:10 * i + 10] = jac[i]
    return param, theta, K, values, J


def test_the_log_cholesky_step_is_the_damped_least_squares_step_towards_the_base_law(ur5_dyn):
    """In the log-Cholesky coordinates ``η`` steps towards the base law's estimate
    ``Θ^_b``: ``δη = Gᵀ (G Gᵀ + μ D)⁻¹ (Θ^_b − K π(η))``, ``G = K ∂π/∂η`` (checked
    against the Jacobian), ``D = diag(G Gᵀ)``; a small gap is closed to second order."""
    from adaptive_rfpt.controllers.tuning import (
        MAP_DAMPING,
        base_step_in_coordinates,
        composite_struct,
    )
    from adaptive_rfpt.dynamics.log_cholesky import log_cholesky_parameters

    param, theta, K, values, J = _log_cholesky_step_case(ur5_dyn, 1e-6)
    dt = 1e-3
    rate = np.zeros(param.eta.size)
    assert base_step_in_coordinates(param.kernel_data, composite_struct(values), theta, dt,
                                    rate)
    G = K @ J
    gap = values["theta_b"] - K @ theta
    GG = G @ G.T
    expected = G.T @ np.linalg.solve(GG + MAP_DAMPING * np.diag(np.diag(GG)), gap)
    np.testing.assert_allclose(dt * rate, expected, rtol=1e-6,
                               atol=1e-9 * np.abs(expected).max())
    state = values["state"][0]
    assert state["map_refused"] == 0 and state["map_damping"] == MAP_DAMPING
    phi = np.empty_like(param.eta)
    log_cholesky_parameters(param.eta + dt * rate.reshape(param.eta.shape), phi)
    stepped = theta.copy()
    for i, column in enumerate(param.link_columns):
        stepped[column:column + 10] = phi[i]
    remaining = np.linalg.norm(values["theta_b"] - K @ stepped)
    assert remaining <= 1e-5 * np.linalg.norm(gap)  # measured 3.9e-7


def test_the_log_cholesky_step_holds_the_log_entries_above_their_bound(ur5_dyn):
    """A base estimate that asks for lighter links (a gap of −50 %) moves no log entry
    (α, d_1..d_3) below its start minus MAP_LOG_RANGE, nor any link coordinate by more
    than MAP_RADIUS, and the step still reduces the gap."""
    from adaptive_rfpt.controllers.tuning import (
        MAP_LOG_RANGE,
        MAP_RADIUS,
        base_step_in_coordinates,
        composite_struct,
    )

    param, theta, K, values, J = _log_cholesky_step_case(ur5_dyn, -0.5)
    eta = param.eta.copy()
    values["eta0"][:] = (eta + MAP_LOG_RANGE - 0.01).reshape(-1)  # bounds 0.01 below η
    dt = 1e-3
    rate = np.zeros(param.eta.size)
    assert base_step_in_coordinates(param.kernel_data, composite_struct(values), theta, dt,
                                    rate)
    step = (dt * rate).reshape(eta.shape)
    assert np.abs(step).max() > 1e-3  # it moved
    assert np.abs(step).max() <= MAP_RADIUS * (1 + 1e-12)
    assert np.all(step[:, :4] >= -0.01 - 1e-12)
    assert values["state"][0]["map_refused"] == 0  # the gap fell


def test_the_log_cholesky_run_keeps_every_link_physical_and_learns():
    """ur5 built-in in the log-cholesky space: every link's J(φ^_i) ≻ 0 at every logged
    row and the base-parameter error falls from 50 % (1.5x model) to below 0.2 % in
    1 s (measured 0.069 %; the law of P in η reached 0.47 %); the gain and the memory
    are over the base parameters (36), η has 60 coordinates."""
    from adaptive_rfpt.dynamics import BaseSpace
    from adaptive_rfpt.dynamics.pseudo_inertia import pseudo_inertia_of_link

    sc = _scenario("ur5").replace(duration=1.0, parameter_space="log-cholesky")
    built = sc.build()
    result = built.run()
    assert result.status == "completed"
    assert built.controller.space_kind() == "log-cholesky"
    assert built.controller.parametrization.eta.size == 60
    blocks = built.controller.space.physical_blocks()
    J = np.zeros((4, 4))
    smallest = np.inf
    for row in result.theta_hat:
        for column in blocks.link_columns:
            pseudo_inertia_of_link(row[column:column + 10], J)
            smallest = min(smallest, np.linalg.eigvalsh(J)[0])
    assert smallest > 0.0
    assert result.metadata["physical_consistency"]["links_consistent"] is True
    K = BaseSpace(built.controller.space).K
    true = K @ result.theta_true
    error = np.linalg.norm((result.theta_hat - result.theta_true) @ K.T, axis=1) / \
        np.linalg.norm(true)
    assert error[0] > 0.45
    assert error[-1] <= 2e-3
    composite = result.metadata["composite"]
    assert composite["gain_failures"] == 0 and composite["step_failures"] == 0
    assert composite["map_failures"] == 0
    arrays = built.controller.tuning.composite
    assert arrays["P"].shape == (K.shape[0], K.shape[0])
    assert composite["count"] == 16 and composite["gain_finite"]
    # the memory's sums are in the base coordinates (K.shape[0] < 60), where λ_min(A)
    # says whether the memory determines Θ_b
    assert K.shape[0] < 60 and arrays["A"].shape == (K.shape[0], K.shape[0])
    assert composite["stack_full_rank"]
    eig = np.linalg.eigvalsh(arrays["A"])  # the bisection resolves λ_min to ~1e-14 λ_max
    np.testing.assert_allclose(composite["stack_min"], eig[0], rtol=1e-3, atol=1e-13 * eig[-1])
    np.testing.assert_allclose(arrays["A"], sum(w.T @ w for w in arrays["SW"]), rtol=1e-9,
                               atol=1e-12 * np.abs(arrays["A"]).max())
    assert np.abs(result.e[result.t >= 0.25]).max() <= 4.95e-4


def test_the_log_cholesky_space_refuses_a_safeguard(ur5_dyn):
    from adaptive_rfpt.controllers import InertiaSafeguard

    space = make_parameter_space("log-cholesky", ur5_dyn)
    controller = make_controller("composite-slotine-li", space, space.true_parameters())
    controller.safeguard = InertiaSafeguard()
    with pytest.raises(ValueError, match="no inertia safeguard in the log-cholesky"):
        controller.reset(1e-3)


_PLAIN_SCRIPT = """
import sys
import numpy as np
from adaptive_rfpt import kernels
from adaptive_rfpt.scenarios import get_scenario
robot, min_speed = sys.argv[5], float(sys.argv[6])
space = sys.argv[2] if min_speed == 0.0 else {"kind": sys.argv[2], "viscous": ["elbow_joint"],
                                              "coulomb": ["elbow_joint"]}
sc = get_scenario(robot)
sc = sc.replace(controller="composite-slotine-li-rfpt", duration=float(sys.argv[3]),
                parameter_space=space,
                gains={**sc.gains, "select_every": int(sys.argv[4]), "gain_check": 7,
                       "friction_min_speed": min_speed})
result = sc.build().run()
np.savez(sys.argv[1], theta=result.theta_hat, tau=result.tau,
         numba=np.array([kernels.NUMBA_ENABLED]))
"""


@pytest.mark.skipif(not NUMBA_ENABLED, reason="numba is not installed or switched off")
@pytest.mark.parametrize("space, duration, every, robot, min_speed", [
    ("base", 0.006, 5, "ur5", 0.0), ("log-cholesky", 0.003, 10, "ur5", 0.0),
    ("base", 0.004, 5, "ur5-lugre", 0.1)])
def test_the_compiled_law_equals_plain_python_bit_for_bit(tmp_path, space, duration, every,
                                                          robot, min_speed):
    """The one implementation: the compiled cycle and the plain-Python run of the same
    kernels (the memory offered every 5 cycles (base) or 10 (log-cholesky, its
    linearised step), the floor checked every 7; on ur5-lugre with friction columns at
    the elbow, its slow rows left out, docs/method.md §18)."""
    import os
    import subprocess
    import sys
    from pathlib import Path

    from adaptive_rfpt.kernels import NO_NUMBA_ENV

    root = Path(__file__).resolve().parents[2]
    script = tmp_path / "composite_script.py"
    script.write_text(_PLAIN_SCRIPT)
    runs = {}
    for label, extra in (("plain", {NO_NUMBA_ENV: "1"}), ("compiled", {})):
        env = dict(os.environ, **extra)
        env["PYTHONPATH"] = str(root) + os.pathsep + env.get("PYTHONPATH", "")
        subprocess.run([sys.executable, str(script), str(tmp_path / f"{label}.npz"), space,
                        str(duration), str(every), robot, str(min_speed)],
                       env=env, check=True, capture_output=True, text=True)
        runs[label] = dict(np.load(tmp_path / f"{label}.npz"))
    assert runs["compiled"]["numba"][0] and not runs["plain"]["numba"][0]
    assert np.ptp(runs["compiled"]["theta"], axis=0).max() > 0.0  # the estimate moved
    for key in ("theta", "tau"):
        np.testing.assert_array_equal(runs["compiled"][key], runs["plain"][key], err_msg=key)


@pytest.mark.parametrize("name, duration, bound", [("paper-nominal", 0.05, 0.3),
                                                   ("tiago_no_hand", 1.2, 1e-2)])
def test_the_log_cholesky_law_stays_finite_where_a_gain_in_eta_diverged(name, duration, bound):
    """The log-cholesky space of the paper's plant (its hamper a flat disc moved inside
    the cone by 1e-6; 0.05 s) and of tiago_no_hand with a 1.5x model (1.2 s): the law of
    P in η diverged there within 0.6 ms and 1.3 ms; the steps of η towards the base
    law's estimate stay finite, every link physical, and the base-parameter error falls
    from 50 % (measured: 21.5 % at 0.05 s on the paper's plant, whose beam is fixed, and
    4.6e-6 at 1.2 s on tiago, which tracks again after its first 0.5 s: max |e| over
    the last 0.2 s measured 2.4e-3 rad)."""
    from adaptive_rfpt.dynamics import BaseSpace
    from adaptive_rfpt.scenarios import robot_scenario

    changes = dict(controller=COMPOSITE, duration=duration, parameter_space="log-cholesky")
    if name == "tiago_no_hand":
        sc = robot_scenario(name, model={"mass_scale": 1.5}, **changes)
    else:
        sc = get_scenario(name).replace(**changes)
    built = sc.build()
    result = built.run()
    assert result.status == "completed"
    assert np.all(np.isfinite(result.theta_hat)) and np.all(np.isfinite(result.tau))
    assert result.metadata["physical_consistency"]["links_consistent"] is True
    composite = result.metadata["composite"]
    assert composite["map_failures"] == 0 and composite["gain_failures"] == 0
    K = BaseSpace(built.controller.space).K
    true = K @ result.theta_true
    error = np.linalg.norm(K @ (result.theta_hat[-1] - result.theta_true)) / np.linalg.norm(true)
    assert error <= bound
    if name == "tiago_no_hand":
        assert np.abs(result.e[result.t >= duration - 0.2]).max() <= 1e-2
