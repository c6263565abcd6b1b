"""Excitation design: a Fourier-series motion that identifies well (docs/method.md §17).

The motion is the Fourier series of Swevers et al. (1997)
(:func:`~adaptive_rfpt.trajectories.fourier_trajectory`) around the default
excitation's home: per joint ``L`` harmonics of ``base_frequency`` with
coefficients ``a``, ``b`` [rad/s]. The design minimises the condition
number of the column-scaled stacked base regressor (or maximises its
log-determinant) over :attr:`ExcitationSettings.samples` instants of one
period, inside the limits:

- position, velocity, acceleration: the series' own bounds ``Σ_l R/(lω)``,
  ``Σ_l R``, ``Σ_l lω R`` (``R = √(a² + b²)``), which hold at every instant,
  kept below the reach to the position limits minus a margin, a share of the
  URDF's velocity limit and an acceleration limit, by scaling each joint's
  coefficients (every candidate is feasible);
- effort: the nominal model's torque at the samples, at most a share of the
  effort limits, by a penalty.

SciPy's L-BFGS-B (finite-difference gradients) from a few seeded starts.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.optimize import minimize

from ..atomic import write_atomic
from ..dynamics import RigidBodyDynamics, make_parameter_space
from ..dynamics.stacked_regressor import stacked_inverse_dynamics, stacked_regressor
from ..errors import InputError
from ..robots import Robot
from ..trajectories import (
    VELOCITY_LOAD,
    SumOfSines,
    fourier_trajectory,
    home_position,
    joint_margins,
    robot_excitation_trajectory,
)
from .defaults import (
    DEFAULT_ACCELERATION,
    EXCITATION_BASE_FREQUENCY,
    EXCITATION_DURATION,
    EXCITATION_HARMONICS,
    EXCITATION_ITERATIONS,
    EXCITATION_STARTS,
    OBJECTIVES,
)

#: ``format`` of a trajectory file written by :func:`write_excitation`.
FORMAT = "adaptive_rfpt fourier trajectory 1"
#: Share of the URDF's velocity limits the motion may use (the default excitation's,
#: :data:`~adaptive_rfpt.trajectories.VELOCITY_LOAD`) and of its effort limits.
VELOCITY_SHARE = VELOCITY_LOAD
EFFORT_SHARE = 0.8
#: Velocity limit [rad/s] where the URDF gives none.
DEFAULT_VELOCITY = 2.0


class ExcitationFileError(InputError):
    """A Fourier trajectory file that cannot be used; the message names the key."""


@dataclass(frozen=True)
class ExcitationSettings:
    """``duration`` [s] of the log it is for; ``harmonics`` L; ``base_frequency``
    [Hz]; ``samples`` of one period in the objective; ``objective`` ``cond`` or
    ``logdet``; ``acceleration`` limit; ``starts`` and ``seed`` of the search;
    ``iterations`` per start."""

    duration: float = EXCITATION_DURATION
    harmonics: int = EXCITATION_HARMONICS
    base_frequency: float = EXCITATION_BASE_FREQUENCY
    samples: int = 100
    objective: str = "cond"
    acceleration: float = DEFAULT_ACCELERATION
    starts: int = EXCITATION_STARTS
    seed: int = 0
    iterations: int = EXCITATION_ITERATIONS


@dataclass
class Excitation:
    """A designed motion: coefficients ``a``, ``b`` (n, L) [rad/s], ``offsets``
    (n,), the base frequency [Hz]; its condition number and the default
    excitation's over the same duration (same samples, same space); the
    largest share of a limit it uses per kind."""

    joint_names: list[str]
    a: np.ndarray
    b: np.ndarray
    offsets: np.ndarray
    base_frequency: float
    duration: float
    condition: float
    default_condition: float
    log_determinant: float
    limit_use: dict[str, float]

    def trajectory(self) -> SumOfSines:
        return fourier_trajectory(self.a, self.b, self.base_frequency, self.offsets)


def sampled(trajectory: SumOfSines, times: np.ndarray):
    """``q, dq, ddq`` (K, n) of a sum of sines at ``times`` (K,), vectorised."""
    arg = trajectory.frequencies[None] * times[:, None, None] + trajectory.phases[None]
    A, w = trajectory.amplitudes[None], trajectory.frequencies[None]
    q = trajectory.offsets[None] + np.sum(A * np.sin(arg), axis=2)
    dq = np.sum(A * w * np.cos(arg), axis=2)
    ddq = -np.sum(A * w * w * np.sin(arg), axis=2)
    return q, dq, ddq


def condition_number(space, trajectory: SumOfSines, times: np.ndarray) -> tuple[float, float]:
    """``(cond, log det)`` of the column-scaled stacked regressor of ``space`` along
    ``trajectory`` at ``times`` (log det of ``W_sᵀ W_s``)."""
    W = stacked_regressor(space, *sampled(trajectory, times))
    norms = np.linalg.norm(W, axis=0)
    if np.any(norms == 0.0):
        return math.inf, -math.inf
    Ws = W / norms
    eig = np.linalg.eigvalsh(Ws.T @ Ws)  # squared singular values (cheap: dim × dim)
    if eig[0] <= 1e-14 * eig[-1]:
        return math.inf, -math.inf
    return float(math.sqrt(eig[-1] / eig[0])), float(np.sum(np.log(eig)))


def _limits(robot: Robot, settings: ExcitationSettings):
    lower, upper = robot.lower_limits, robot.upper_limits
    home = home_position(lower, upper, robot.neutral())
    lo = np.where(np.isfinite(lower), np.maximum(lower, home - np.pi), home - np.pi)
    hi = np.where(np.isfinite(upper), np.minimum(upper, home + np.pi), home + np.pi)
    reach = np.minimum(home - lo, hi - home) - joint_margins(lo, hi)
    velocity = np.asarray(robot.velocity_limits, dtype=float)
    velocity = VELOCITY_SHARE * np.where(np.isfinite(velocity) & (velocity > 0), velocity,
                                         DEFAULT_VELOCITY)
    acceleration = np.full(robot.n, float(settings.acceleration))
    effort = np.asarray(robot.effort_limits, dtype=float)
    effort = np.where(np.isfinite(effort) & (effort > 0), EFFORT_SHARE * effort, np.inf)
    return home, np.maximum(reach, 1e-3), velocity, acceleration, effort


def _feasible(x: np.ndarray, n: int, L: int, omega: np.ndarray, reach, velocity,
              acceleration):
    """``(a, b)`` of ``x`` scaled per joint inside the series' position, velocity and
    acceleration bounds."""
    a, b = x[:n * L].reshape(n, L), x[n * L:].reshape(n, L)
    R = np.hypot(a, b)
    bounds = np.stack([(R / omega).sum(1) / reach, R.sum(1) / velocity,
                       (R * omega).sum(1) / acceleration])
    scale = 1.0 / np.maximum(bounds.max(axis=0), 1.0)
    return a * scale[:, None], b * scale[:, None]


def design_excitation(robot: Robot, settings: ExcitationSettings = ExcitationSettings(), *,
                      friction: str = "all",
                      progress: Callable[[str, float], None] | None = None) -> Excitation:
    """The designed excitation of ``robot`` (see the module documentation); the
    base space carries friction columns at ``friction`` (as ``identify``'s)."""
    if settings.objective not in OBJECTIVES:
        raise InputError(f"objective {settings.objective!r}: choose {', '.join(OBJECTIVES)}")
    if settings.harmonics < 1 or settings.base_frequency <= 0 or settings.duration <= 0:
        raise InputError("harmonics must be >= 1, base frequency and duration > 0")
    dynamics = RigidBodyDynamics(robot)
    space = make_parameter_space("base", dynamics, viscous=friction, coulomb=friction)
    n, L = robot.n, int(settings.harmonics)
    omega = 2.0 * math.pi * settings.base_frequency * np.arange(1, L + 1)
    home, reach, velocity, acceleration, effort = _limits(robot, settings)
    span = min(settings.duration, 1.0 / settings.base_frequency)
    times = np.linspace(0.0, span, settings.samples, endpoint=False)

    def cost(x):
        a, b = _feasible(x, n, L, omega, reach, velocity, acceleration)
        traj = fourier_trajectory(a, b, settings.base_frequency, home)
        cond, logdet = condition_number(space, traj, times)
        tau = stacked_inverse_dynamics(dynamics, *sampled(traj, times))
        excess = np.maximum(np.abs(tau) / effort - 1.0, 0.0)
        penalty = 100.0 * float(np.sum(excess ** 2))
        value = math.log(cond) if settings.objective == "cond" else -logdet / space.dim
        return (value if math.isfinite(value) else 1e6) + penalty

    rng = np.random.default_rng(settings.seed)
    best = None
    for start in range(settings.starts):
        x0 = rng.uniform(-1.0, 1.0, 2 * n * L) * np.tile(velocity[:, None] / L,
                                                         (2, L)).ravel()
        result = minimize(cost, x0, method="L-BFGS-B",
                          options={"maxiter": settings.iterations, "eps": 1e-4})
        if best is None or result.fun < best.fun:
            best = result
        if progress is not None:
            progress("excitation design", (start + 1) / settings.starts)
    a, b = _feasible(best.x, n, L, omega, reach, velocity, acceleration)
    designed = fourier_trajectory(a, b, settings.base_frequency, home)
    cond, logdet = condition_number(space, designed, times)
    default = robot_excitation_trajectory(robot, dynamics)
    default_times = np.linspace(0.0, settings.duration, settings.samples, endpoint=False)
    default_cond, _ = condition_number(space, default, default_times)
    q, dq, ddq = sampled(designed, times)
    tau = stacked_inverse_dynamics(dynamics, q, dq, ddq)
    use = {
        "position": float(np.max(np.abs(q - home) / (reach + joint_margins(home - np.pi,
                                                                             home + np.pi)))),
        "velocity": float(np.max(np.abs(dq) / (velocity / VELOCITY_SHARE))),
        "acceleration": float(np.max(np.abs(ddq) / acceleration)),
        "effort": float(np.max(np.abs(tau) / (effort / EFFORT_SHARE))),
    }
    return Excitation(list(robot.joint_names), a, b, home, float(settings.base_frequency),
                      float(settings.duration), cond, default_cond, logdet, use)


def excitation_toml(exc: Excitation, robot_name: str) -> str:
    """The text of a trajectory file (``type = "fourier"``)."""
    def row(values):
        return "[" + ", ".join(repr(float(v)) for v in values) + "]"

    def matrix(m):
        return "[\n" + "".join(f"    {row(r)},\n" for r in m) + "]"

    names = ", ".join(f'"{j}"' for j in exc.joint_names)
    return "\n".join([
        "# Fourier-series excitation (Swevers et al. 1997) designed by adaptive-rfpt excite:",
        "# q_i(t) = offsets_i + sum_l a_il/(l w) sin(l w t) - b_il/(l w) cos(l w t),",
        "# w = 2 pi base_frequency; a, b [rad/s], one row per joint, one column per harmonic.",
        f'format = "{FORMAT}"',
        'type = "fourier"',
        f'robot = "{robot_name}"',
        f"joint_names = [{names}]",
        f"base_frequency = {exc.base_frequency!r}",
        f"duration = {exc.duration!r}",
        f"condition_number = {exc.condition!r}",
        f"default_condition_number = {exc.default_condition!r}",
        f"offsets = {row(exc.offsets)}",
        f"a = {matrix(exc.a)}",
        f"b = {matrix(exc.b)}",
        "",
    ])


def write_excitation(exc: Excitation, path: str | os.PathLike, robot_name: str) -> Path:
    return write_atomic(path, excitation_toml(exc, robot_name))


def read_excitation(path: str | os.PathLike, joint_names=None) -> SumOfSines:
    """The trajectory of a file written by :func:`write_excitation` (its joints
    checked against ``joint_names`` when given)."""
    try:
        import tomllib
    except ImportError:  # pragma: no cover - Python 3.10
        import tomli as tomllib
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text())
    except (OSError, UnicodeDecodeError) as exc:
        raise ExcitationFileError(f"cannot read the trajectory file {path}: {exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise ExcitationFileError(f"{path} is not valid TOML: {exc}") from None
    for key in ("base_frequency", "offsets", "a", "b"):
        if key not in data:
            raise ExcitationFileError(f"{path}: no key {key!r} (write the file with "
                                      "adaptive-rfpt excite)")
    names = data.get("joint_names")
    if joint_names is not None and names is not None and list(names) != list(joint_names):
        raise ExcitationFileError(f"{path}: joint_names {names} are not the robot's "
                                  f"{list(joint_names)}")
    try:
        return fourier_trajectory(np.array(data["a"], dtype=float),
                                  np.array(data["b"], dtype=float),
                                  float(data["base_frequency"]),
                                  np.array(data["offsets"], dtype=float))
    except (TypeError, ValueError) as exc:
        raise ExcitationFileError(f"{path}: {exc}") from None


__all__ = ["DEFAULT_ACCELERATION", "Excitation", "ExcitationFileError", "ExcitationSettings",
           "condition_number", "design_excitation", "read_excitation", "write_excitation"]
