"""The built-in scenarios: the paper's four (docs/method.md §13), its extension
``paper-lugre-friction`` (§15) and three arm runs.

The README ("Other robots") explains the arm gains and what they measure.
"""

from __future__ import annotations

import copy
from typing import Any

from .scenario import DEFAULT_SAFEGUARD, PAPER_GAINS, Scenario, safe_name
from .specs import REFERENCE_START
from .value_checks import ScenarioError

__all__ = ["ARM_GAINS", "BUILTIN_SCENARIOS", "DEFAULT_SAFEGUARD", "PAPER_FRICTION_SPACE",
           "PAPER_GAINS", "PAPER_INITIAL_STATE", "PAPER_LUGRE", "PAPER_MODEL", "UR5_LUGRE",
           "get_scenario", "robot_scenario", "robot_settings", "run_scenario"]

#: The paper's approximate model (docs/method.md §2).
PAPER_MODEL = {"parameters": {"M": 60.0, "m": 20.0, "theta": 50.0, "L": 2.5, "g": 8.0}}
#: LuGre at the cart (model joint 0, paper axle 3) with the values of docs/method.md §10
#: and the paper's explicit bristle update.
PAPER_LUGRE = {"type": "lugre", "joints": ["cart"], "bristle": "explicit"}
#: The paper space plus viscous and Coulomb friction columns at the cart, after
#: Θ1..Θ5 (docs/method.md §15; their estimates start at zero).
PAPER_FRICTION_SPACE = {"kind": "paper", "viscous": ["cart"], "coulomb": ["cart"]}
#: The paper's initial state (docs/method.md §12): at rest at zero, ``ξ_0 = 0``.
PAPER_INITIAL_STATE = {"q": [0.0, 0.0, 0.0], "dq": [0.0, 0.0, 0.0]}

#: Gains of the arm scenarios (any fixed-base URDF at δt = 1e-4 s).
#:
#: - ``Lambda = 10 /s``: the error relaxes in ~0.1-0.3 s, slow next to the
#:   RFPT's inner iteration.
#: - ``K_D = {"relative": 200}``: ``K_D = 200/s · H^_0``, the initial model's
#:   inertia matrix at the trajectory's start, so ``K_D S`` is an acceleration
#:   ``≈ 200/s · S`` on every joint whatever its inertia (an absolute K_D is an
#:   acceleration gain ``K_D / H`` that explicit Euler bounds by
#:   ``δt · eig(H^-1 K_D) < 2``).
#: - ``alpha = 1 /s`` (the paper's): larger rates learn faster but drive H^
#:   towards indefiniteness sooner.
#: - ``K_c = -1e7, B_c = 1, A_c = 1e-8``: for ``‖h‖ ≪ 1/A_c`` the RFPT is a
#:   fixed-point iteration with per-cycle gain ``B_c A_c |K_c| = 0.1`` on the
#:   response error; the product, not the factors, matters and it does not
#:   depend on the robot's units, so the paper's values carry over.
ARM_GAINS = {
    "Lambda": 10.0,
    "alpha": 1.0,
    "K_D": {"relative": 200.0},
    **{k: PAPER_GAINS[k] for k in ("K_c", "B_c", "A_c")},
}
#: LuGre at the ur5's elbow [N m, rad]: the paper's shape with torques of the
#: elbow's size and a bristle stiffness that explicit Euler at δt = 1e-4 s
#: integrates stably (σ0 |v| / G δt < 0.3).
UR5_LUGRE = {
    "type": "lugre",
    "joints": ["elbow_joint"],
    "sigma0": 1e4,
    "sigma1": 100.0,
    "sigma2": 0.4,
    "Fc": 3.0,
    "Fs": 4.5,
    "vs": 0.01,
}


def _paper(name: str, controller: str, description: str, lugre: bool,
           parameter_space: str | dict = "paper") -> Scenario:
    # The paper as written: no safeguard, from rest (docs/method.md §13).
    return Scenario(
        name=name,
        description=description + "; starts at rest, q = dq = 0",
        model=copy.deepcopy(PAPER_MODEL),
        controller=controller,
        parameter_space=copy.deepcopy(parameter_space),
        disturbances=[dict(PAPER_LUGRE)] if lugre else [],
        safeguard=False,
        initial_state=copy.deepcopy(PAPER_INITIAL_STATE),
    )


def _arm(name: str, robot: str, description: str, *, lugre=None, duration=10.0) -> Scenario:
    return Scenario(
        name=name,
        description=description + "; starts on the nominal motion",
        robot={"name": robot},
        model={"mass_scale": 1.5},
        controller="modified-slotine-li-rfpt",
        gains=copy.deepcopy(ARM_GAINS),
        parameter_space="base",
        trajectory={"type": "excitation"},
        disturbances=[] if lugre is None else [copy.deepcopy(lugre)],
        duration=duration,
        log_every=10,
    )


#: The reference scenarios (docs/method.md §13) and the arm scenarios, by name.
BUILTIN_SCENARIOS: dict[str, Scenario] = {
    s.name: s
    for s in (
        _paper("paper-nominal", "modified-slotine-li",
               "Paper Fig. 1-2 upper: modified Slotine-Li, no disturbance", False),
        _paper("paper-nominal-rfpt", "modified-slotine-li-rfpt",
               "Paper Fig. 1-2 lower: modified Slotine-Li + RFPT, no disturbance", False),
        _paper("paper-lugre", "modified-slotine-li",
               "Paper Fig. 3-6 upper: modified Slotine-Li, LuGre friction at the cart", True),
        _paper("paper-lugre-rfpt", "modified-slotine-li-rfpt",
               "Paper Fig. 3-7 lower: modified Slotine-Li + RFPT, LuGre friction at the cart",
               True),
        _paper("paper-lugre-friction", "modified-slotine-li-rfpt",
               "Beyond the paper: paper-lugre-rfpt with viscous and Coulomb friction columns "
               "at the cart in the parameter space (estimates from 0)", True,
               PAPER_FRICTION_SPACE),
        _arm("ur5", "ur5", "UR5, modified Slotine-Li + RFPT, model with 1.5x masses and "
             "inertias, base parameters, default excitation"),
        _arm("ur5-lugre", "ur5", "UR5 as 'ur5' with LuGre friction at the elbow",
             lugre=UR5_LUGRE),
        _arm("panda", "panda", "Panda (fingers locked), modified Slotine-Li + RFPT, model with "
             "1.5x masses and inertias, base parameters, default excitation"),
    )
}


def robot_settings() -> dict[str, Any]:
    """The settings any fixed-base robot gets from ``adaptive-rfpt run --robot NAME``
    (besides the robot): the plant's own model, the automatic space (base, with
    armature columns where the URDF has armature), no disturbance, the arm gains,
    the inertia safeguard and the default excitation, starting on it."""
    return {"model": {}, "parameter_space": "auto", "disturbances": [],
            "plant_engine": "pinocchio", "trajectory": {"type": "excitation"},
            "gains": copy.deepcopy(ARM_GAINS), "safeguard": copy.deepcopy(DEFAULT_SAFEGUARD),
            "initial_state": REFERENCE_START}


def robot_scenario(robot: str, **changes: Any) -> Scenario:
    """The scenario ``adaptive-rfpt run --robot ROBOT`` runs (the default scenario's
    other settings: modified Slotine-Li + RFPT, 20 s, explicit Euler), with
    ``changes`` (``duration``, ``log_every``, ...)."""
    from ..robots import BUNDLED

    if robot in BUNDLED:
        raise ValueError(f"{robot!r} is the paper's plant: use its built-in scenarios")
    base = BUILTIN_SCENARIOS["paper-nominal-rfpt"].to_dict()
    stem = safe_name(robot.rsplit("/", 1)[-1].removesuffix(".urdf"), "robot")
    data = {**base, **robot_settings(), "robot": {"name": robot},
            "name": f"{stem}-{base['controller']}",
            "description": f"paper-nominal-rfpt settings on {stem}"}
    data.update(copy.deepcopy(changes))
    return Scenario.from_dict(data)


class UnknownScenarioError(ScenarioError):
    """No built-in scenario has this name."""


def get_scenario(name: str) -> Scenario:
    """A built-in scenario by name (a copy)."""
    try:
        return BUILTIN_SCENARIOS[name].replace()
    except KeyError:
        from .value_checks import suggest

        close = suggest(name, BUILTIN_SCENARIOS)
        hint = f" (did you mean {close!r}?)" if close else ""
        raise UnknownScenarioError(
            f"unknown scenario {name!r}{hint}: built-in scenarios are "
            f"{', '.join(BUILTIN_SCENARIOS)}") from None


def run_scenario(name: str, *, progress=None, **overrides: Any):
    """Run a built-in scenario in one call.

    Example: ``run_scenario("paper-nominal-rfpt", duration=2.0)``.
    """
    return get_scenario(name).run(progress=progress, **overrides)
