"""Unmodelled forces of the plant: friction and external generalized forces (docs/method.md §10).

Each friction model acts on a set of joints and may carry an internal state
(LuGre's bristle deflection ``z``) that belongs to the plant, never to the
controller. ``evaluate(dq, state)`` returns the friction force (n,) opposing
the motion (subtracted from the torque) and ``d state / dt``. The law of all
models is :func:`friction_forces` over a friction table (:func:`friction_table`:
one :data:`FRICTION` entry per model and joint).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from .kernels import as_array, kernel

#: Friction kinds of a :data:`FRICTION` entry.
LUGRE, VISCOUS_COULOMB = range(2)
#: One friction term: ``kind``, the ``joint`` it acts on, its ``state`` index in
#: the plant's friction state (-1: none) and the parameters of its kind (the
#: fields of :class:`LuGreFriction` or :class:`ViscousCoulombFriction`).
FRICTION = np.dtype([
    ("kind", np.int64), ("joint", np.int64), ("state", np.int64),
    ("sigma0", np.float64), ("sigma1", np.float64), ("sigma2", np.float64),
    ("Fc", np.float64), ("Fs", np.float64), ("vs", np.float64),
    ("viscous", np.float64), ("coulomb", np.float64), ("v_eps", np.float64),
    ("step", np.float64),
])


@kernel
def friction_forces(table, dq, z, force, dz):
    """Total friction ``force`` (n,) and the states' ``dz`` at velocities ``dq``.

    LuGre (Canudas de Wit et al. 1995): ``dz = v − σ0 |v| z / G(v)``,
    ``G(v) = Fc + (Fs − Fc) exp(−(v/vs)²)``, ``F = σ0 z + σ1 dz + σ2 v``;
    viscous-Coulomb: ``F = b v + Fc tanh(v / v_eps)``. Terms on one joint add
    up in table order.

    A LuGre term with ``step = δt > 0`` returns, in place of ``dz``, the mean
    slope of the exact solution over ``δt`` with ``v`` held (docs/method.md
    §10): with ``a = σ0 |v| / G``, ``dz = (v − a z) (1 − exp(−a δt)) / (a δt)``,
    so that ``z + δt dz`` is that solution and stays between ``z`` and
    ``G sign(v) / σ0`` for any ``σ0``. ``step = 0``: the explicit slope.
    """
    for i in range(force.shape[0]):
        force[i] = 0.0
    for m in range(table.shape[0]):
        f = table[m]
        j = f["joint"]
        v = dq[j]
        if f["kind"] == LUGRE:
            x = v / f["vs"]
            G = f["Fc"] + (f["Fs"] - f["Fc"]) * math.exp(-(x * x))
            k = f["state"]
            zk = z[k]
            d = v - f["sigma0"] * abs(v) * zk / G  # the paper's slope, rounded as it was
            if f["step"] > 0.0:
                x = f["sigma0"] * abs(v) / G * f["step"]
                if x > 0.0:
                    d = d * (-math.expm1(-x) / x)
            dz[k] = d
            force[j] += f["sigma0"] * zk + f["sigma1"] * d + f["sigma2"] * v
        else:
            force[j] += f["viscous"] * v + f["coulomb"] * math.tanh(v / f["v_eps"])


def friction_table(models: Sequence, n: int) -> tuple[np.ndarray, int]:
    """The :data:`FRICTION` table of ``models`` on a robot with ``n`` joints and the
    size of their state (LuGre models take one state per joint, in model order)."""
    entries, state = [], 0
    for model in models:
        if isinstance(model, LuGreFriction):
            idx = _joint_indices(model.joints, n, "LuGre")
            for j in idx:
                entries.append((LUGRE, int(j), state, model.sigma0, model.sigma1, model.sigma2,
                                model.Fc, model.Fs, model.vs, 0.0, 0.0, 1.0, model.step))
                state += 1
        elif isinstance(model, ViscousCoulombFriction):
            idx = _joint_indices(model.joints, n, "friction")
            for j in idx:
                entries.append((VISCOUS_COULOMB, int(j), -1, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0,
                                model.viscous, model.coulomb, model.v_eps, 0.0))
        else:
            raise TypeError(
                f"friction models must be LuGreFriction or ViscousCoulombFriction, got "
                f"{type(model).__name__}"
            )
    return np.array(entries, dtype=FRICTION), state


def _joint_indices(joints: Sequence[int], n: int, what: str) -> np.ndarray:
    idx = np.asarray(list(joints), dtype=int)
    if idx.size == 0 or idx.min() < 0 or idx.max() >= n:
        raise ValueError(f"{what} joints {list(joints)} must be indices in 0..{n - 1}")
    return idx


def _evaluate(model, dq, z) -> tuple[np.ndarray, np.ndarray]:
    """:func:`friction_forces` of one model (its own state ``z``)."""
    dq = as_array(dq)
    table, size = friction_table([model], dq.size)
    force, dz = np.empty(dq.size), np.zeros(size)
    friction_forces(table, dq, as_array(z) if size else np.zeros(0), force, dz)
    return force, dz


@dataclass
class LuGreFriction:
    """LuGre friction (Canudas de Wit et al. 1995) at ``joints`` (model indices).

    ``dz = v − σ0 |v| z / G(v)``, ``G(v) = Fc + (Fs − Fc) exp(−(v/vs)²)``,
    ``F = σ0 z + σ1 dz + σ2 v``. Defaults: the paper scenario's values at the
    cart (docs/method.md §10 [choice]): σ0 = 1e5 N/m, σ1 = √1e5 N s/m,
    σ2 = 0.4 N s/m, Fc = 10 N, Fs = 15 N, vs = 0.01 m/s (:func:`scaled_lugre`
    gives values for another joint). ``step`` [s]: the run's δt for the exact
    bristle update, 0 (default) for the paper's explicit one.
    """

    joints: Sequence[int]
    sigma0: float = 1e5
    sigma1: float = float(np.sqrt(1e5))
    sigma2: float = 0.4
    Fc: float = 10.0
    Fs: float = 15.0
    vs: float = 0.01
    step: float = 0.0

    def __post_init__(self) -> None:
        for name in ("sigma0", "sigma1", "sigma2", "Fc", "Fs", "vs", "step"):
            value = getattr(self, name)
            if not np.isfinite(value) or value < 0.0:
                raise ValueError(f"LuGre {name} must be finite and >= 0, got {value!r}")
        if self.vs <= 0.0 or self.Fc <= 0.0 or self.sigma0 <= 0.0:
            raise ValueError("LuGre needs vs > 0, Fc > 0 and sigma0 > 0")
        self.joints = list(self.joints)

    @property
    def state_size(self) -> int:
        """One bristle state per joint."""
        return len(self.joints)

    def evaluate(self, dq: np.ndarray, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Friction (n,) and ``dz`` (state_size,) at joint velocities ``dq``."""
        return _evaluate(self, dq, z)

    def to_dict(self) -> dict:
        """JSON/TOML-able description (``type = "lugre"``)."""
        return {
            "type": "lugre",
            "joints": list(self.joints),
            "sigma0": self.sigma0,
            "sigma1": self.sigma1,
            "sigma2": self.sigma2,
            "Fc": self.Fc,
            "Fs": self.Fs,
            "vs": self.vs,
            "step": self.step,
        }


#: (H⁻¹)_cart of the paper's plant at q = 0 [1/kg]: the cart moves like 30 kg.
PAPER_CART_MOBILITY = 1.0 / 30.0
#: The paper's LuGre values as ratios that :func:`scaled_lugre` carries to a joint:
#: ``Fc`` per effort limit (``Fc = 10 N`` of a 500 N drive; ur5-lugre's 3 N m of
#: 150 N m), ``Fs / Fc``, the sticking deflection ``Fc / σ0`` [m or rad],
#: ``σ2 / Fc`` [s/m or s/rad] and the bristle's damping ratio against the
#: joint's inertia ``ζ = σ1 √m / (2 √σ0)`` (0.0913 on the cart).
LUGRE_EFFORT_SHARE = 0.02
LUGRE_STATIC_RATIO = 1.5
LUGRE_DEFLECTION = 1e-4
LUGRE_VISCOUS_PER_FC = 0.04
LUGRE_DAMPING_RATIO = 0.5 * math.sqrt(PAPER_CART_MOBILITY)
#: Largest ``δt √(σ0 m)`` of a scaled bristle spring (0.0058 on the paper's cart):
#: an explicit step of the joint against it keeps its damping.
LUGRE_SPRING_STEP = 0.05
#: Largest ``δt σ2 m`` of a scaled viscous term (explicit Euler on ``dv = −σ2 m v``
#: is stable below 2).
LUGRE_VISCOUS_STEP = 0.25


def scaled_lugre(joint: int, effort: float, mobility: float, dt: float,
                 given: dict | None = None, step: float = 0.0) -> LuGreFriction:
    """LuGre values for ``joint`` (model index) with effort limit ``effort`` [N m or N;
    not finite or <= 0: the paper's ``Fc``], mobility ``mobility = (H⁻¹)_jj`` and the
    run's step ``dt`` [s] (docs/method.md §10): ``Fc`` = :data:`LUGRE_EFFORT_SHARE`
    of the effort limit, ``Fs``, ``σ0``, ``σ2`` in the paper's ratios to ``Fc``,
    ``σ0`` lowered until ``δt √(σ0 m)`` <= :data:`LUGRE_SPRING_STEP` and ``σ2``
    until ``δt σ2 m`` <= :data:`LUGRE_VISCOUS_STEP`, ``σ1`` the
    paper's damping ratio ``2 ζ √(σ0 / m)``, ``vs`` the paper's. ``given`` values
    (names of :class:`LuGreFriction`) replace the scaled ones and feed the rest
    (a given ``Fc`` sets ``Fs``, ``σ0`` and ``σ2``). The paper's cart (500 N,
    ``m = 1/30``, ``δt = 1e-4``) gets the paper's values."""
    values = dict(given or {})
    paper = LuGreFriction([joint])
    if "Fc" not in values:
        usable = math.isfinite(effort) and effort > 0.0
        values["Fc"] = LUGRE_EFFORT_SHARE * effort if usable else paper.Fc
    fc = values["Fc"]
    values.setdefault("Fs", LUGRE_STATIC_RATIO * fc)
    values.setdefault("vs", paper.vs)
    m = mobility if math.isfinite(mobility) and mobility > 0.0 else PAPER_CART_MOBILITY
    values.setdefault("sigma2", min(LUGRE_VISCOUS_PER_FC * fc, LUGRE_VISCOUS_STEP / (dt * m)))
    if "sigma0" not in values:
        values["sigma0"] = min(fc / LUGRE_DEFLECTION, (LUGRE_SPRING_STEP / dt) ** 2 / m)
    values.setdefault("sigma1", 2.0 * LUGRE_DAMPING_RATIO * math.sqrt(values["sigma0"] / m))
    return LuGreFriction([joint], step=step, **values)


@dataclass
class ViscousCoulombFriction:
    """``F = b v + Fc tanh(v / v_eps)`` at ``joints`` (a smooth Coulomb term)."""

    joints: Sequence[int]
    viscous: float = 1.0
    coulomb: float = 0.0
    v_eps: float = 1e-3

    def __post_init__(self) -> None:
        for name in ("viscous", "coulomb", "v_eps"):
            value = getattr(self, name)
            if not np.isfinite(value) or value < 0.0:
                raise ValueError(f"friction {name} must be finite and >= 0, got {value!r}")
        if self.v_eps <= 0.0:
            raise ValueError("friction v_eps must be > 0")
        self.joints = list(self.joints)

    state_size = 0

    def evaluate(self, dq: np.ndarray, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Friction (n,) at joint velocities ``dq`` (no state: ``dz`` is empty)."""
        return _evaluate(self, dq, z)

    def to_dict(self) -> dict:
        """JSON/TOML-able description (``type = "viscous-coulomb"``)."""
        return {
            "type": "viscous-coulomb",
            "joints": list(self.joints),
            "viscous": self.viscous,
            "coulomb": self.coulomb,
            "v_eps": self.v_eps,
        }


#: An external generalized force: time [s] -> force (n,), added to the torque.
ExternalForce = Callable[[float], np.ndarray]
