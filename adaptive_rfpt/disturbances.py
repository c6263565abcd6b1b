"""Unmodelled forces of the plant: friction and external generalized forces.

Each friction model acts on a set of joints and may carry an internal state
(LuGre's bristle deflection ``z``) that belongs to the plant, never to the
controller. ``evaluate(dq, state)`` returns the friction force (n,) opposing
the motion (subtracted from the torque, SPEC section 5) and ``d state / dt``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np


def _joint_indices(joints: Sequence[int], n: int, what: str) -> np.ndarray:
    idx = np.asarray(list(joints), dtype=int)
    if idx.size == 0 or idx.min() < 0 or idx.max() >= n:
        raise ValueError(f"{what} joints {list(joints)} must be indices in 0..{n - 1}")
    return idx


def _cached_indices(model, n: int, what: str) -> np.ndarray:
    """:func:`_joint_indices` of ``model.joints``, checked once per (joints, n)."""
    key = (tuple(model.joints), n)
    cache = model.__dict__.get("_index_cache")
    if cache is None or cache[0] != key:
        cache = (key, _joint_indices(model.joints, n, what))
        model.__dict__["_index_cache"] = cache
    return cache[1]


@dataclass
class LuGreFriction:
    """LuGre friction (Canudas de Wit et al. 1995) at ``joints`` (model indices).

    ``dz = v − σ0 |v| z / G(v)``, ``G(v) = Fc + (Fs − Fc) exp(−(v/vs)²)``,
    ``F = σ0 z + σ1 dz + σ2 v``. Defaults: the paper scenario's values at the
    cart (SPEC section 5 [choice]): σ0 = 1e5 N/m, σ1 = √1e5 N s/m,
    σ2 = 0.4 N s/m, Fc = 10 N, Fs = 15 N, vs = 0.01 m/s.
    """

    joints: Sequence[int]
    sigma0: float = 1e5
    sigma1: float = float(np.sqrt(1e5))
    sigma2: float = 0.4
    Fc: float = 10.0
    Fs: float = 15.0
    vs: float = 0.01

    def __post_init__(self) -> None:
        for name in ("sigma0", "sigma1", "sigma2", "Fc", "Fs", "vs"):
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
        idx = _cached_indices(self, dq.size, "LuGre")
        v = dq[idx]
        G = self.Fc + (self.Fs - self.Fc) * np.exp(-((v / self.vs) ** 2))
        dz = v - self.sigma0 * np.abs(v) * z / G
        force = np.zeros(dq.size)
        force[idx] = self.sigma0 * z + self.sigma1 * dz + self.sigma2 * v
        return force, dz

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
        }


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
        idx = _cached_indices(self, dq.size, "friction")
        v = dq[idx]
        force = np.zeros(dq.size)
        force[idx] = self.viscous * v + self.coulomb * np.tanh(v / self.v_eps)
        return force, np.zeros(0)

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
