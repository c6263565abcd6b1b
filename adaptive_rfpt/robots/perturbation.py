"""Perturbed copies of a robot: the controller's (wrong) model of the plant.

:func:`perturbed` changes the inertias of the links, never the kinematics, so
the plant and the model share their joints and the parameter spaces of one
are the spaces of the other. Every perturbation keeps the inertias
physically valid (:func:`physically_consistent`): positive mass and a
rotational inertia about the centre of mass that is positive definite and
satisfies the triangle inequality ``I_a <= I_b + I_c`` of its principal
moments. Massless links (the cart-beam-hamper's beam) stay massless.
"""

from __future__ import annotations

import copy
from collections.abc import Mapping
from typing import Any

import numpy as np
import pinocchio as pin

from .loader import Robot

#: Smallest factor a random perturbation multiplies a mass or a second
#: moment by (a normal draw ``1 + N(0, sigma)`` below it is clipped to it).
RANDOM_FLOOR = 0.05
#: Relative tolerance of :func:`physically_consistent`.
CONSISTENCY_TOLERANCE = 1e-12


def inertia_is_consistent(mass: float, rotational: np.ndarray, tol: float = CONSISTENCY_TOLERANCE):
    """Whether ``(mass, I_c)`` (``I_c`` about the centre of mass, 3 × 3) is a
    physical rigid body: ``mass > 0``, ``I_c`` symmetric positive definite and
    its principal moments satisfy the triangle inequality (up to ``tol``
    relative to the trace)."""
    rotational = np.asarray(rotational, dtype=float)
    if not (np.isfinite(mass) and mass > 0.0 and np.all(np.isfinite(rotational))):
        return False
    atol = tol * max(1.0, float(np.trace(rotational)))
    if not np.allclose(rotational, rotational.T, rtol=0.0, atol=atol):
        return False
    moments = np.linalg.eigvalsh(rotational)
    slack = tol * max(float(np.sum(moments)), np.finfo(float).tiny)
    if moments[0] <= 0.0:
        return False
    return bool(moments[2] <= moments[0] + moments[1] + slack)


def physically_consistent(robot: Robot) -> bool:
    """Whether every link of ``robot`` with a mass is a physical rigid body
    (massless links, such as the cart-beam-hamper's beam, are skipped)."""
    model = robot.model
    for i in range(1, model.njoints):
        inertia = model.inertias[i]
        if inertia.mass == 0.0 and not np.any(inertia.inertia):
            continue
        if not inertia_is_consistent(inertia.mass, inertia.inertia):
            return False
    return True


def _per_link(value, links: list[str], what: str) -> np.ndarray:
    """A (len(links), 3) array from one vector, one vector per link, or a
    mapping link/joint name -> vector (other links unchanged)."""
    if isinstance(value, Mapping):
        out = np.zeros((len(links), 3))
        for name, vec in value.items():
            if name not in links:
                raise ValueError(f"{what}: unknown joint {name!r}; joints are {links}")
            out[links.index(name)] = np.asarray(vec, dtype=float).reshape(3)
        return out
    arr = np.asarray(value, dtype=float)
    if arr.shape == (3,):
        return np.tile(arr, (len(links), 1))
    if arr.shape == (len(links), 3):
        return arr.copy()
    raise ValueError(
        f"{what} must be a 3-vector, one 3-vector per joint ({len(links)}) or a "
        f"mapping joint name -> 3-vector, got shape {arr.shape}"
    )


def _second_moments(rotational: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Principal second moments ``s`` (``Σ = ∫ r rᵀ dm = R diag(s) Rᵀ``) and
    axes ``R`` of a rotational inertia ``I = tr(Σ) 1 − Σ``."""
    moments, axes = np.linalg.eigh(0.5 * (rotational + rotational.T))
    s = 0.5 * np.sum(moments) - moments
    return np.maximum(s, 0.0), axes


def _from_second_moments(s: np.ndarray, axes: np.ndarray) -> np.ndarray:
    moments = np.sum(s) - s
    rot = axes @ np.diag(moments) @ axes.T
    return 0.5 * (rot + rot.T)


def perturbed(
    robot: Robot,
    *,
    mass_scale: float = 1.0,
    com_shift=None,
    com_shift_fraction: float = 0.0,
    sigma: float = 0.0,
    com_sigma: float = 0.0,
    seed: int | None = None,
    mass_range=None,
) -> Robot:
    """A copy of ``robot`` with wrong inertias (the kinematics unchanged).

    Applied in this order to every link that has a mass (and to the rotor
    armature of every joint, whether its link has a mass or not):

    - ``mass_scale`` f > 0: mass and rotational inertia scaled by f (centres
      of mass unchanged): every parameter of the full space scales by f, and
      so does each joint's rotor armature.
    - ``com_shift_fraction`` c > −1: the centre of mass moves to ``(1 + c)``
      times its position in the link's joint frame (links whose centre is
      on the joint origin keep it).
    - ``com_shift`` [m]: a 3-vector added to every centre of mass (in each
      joint frame), one 3-vector per joint, or a mapping joint name -> vector.
    - ``sigma`` >= 0, ``com_sigma`` [m] >= 0, ``seed``: seeded random per-link
      errors: the mass times ``1 + N(0, sigma)``, each principal second
      moment of the mass distribution (``Σ = ∫ r rᵀ dm``, the eigenvalues of
      ``½ tr(I) 1 − I``) times the same mass factor and its own
      ``1 + N(0, sigma)`` (factors clipped below at :data:`RANDOM_FLOOR`), the
      joint's armature times the mass factor,
      the centre of mass shifted by ``N(0, com_sigma²)`` per axis. Working on
      ``Σ ⪰ 0`` keeps ``I = tr(Σ) 1 − Σ`` positive definite and within the
      triangle inequality.
    - ``mass_range = (low, high)``, ``seed``: each link's mass factor drawn
      log-uniform in ``[low, high]`` instead of ``1 + N(0, sigma)`` (its
      second moments scale with it, each also times its own ``1 + N(0,
      sigma)``): the seeded model errors of the physical-consistency sweep
      (docs/method.md §16). Drawn from its own seeded stream, so the other
      options give the same draws with or without it.

    The rotational inertia is kept about the (moved) centre of mass, so the
    result is physically valid whenever the input is.
    """
    if not np.isfinite(mass_scale) or mass_scale <= 0.0:
        raise ValueError(f"mass_scale must be a positive finite number, got {mass_scale!r}")
    if not np.isfinite(com_shift_fraction) or com_shift_fraction <= -1.0:
        raise ValueError(f"com_shift_fraction must be finite and > -1, got {com_shift_fraction!r}")
    for name, value in (("sigma", sigma), ("com_sigma", com_sigma)):
        if not np.isfinite(value) or value < 0.0:
            raise ValueError(f"{name} must be finite and >= 0, got {value!r}")
    if mass_range is not None:
        low, high = (float(x) for x in mass_range)
        if not (np.isfinite(low) and np.isfinite(high) and 0.0 < low <= high):
            raise ValueError(f"mass_range must be [low, high] with 0 < low <= high, got "
                             f"{mass_range!r}")
        log_range = (np.log(low), np.log(high))
    if (sigma > 0.0 or com_sigma > 0.0 or mass_range is not None) and seed is None:
        raise ValueError("random perturbations (sigma, com_sigma, mass_range) need a seed")
    model = robot.model.copy()
    links = robot.joint_names
    shifts = np.zeros((len(links), 3)) if com_shift is None else _per_link(
        com_shift, links, "com_shift"
    )
    rng = np.random.default_rng(seed)
    armature = np.array(model.armature, dtype=float)
    # Its own stream, so that the other draws are the same with or without it.
    mass_rng = np.random.default_rng((seed, 1)) if mass_range is not None else None
    for i in range(1, model.njoints):
        inertia = model.inertias[i]
        # Draw for every link (massless ones too) so that a link's errors do
        # not depend on which other links have a mass.
        factors = np.maximum(1.0 + sigma * rng.standard_normal(4), RANDOM_FLOOR)
        offset = com_sigma * rng.standard_normal(3)
        if mass_range is not None:
            factors[0] = np.exp(mass_rng.uniform(*log_range))
        random_mass = sigma > 0.0 or mass_range is not None
        # The joint's rotor inertia is scaled like its link's mass.
        armature[model.joints[i].idx_v] *= mass_scale * (factors[0] if random_mass else 1.0)
        if inertia.mass == 0.0:
            continue
        mass = inertia.mass * mass_scale
        rotational = inertia.inertia * mass_scale
        lever = inertia.lever.copy() * (1.0 + com_shift_fraction) + shifts[i - 1]
        if random_mass:
            mass *= factors[0]
            s, axes = _second_moments(rotational)
            rotational = _from_second_moments(s * factors[0] * factors[1:], axes)
        lever = lever + offset
        model.inertias[i] = pin.Inertia(mass, lever, rotational)
    model.armature = armature
    spec = copy.deepcopy(robot.spec)
    spec["perturbation"] = perturbation_spec(
        mass_scale=mass_scale,
        com_shift=com_shift,
        com_shift_fraction=com_shift_fraction,
        sigma=sigma,
        com_sigma=com_sigma,
        seed=seed,
        mass_range=mass_range,
    )
    return Robot(name=robot.name, model=model, visual_model=robot.visual_model, spec=spec,
                 mesh_dirs=list(robot.mesh_dirs),
                 continuous_joints=list(robot.continuous_joints))


#: Keys of a perturbation description (the keyword arguments of :func:`perturbed`).
PERTURBATION_KEYS = ("mass_scale", "com_shift", "com_shift_fraction", "sigma", "com_sigma", "seed",
                     "mass_range")


def perturbation_spec(**options: Any) -> dict[str, Any]:
    """The JSON-able description of a perturbation (defaults left out,
    ``mass_scale`` always present)."""
    out: dict[str, Any] = {"mass_scale": float(options.get("mass_scale", 1.0))}
    shift = options.get("com_shift")
    if shift is not None:
        if isinstance(shift, Mapping):
            out["com_shift"] = {k: np.asarray(v, dtype=float).tolist() for k, v in shift.items()}
        else:
            out["com_shift"] = np.asarray(shift, dtype=float).tolist()
    for key in ("com_shift_fraction", "sigma", "com_sigma"):
        if options.get(key):
            out[key] = float(options[key])
    if options.get("seed") is not None:
        out["seed"] = int(options["seed"])
    if options.get("mass_range") is not None:
        out["mass_range"] = [float(x) for x in options["mass_range"]]
    return out


def perturbed_from_spec(robot: Robot, spec: Mapping[str, Any]) -> Robot:
    """:func:`perturbed` from a description such as ``{"mass_scale": 1.5,
    "sigma": 0.2, "seed": 3}`` (keys :data:`PERTURBATION_KEYS`)."""
    unknown = sorted(set(spec) - set(PERTURBATION_KEYS))
    if unknown:
        raise ValueError(f"unknown perturbation keys {unknown}: use {', '.join(PERTURBATION_KEYS)}")
    options = dict(spec)
    for key in ("mass_scale", "com_shift_fraction", "sigma", "com_sigma"):
        if key in options:
            options[key] = float(options[key])
    if options.get("seed") is not None:
        options["seed"] = int(options["seed"])
    return perturbed(robot, **options)


def _payload_inertia(inertia) -> np.ndarray:
    """A payload's rotational inertia about its centre of mass: None (a point
    mass), three principal moments or a symmetric 3 × 3 matrix [kg m²]."""
    if inertia is None:
        return np.zeros((3, 3))
    arr = np.asarray(inertia, dtype=float)
    if arr.shape == (3,):
        arr = np.diag(arr)
    if arr.shape != (3, 3) or not np.all(np.isfinite(arr)):
        raise ValueError(
            f"payload inertia must be 3 finite principal moments or a 3 x 3 matrix [kg m^2], "
            f"got {np.asarray(inertia).tolist()!r}"
        )
    if not np.allclose(arr, arr.T, rtol=0.0, atol=1e-12 * max(1.0, float(np.abs(arr).max()))):
        raise ValueError("payload inertia must be a symmetric 3 x 3 matrix")
    return 0.5 * (arr + arr.T)


def with_payload(
    robot: Robot,
    mass: float,
    *,
    com=None,
    inertia=None,
    joint: str | None = None,
) -> Robot:
    """A copy of ``robot`` carrying a rigid payload on one link (the kinematics unchanged).

    ``mass`` [kg]: the payload's mass, added to the link's (a negative value
    removes mass; the link must stay a physical rigid body). ``com`` [m]: the
    payload's centre of mass in the joint frame (default: the link's own
    centre of mass). ``inertia`` [kg m²]: its rotational inertia about ``com``
    (None: a point mass; three principal moments or a 3 × 3 matrix).
    ``joint``: the name of the joint whose link carries it (default: the last
    joint in model order, the end link of a serial arm; the cart-beam-hamper's
    hamper). Raises ``ValueError`` when the result is not physical.
    """
    mass = float(mass)
    if not np.isfinite(mass) or mass == 0.0:
        raise ValueError(f"payload mass must be a finite non-zero number [kg], got {mass!r}")
    model = robot.model.copy()
    names = robot.joint_names
    if joint is None:
        joint = names[-1]
    if joint not in names:
        raise ValueError(f"payload joint {joint!r} is not a joint of {robot.name}: {names}")
    index = names.index(joint) + 1
    link = model.inertias[index]
    if com is None:
        lever = np.array(link.lever, dtype=float)
    else:
        lever = np.asarray(com, dtype=float).reshape(-1)
        if lever.shape != (3,) or not np.all(np.isfinite(lever)):
            raise ValueError(f"payload com must be 3 finite numbers [m], got {com!r}")
    rotational = _payload_inertia(inertia)
    if not np.all(np.linalg.eigvalsh(rotational) >= 0.0):
        raise ValueError("payload inertia must be positive semi-definite")
    body = pin.Inertia(abs(mass), lever, rotational)
    if mass > 0.0:
        combined = link + body
    else:
        # Removing mass: subtract the body's spatial inertia (pin.Inertia has no
        # subtraction; its 6 x 6 matrix is linear in the body).
        matrix = link.matrix() - body.matrix()
        combined = pin.Inertia.FromDynamicParameters(_dynamic_parameters(matrix))
    if not inertia_is_consistent(combined.mass, combined.inertia):
        moments = np.linalg.eigvalsh(combined.inertia)
        raise ValueError(
            f"a payload of {mass:g} kg on {joint!r} leaves a non-physical link (mass "
            f"{combined.mass:g} kg, principal moments {np.round(moments, 6).tolist()} kg m^2): "
            "a rigid body needs mass > 0 and moments with I_a <= I_b + I_c"
        )
    model.inertias[index] = combined
    spec = copy.deepcopy(robot.spec)
    spec.setdefault("payloads", []).append(
        {
            "joint": joint,
            "mass": mass,
            "com": lever.tolist(),
            "inertia": rotational.tolist(),
        }
    )
    return Robot(name=robot.name, model=model, visual_model=robot.visual_model, spec=spec,
                 mesh_dirs=list(robot.mesh_dirs),
                 continuous_joints=list(robot.continuous_joints))


def _dynamic_parameters(matrix: np.ndarray) -> np.ndarray:
    """Pinocchio's 10 dynamic parameters of a spatial inertia given as a 6 × 6 matrix."""
    m = matrix[0, 0]
    # The upper-right block is -m [c]x (skew of the first moment m c).
    skew = -matrix[:3, 3:]
    mc = np.array([skew[2, 1], skew[0, 2], skew[1, 0]])
    rot = matrix[3:, 3:]  # rotational inertia about the frame origin
    return np.array([m, *mc, rot[0, 0], rot[0, 1], rot[1, 1], rot[0, 2], rot[1, 2], rot[2, 2]])
