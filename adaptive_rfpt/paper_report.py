"""Check the paper's four claims (SPEC section 6) on the four paper runs.

:func:`evaluate_claims` measures each claim with a quantitative criterion
(the thresholds below) and :func:`paper_report_markdown` writes the report
that ``adaptive-rfpt paper`` saves as ``report.md``. Error statistics exclude
the initial transient (:func:`adaptive_rfpt.plotting.transient_time`: the
first 2 s of the 20-s runs).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from .plotting import PAPER_FIGURES, transient_time
from .robots.cart_beam_hamper import PAPER_FROM_MODEL
from .simulation.result import SimulationResult

#: The four paper scenarios, in the order of SPEC section 6.
PAPER_SCENARIOS = ("paper-nominal", "paper-nominal-rfpt", "paper-lugre", "paper-lugre-rfpt")

#: Claim 1: max |e| after the transient, without / with RFPT, at least this ratio.
CLAIM1_MIN_RATIO = 20.0
#: Claim 2: the two final estimates differ by less than this fraction of ‖Θ‖ ...
CLAIM2_MAX_DIFFERENCE = 0.01
#: ... and both relative parameter errors fall at least this factor below their start.
CLAIM2_MIN_REDUCTION = 5.0
#: Claim 3: max |e| after the transient, LuGre without / with RFPT, at least this ratio ...
CLAIM3_MIN_RATIO = 5.0
#: ... and mis-learning: the friction moves both LuGre runs' final Θ^ away from the
#: nominal run's (paper-nominal) by more than this fraction of ‖Θ‖.
CLAIM3_MIN_SHIFT = 0.03
#: Claim 4: RMS(ddq − ddq_des) over all joints after the transient (LuGre), without /
#: with RFPT, at least this ratio (tests/test_paper_claims.py uses the same criteria).
CLAIM4_MIN_RATIO = 5.0


@dataclass
class Claim:
    """One claim: its text, what was measured, the criterion and the verdict
    (``"yes"``, ``"no"``, ``"partly"`` or ``"not evaluated"``)."""

    number: int
    text: str
    measured: str
    criterion: str
    holds: str
    values: dict[str, float] = field(default_factory=dict)


def _duration(*results: SimulationResult) -> float:
    """The shortest scenario duration [s] of ``results`` (their logged span if unknown)."""
    return min(float(r.metadata.get("duration", r.t[-1] if len(r.t) else 0.0)) for r in results)


def _max_error(result: SimulationResult, start: float, stop: float = np.inf) -> float:
    return float(np.max(result.max_abs_error(start, stop)))


def _final_parameter_error(result: SimulationResult) -> tuple[float, float]:
    perr = result.parameter_error()
    if perr is None or not len(perr):
        return np.nan, np.nan
    return float(perr[0]), float(perr[-1])


def _ddq_gap_rms(result: SimulationResult, start: float, joint: int | None = None) -> float:
    """RMS of ``ddq − ddq_des`` after ``start`` of one joint (all joints: None)."""
    mask = result.window(start)
    if not mask.any():
        return np.nan
    cols = slice(None) if joint is None else joint
    gap = result.ddq[mask][:, cols] - result.ddq_des[mask][:, cols]
    return float(np.sqrt(np.mean(gap**2)))


def _verdict(ok: bool) -> str:
    return "yes" if ok else "no"


def _g(x: float) -> str:
    return f"{x:.3g}"


def evaluate_claims(results: Mapping[str, SimulationResult]) -> list[Claim]:
    """The four claims measured on ``results`` (keys: :data:`PAPER_SCENARIOS`)."""
    missing = [name for name in PAPER_SCENARIOS if name not in results]
    if missing:
        raise KeyError(f"the claims need the results of {', '.join(missing)}")
    N, NR, L, LR = (results[name] for name in PAPER_SCENARIOS)
    incomplete = [name for name in PAPER_SCENARIOS if results[name].status != "completed"]
    T = _duration(N, NR, L, LR)
    tr = transient_time(T)
    window = f"[{tr:g}, {T:.3g}] s"

    claims = []
    # 1. nominal: RFPT tracks far more precisely.
    e_n, e_nr = _max_error(N, tr), _max_error(NR, tr)
    ratio1 = e_n / e_nr
    claims.append(Claim(
        1, "Without disturbances, the RFPT makes tracking far more precise (Fig. 1).",
        f"max\\|e\\| over {window}: {_g(e_n)} without, {_g(e_nr)} with RFPT "
        f"(ratio {ratio1:.3g})",
        f"ratio ≥ {CLAIM1_MIN_RATIO:g}", _verdict(ratio1 >= CLAIM1_MIN_RATIO),
        {"max_error_without": e_n, "max_error_with": e_nr, "ratio": ratio1},
    ))

    # 2. nominal: parameters learned in the same way.
    theta_true = N.theta_true
    if theta_true is None:
        claims.append(Claim(2, "Without disturbances, the parameters are learned in a similar "
                               "way with or without RFPT (Fig. 2).",
                            "the true Θ is unknown", "-", "not evaluated"))
    else:
        norm = float(np.linalg.norm(theta_true))
        diff = float(np.linalg.norm(N.theta_hat[-1] - NR.theta_hat[-1])) / norm
        p0n, pTn = _final_parameter_error(N)
        p0r, pTr = _final_parameter_error(NR)
        ok = (diff < CLAIM2_MAX_DIFFERENCE and pTn * CLAIM2_MIN_REDUCTION <= p0n
              and pTr * CLAIM2_MIN_REDUCTION <= p0r)
        claims.append(Claim(
            2, "Without disturbances, the parameters are learned in a similar way with or "
               "without RFPT: the RFPT does not disturb identification (Fig. 2).",
            f"final Θ^ differ by {diff:.2%} of ‖Θ‖; ‖Θ^ − Θ‖/‖Θ‖ {_g(p0n)} → {_g(pTn)} "
            f"without, {_g(p0r)} → {_g(pTr)} with RFPT",
            f"difference < {CLAIM2_MAX_DIFFERENCE:.0%} and both errors ≥ "
            f"{CLAIM2_MIN_REDUCTION:g}× smaller than at start", _verdict(ok),
            {"difference": diff, "error_without": pTn, "error_with": pTr, "error_start": p0n},
        ))

    # 3. LuGre: RFPT far more precise after the transient; parameters mis-learned in both.
    e_l, e_lr = _max_error(L, tr), _max_error(LR, tr)
    ratio3 = e_l / e_lr
    tracking_ok = ratio3 >= CLAIM3_MIN_RATIO
    te_l, te_lr = _max_error(L, 0.0, tr), _max_error(LR, 0.0, tr)
    pT = {name: _final_parameter_error(results[name])[1] for name in PAPER_SCENARIOS}
    if theta_true is not None:
        norm = float(np.linalg.norm(theta_true))
        shift = float(np.linalg.norm(L.theta_hat[-1] - N.theta_hat[-1])) / norm
        shift_r = float(np.linalg.norm(LR.theta_hat[-1] - N.theta_hat[-1])) / norm
        mislearned = min(shift, shift_r) > CLAIM3_MIN_SHIFT
        params = (f"; the friction moves the final Θ^ away from paper-nominal's by "
                  f"{shift:.1%} of ‖Θ‖ without, {shift_r:.1%} with RFPT (final ‖Θ^ − Θ‖/‖Θ‖: "
                  f"{_g(pT['paper-lugre'])}, {_g(pT['paper-lugre-rfpt'])}; nominal runs "
                  f"{_g(pT['paper-nominal'])}, {_g(pT['paper-nominal-rfpt'])})")
        holds = ("yes" if tracking_ok and mislearned else "no" if not (tracking_ok or mislearned)
                 else f"partly (tracking {_verdict(tracking_ok)}, mis-learning "
                      f"{_verdict(mislearned)})")
    else:
        params, holds, mislearned, shift, shift_r = "", _verdict(tracking_ok), False, np.nan, np.nan
    claims.append(Claim(
        3, "With LuGre friction, the RFPT again makes tracking far more precise except in the "
           "initial transient (Fig. 3), while the parameters are mis-learned in both cases "
           "(Fig. 4).",
        f"max\\|e\\| over {window}: {_g(e_l)} without, {_g(e_lr)} with RFPT (ratio "
        f"{ratio3:.3g}); in the transient [0, {tr:g}] s: {_g(te_l)}, {_g(te_lr)}{params}",
        f"ratio ≥ {CLAIM3_MIN_RATIO:g}; both LuGre final Θ^ more than "
        f"{CLAIM3_MIN_SHIFT:.0%} of ‖Θ‖ away from paper-nominal's", holds,
        {"max_error_without": e_l, "max_error_with": e_lr, "ratio": ratio3,
         "parameter_error_without": pT["paper-lugre"], "parameter_error_with":
         pT["paper-lugre-rfpt"], "shift_without": shift, "shift_with": shift_r},
    ))

    # 4. Fig. 5-7: with RFPT the realised ddq follows the desired one.
    cart = int(PAPER_FROM_MODEL[2]) if tuple(L.joint_names) == ("cart", "beam", "hamper") \
        else L.n - 1
    g_l, g_lr = _ddq_gap_rms(L, tr), _ddq_gap_rms(LR, tr)
    c_l, c_lr = _ddq_gap_rms(L, tr, cart), _ddq_gap_rms(LR, tr, cart)
    ratio4 = g_l / g_lr
    claims.append(Claim(
        4, "Fig. 5-7 (LuGre): phase trajectories and tracking; with RFPT the realised "
           "acceleration stays close to the desired one (Fig. 7: q3).",
        f"RMS(ddq − ddq_des) over {window}, all joints: {_g(g_l)} without, {_g(g_lr)} with "
        f"RFPT (ratio {ratio4:.3g}); q3 alone: {_g(c_l)}, {_g(c_lr)} m/s² "
        f"(ratio {c_l / c_lr:.3g})",
        f"ratio ≥ {CLAIM4_MIN_RATIO:g}", _verdict(ratio4 >= CLAIM4_MIN_RATIO),
        {"rms_without": g_l, "rms_with": g_lr, "ratio": ratio4, "rms_q3_without": c_l,
         "rms_q3_with": c_lr},
    ))
    if incomplete:
        for claim in claims:
            claim.holds = "not evaluated"
            claim.measured += f" (runs not completed: {', '.join(incomplete)})"
    for claim in claims:
        if any(not np.isfinite(v) for k, v in claim.values.items() if "shift" not in k):
            claim.holds = "not evaluated"
    return claims


def paper_report_markdown(
    results: Mapping[str, SimulationResult],
    figures: Mapping[int, str] | None = None,
    *,
    wall_time: float | None = None,
) -> str:
    """The report of ``adaptive-rfpt paper``: the claims table, per-run numbers
    and the figures (``figures``: number -> file name relative to the report)."""
    claims = evaluate_claims(results)
    first = results[PAPER_SCENARIOS[0]]
    T = _duration(*(results[name] for name in PAPER_SCENARIOS))
    tr = transient_time(T)
    lines = [
        "# The paper's claims, reproduced",
        "",
        "Tar, Rudas, Dineva, Várkonyi-Kóczy: *Stabilization of a Modified Slotine-Li Adaptive "
        "Robot Controller by Robust Fixed Point Transformations*; scenarios of SPEC section 6 "
        f"run for {T:.3g} s with δt = {first.dt:g} s, explicit Euler, on the cart-beam-hamper. "
        f"Error statistics exclude the initial transient (the first {tr:g} s). "
        "Joints are in the paper's order: q1 beam [rad], q2 hamper [rad], q3 cart [m].",
        "",
    ]
    if T < 19.9:
        lines += ["> Note: the paper's runs last 20 s; this shorter run learns the parameters "
                  "for less time, so claims 2 and 3 may not hold yet.", ""]
    lines += ["| # | Claim | Measured | Criterion | Holds |", "|---|---|---|---|---|"]
    for c in claims:
        lines.append(f"| {c.number} | {c.text} | {c.measured} | {c.criterion} | {c.holds} |")
    lines += ["", "## Runs", "",
              "| scenario | status | max\\|e\\| q1, q2, q3 after the transient | "
              "RMS e q1, q2, q3 | ‖Θ^ − Θ‖/‖Θ‖ start → end | wall time [s] | real-time factor |",
              "|---|---|---|---|---|---|---|"]
    for name in PAPER_SCENARIOS:
        r = results[name]
        order = (list(PAPER_FROM_MODEL) if tuple(r.joint_names) == ("cart", "beam", "hamper")
                 else list(range(r.n)))
        mx = ", ".join(_g(x) for x in r.max_abs_error(tr)[order])
        rms = ", ".join(_g(x) for x in r.rms_error(tr)[order])
        p0, pT = _final_parameter_error(r)
        wall = r.metadata.get("wall_time", np.nan)
        rtf = r.metadata.get("real_time_factor", np.nan)
        lines.append(f"| {name} | {r.status} | {mx} | {rms} | {_g(p0)} → {_g(pT)} | "
                     f"{wall:.1f} | {rtf:.2f} |")
    c3 = claims[2]
    L, LR = results["paper-lugre"], results["paper-lugre-rfpt"]
    te_l, te_lr = _max_error(L, 0.0, tr), _max_error(LR, 0.0, tr)
    if np.isfinite(te_l) and np.isfinite(te_lr) and te_lr * CLAIM3_MIN_RATIO < te_l:
        lines += ["", f"Note on claim {c3.number}: the paper sees no improvement in the initial "
                      rf"transient; here the RFPT run's max\|e\| over [0, {tr:g}] s is "
                      f"{te_l / te_lr:.3g}× smaller as well ({_g(te_l)} vs {_g(te_lr)})."]
    if wall_time is not None:
        lines += ["", f"Total wall time of the command: {wall_time:.1f} s."]
    if figures:
        lines += ["", "## Figures", ""]
        captions = {
            1: "tracking error, no disturbance", 2: "parameters Θ1..Θ5, no disturbance",
            3: "tracking error, LuGre friction", 4: "parameters, LuGre friction",
            5: "phase trajectories, LuGre friction", 6: "trajectory tracking, LuGre friction",
            7: "ddq3 realised / desired / deformed, LuGre with RFPT (zoomed below)",
        }
        for number in sorted(figures):
            upper_lower = ("" if number == 7 else " (upper: without RFPT, lower: with RFPT)")
            lines += [f"**Figure {number}**: {captions.get(number, PAPER_FIGURES[number][0])}"
                      f"{upper_lower}", "", f"![Figure {number}]({figures[number]})", ""]
    return "\n".join(lines).rstrip() + "\n"
