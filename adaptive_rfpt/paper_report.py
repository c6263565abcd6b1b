"""Check the paper's four claims (docs/method.md §13) on the four paper runs.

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

from .dynamics import COULOMB_SCALE
from .plotting import PAPER_FIGURES, transient_time
from .robots.cart_beam_hamper import PAPER_FROM_MODEL
from .simulation.result import SimulationResult

#: The four paper scenarios, in the order of docs/method.md §13.
PAPER_SCENARIOS = ("paper-nominal", "paper-nominal-rfpt", "paper-lugre", "paper-lugre-rfpt")

#: Claim 1: max |e| after the transient, without / with RFPT, at least this ratio.
CLAIM1_MIN_RATIO = 20.0
#: Claim 2: the two final estimates differ by less than this fraction of ‖Θ‖ ...
CLAIM2_MAX_DIFFERENCE = 0.01
#: ... and both relative parameter errors fall at least this factor below their start.
CLAIM2_MIN_REDUCTION = 5.0
#: Claim 3: max |e| after the transient, LuGre without / with RFPT, at least this ratio;
#: "except in the initial transient": there the RFPT run's max |e| is the larger one.
CLAIM3_MIN_RATIO = 5.0
#: Claim 3, Fig. 4 (mis-learning), on the long runs: both LuGre runs' Θ^1 ends more than
#: this fraction off Θ1 ...
CLAIM3_MISLEARNED = 0.10
#: ... while the undisturbed RFPT run's Θ^1 ends within this fraction of Θ1.
CLAIM3_LEARNED = 0.01
#: The scenarios of the long runs that check the mis-learning (Θ^ keeps moving after
#: 20 s: at 20 s every run's Θ^1 is still about 20 % off).
LONG_SCENARIOS = ("paper-nominal-rfpt", "paper-lugre", "paper-lugre-rfpt")
#: Their duration: the paper's runs are 20 s; the mis-learning is judged at 60 s.
LONG_DURATION = 60.0
#: Claim 4: RMS(ddq − ddq_des) over all joints after the transient (LuGre), without /
#: with RFPT, at least this ratio (tests/test_paper_claims.py uses the same criteria).
CLAIM4_MIN_RATIO = 5.0
#: Beyond the paper (docs/method.md §15): the LuGre RFPT run with friction columns in
#: the parameter space, run as long as the long runs and compared with ...
EXTENSION_SCENARIO = "paper-lugre-friction"
#: ... the same run without them.
EXTENSION_BASELINE = "paper-lugre-rfpt"
#: Statuses of runs that ran to their end (a run that lost tracking is judged too).
FINISHED = ("completed", "lost-tracking")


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


def _paper_order(result: SimulationResult) -> list[int]:
    """Columns in the paper's joint order (model order for other robots)."""
    if tuple(result.joint_names) == ("cart", "beam", "hamper"):
        return [int(i) for i in PAPER_FROM_MODEL]
    return list(range(result.n))


def _verdict(ok: bool) -> str:
    return "yes" if ok else "no"


def _g(x: float) -> str:
    return f"{x:.3g}"


def mislearning(long_results: Mapping[str, SimulationResult] | None) -> dict[str, float] | None:
    """Relative error of the final Θ^1 of the long runs (:data:`LONG_SCENARIOS`), keys
    ``nominal_rfpt``, ``lugre``, ``lugre_rfpt``, and their ``duration`` [s]; None
    without them (or when a run did not complete or has no true Θ)."""
    if not long_results or any(name not in long_results for name in LONG_SCENARIOS):
        return None
    runs = [long_results[name] for name in LONG_SCENARIOS]
    if any(r.status not in FINISHED or r.theta_true is None or not len(r.t) for r in runs):
        return None
    errors = [abs(r.theta_hat[-1][0] - r.theta_true[0]) / abs(r.theta_true[0]) for r in runs]
    out = dict(zip(("nominal_rfpt", "lugre", "lugre_rfpt"), map(float, errors), strict=True))
    out["duration"] = _duration(*runs)
    return out


def evaluate_claims(results: Mapping[str, SimulationResult],
                    long_results: Mapping[str, SimulationResult] | None = None) -> list[Claim]:
    """The four claims measured on ``results`` (keys: :data:`PAPER_SCENARIOS`);
    ``long_results`` (keys: :data:`LONG_SCENARIOS`, :data:`LONG_DURATION` s runs)
    add the mis-learning of Fig. 4 to claim 3."""
    missing = [name for name in PAPER_SCENARIOS if name not in results]
    if missing:
        raise KeyError(f"the claims need the results of {', '.join(missing)}")
    N, NR, L, LR = (results[name] for name in PAPER_SCENARIOS)
    incomplete = [name for name in PAPER_SCENARIOS if results[name].status not in FINISHED]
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

    # 3. LuGre: RFPT far more precise after the transient, not in it; Θ mis-learned in both.
    e_l, e_lr = _max_error(L, tr), _max_error(LR, tr)
    ratio3 = e_l / e_lr
    tracking_ok = ratio3 >= CLAIM3_MIN_RATIO
    te_l, te_lr = _max_error(L, 0.0, tr), _max_error(LR, 0.0, tr)
    transient_ok = te_lr > te_l
    parts = [("tracking", tracking_ok), ("transient", transient_ok)]
    measured = (f"max\\|e\\| over {window}: {_g(e_l)} without, {_g(e_lr)} with RFPT (ratio "
                f"{ratio3:.3g}); in the transient [0, {tr:g}] s: {_g(te_l)} without, "
                f"{_g(te_lr)} with RFPT ({te_lr / te_l:.3g}×)")
    values = {"max_error_without": e_l, "max_error_with": e_lr, "ratio": ratio3,
              "transient_without": te_l, "transient_with": te_lr}
    criterion = (f"ratio ≥ {CLAIM3_MIN_RATIO:g}; in the transient the RFPT run's max\\|e\\| "
                 "is the larger")
    learning = mislearning(long_results)
    if learning is not None:
        ok = (min(learning["lugre"], learning["lugre_rfpt"]) > CLAIM3_MISLEARNED
              and learning["nominal_rfpt"] < CLAIM3_LEARNED)
        parts.append(("mis-learning", ok))
        measured += (f"; at {learning['duration']:.3g} s Θ^1 is {learning['lugre']:.1%} off Θ1 "
                     f"without, {learning['lugre_rfpt']:.1%} with RFPT, and "
                     f"{learning['nominal_rfpt']:.2%} off without friction (RFPT)")
        criterion += (f"; at {learning['duration']:.3g} s both LuGre Θ^1 more than "
                      f"{CLAIM3_MISLEARNED:.0%} off, the undisturbed RFPT run's within "
                      f"{CLAIM3_LEARNED:.0%}")
        values.update({f"theta1_error_{k}": v for k, v in learning.items() if k != "duration"})
    else:
        measured += "; mis-learning (Fig. 4): not evaluated, no long runs"
    if all(ok for _, ok in parts):
        holds = "yes"
    elif not any(ok for _, ok in parts):
        holds = "no"
    else:
        holds = "partly (" + ", ".join(f"{name} {_verdict(ok)}" for name, ok in parts) + ")"
    claims.append(Claim(
        3, "With LuGre friction, the RFPT again makes tracking far more precise except in the "
           "initial transient (Fig. 3), while the parameters are mis-learned in both cases "
           "(Fig. 4).", measured, criterion, holds, values))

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
        if any(not np.isfinite(v) for v in claim.values.values()):
            claim.holds = "not evaluated"
    return claims


def friction_extension(long_results: Mapping[str, SimulationResult] | None
                       ) -> dict[str, dict[str, float | list[float]]] | None:
    """Beyond the paper (docs/method.md §15): the long runs of
    :data:`EXTENSION_BASELINE` (no friction columns) and :data:`EXTENSION_SCENARIO`
    (viscous and Coulomb columns at the cart) compared, per run: ``theta_error``
    (the final relative error of Θ^1..Θ^5, each), ``theta_norm_error``
    (``‖Θ^1..5 − Θ‖/‖Θ‖``), ``friction`` (the final friction estimates) and
    ``friction_true`` (LuGre's steady-sliding equivalents ``σ2``, ``Fc``),
    ``early`` and ``late`` (max |e| per joint in paper order over [transient, T/3]
    and [T/2, T], the 20-s run's [2, 20] s and [30, 60] s at 60 s), ``windows``;
    None without both runs."""
    if not long_results or any(name not in long_results
                               for name in (EXTENSION_BASELINE, EXTENSION_SCENARIO)):
        return None
    out: dict[str, dict[str, float | list[float]]] = {}
    for name in (EXTENSION_BASELINE, EXTENSION_SCENARIO):
        r = long_results[name]
        if r.status not in FINISHED or r.theta_true is None or len(r.t) < 2:
            return None
        T = _duration(r)
        early, late = (transient_time(T / 3), T / 3), (T / 2, T)
        final, true = r.theta_hat[-1], r.theta_true
        order = _paper_order(r)
        out[name] = {
            "theta_error": ((final[:5] - true[:5]) / true[:5]).tolist(),
            "theta_norm_error": float(np.linalg.norm(final[:5] - true[:5])
                                      / np.linalg.norm(true[:5])),
            "friction": final[5:].tolist(), "friction_true": true[5:].tolist(),
            "friction_names": list(r.parameter_names[5:]),
            "early": r.max_abs_error(*early)[order].tolist(),
            "late": r.max_abs_error(*late)[order].tolist(),
            "windows": [*early, *late], "duration": T,
            "coulomb_scale": _coulomb_scale(r),
        }
    return out


def _coulomb_scale(result: SimulationResult) -> float:
    """The smooth sign's velocity scale of the run's Coulomb columns (docs/method.md §15)."""
    space = (result.metadata.get("scenario") or {}).get("parameter_space")
    scale = space.get("coulomb_scale") if isinstance(space, dict) else None
    return float(COULOMB_SCALE if scale is None else scale)


def extension_markdown(long_results: Mapping[str, SimulationResult] | None,
                       figure: str | None = None) -> list[str]:
    """The report's extension section (lines; none without the two long runs)."""
    data = friction_extension(long_results)
    if data is None:
        return []
    base, ext = data[EXTENSION_BASELINE], data[EXTENSION_SCENARIO]
    a, b, c, d = base["windows"]
    T = base["duration"]

    def percents(values) -> str:
        return ", ".join(f"{x:+.2%}" for x in values)

    def errors(values) -> str:
        return ", ".join(_g(x) for x in values)

    friction = ", ".join(f"{name} = {x:.4g} (LuGre equivalent {t:g})" for name, x, t in zip(
        ext["friction_names"], ext["friction"], ext["friction_true"], strict=True))
    equivalents = " and ".join(f"`{name} = {t:g}`" for name, t in zip(
        ext["friction_names"], ext["friction_true"], strict=True))
    lines = [
        "", "## Beyond the paper: friction in the parameter space", "",
        f"`{EXTENSION_SCENARIO}` is `{EXTENSION_BASELINE}` whose parameter space also has a "
        "viscous column `cart.F_v` (`dq` of the cart; `v` in the Slotine-Li torque) and a "
        f"Coulomb column `cart.F_c` (`tanh(dq / {ext['coulomb_scale']:g})`) after Θ1..Θ5, "
        "both estimated from 0 (docs/method.md §15). The plant's LuGre friction has no "
        "such parameters; its steady-sliding equivalents (`F_v = σ2`, `F_c = Fc`) are "
        f"{equivalents}. "
        f"Both runs last {T:.3g} s (the long runs); errors in paper order q1, q2, q3.", "",
        f"| | {EXTENSION_BASELINE} | {EXTENSION_SCENARIO} |", "|---|---|---|",
        f"| final (Θ^i − Θi)/Θi, i = 1..5 | {percents(base['theta_error'])} | "
        f"{percents(ext['theta_error'])} |",
        f"| ‖Θ^1..5 − Θ‖/‖Θ‖ at the end | {base['theta_norm_error']:.3%} | "
        f"{ext['theta_norm_error']:.3%} |",
        f"| learned friction | - | {friction} |",
        f"| max\\|e\\| over [{a:g}, {b:.3g}] s | {errors(base['early'])} | "
        f"{errors(ext['early'])} |",
        f"| max\\|e\\| over [{c:.3g}, {d:.3g}] s | {errors(base['late'])} | "
        f"{errors(ext['late'])} |",
    ]
    if figure:
        lines += ["", "**Figure E1**: Θ^i/Θi without (upper) and with (middle) the friction "
                      "columns, and the friction estimates with their LuGre equivalents "
                      "(dotted, lower)", "", f"![Figure E1]({figure})"]
    return lines


def paper_report_markdown(
    results: Mapping[str, SimulationResult],
    figures: Mapping[int, str] | None = None,
    *,
    wall_time: float | None = None,
    long_results: Mapping[str, SimulationResult] | None = None,
    extension_figure: str | None = None,
) -> str:
    """The report of ``adaptive-rfpt paper``: the claims table, per-run numbers
    and the figures (``figures``: number -> file name relative to the report);
    ``long_results``: see :func:`evaluate_claims`; with the long run of
    :data:`EXTENSION_SCENARIO` among them, an extension section
    (:func:`extension_markdown`, its figure ``extension_figure``)."""
    claims = evaluate_claims(results, long_results)
    first = results[PAPER_SCENARIOS[0]]
    T = _duration(*(results[name] for name in PAPER_SCENARIOS))
    tr = transient_time(T)
    lines = [
        "# The paper's claims, reproduced",
        "",
        "Tar, Rudas, Dineva, Várkonyi-Kóczy: *Stabilization of a Modified Slotine-Li Adaptive "
        "Robot Controller by Robust Fixed Point Transformations*; scenarios of "
        f"docs/method.md §13 run for {T:.3g} s with δt = {first.dt:g} s, explicit Euler, on "
        "the cart-beam-hamper. "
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
              "All runs start at rest, q = dq = 0 (docs/method.md §12). max\\|e\\| per joint "
              f"in the transient [0, {tr:g}] s and after it.", "",
              "| scenario | status | max\\|e\\| q1, q2, q3 in the transient | "
              "max\\|e\\| q1, q2, q3 after the transient | RMS e q1, q2, q3 | "
              "‖Θ^ − Θ‖/‖Θ‖ start → end | wall time [s] "
              "| real-time factor |",
              "|---|---|---|---|---|---|---|---|"]
    for name in PAPER_SCENARIOS:
        r = results[name]
        order = _paper_order(r)
        mx0 = ", ".join(_g(x) for x in r.max_abs_error(0.0, tr)[order])
        mx = ", ".join(_g(x) for x in r.max_abs_error(tr)[order])
        rms = ", ".join(_g(x) for x in r.rms_error(tr)[order])
        p0, pT = _final_parameter_error(r)
        wall = r.metadata.get("wall_time", np.nan)
        rtf = r.metadata.get("real_time_factor", np.nan)
        lines.append(f"| {name} | {r.status} | {mx0} | {mx} | {rms} | {_g(p0)} → {_g(pT)} | "
                     f"{wall:.1f} | {rtf:.2f} |")
    if long_results:
        lines += ["", "## Long runs (mis-learning, Fig. 4)", "",
                  "| scenario | duration [s] | final Θ^1 .. Θ^5 | Θ^1 off Θ1 | "
                  "max\\|e\\| q1, q2, q3 over the last half |", "|---|---|---|---|---|"]
        for name, r in long_results.items():
            if not len(r.t):
                continue
            T_r = _duration(r)
            order = _paper_order(r)
            theta = ", ".join(f"{x:.4g}" for x in r.theta_hat[-1][:5])
            off = (f"{abs(r.theta_hat[-1][0] - r.theta_true[0]) / abs(r.theta_true[0]):.2%}"
                   if r.theta_true is not None else "-")
            late = ", ".join(_g(x) for x in r.max_abs_error(T_r / 2)[order])
            lines.append(f"| {name} | {T_r:.3g} | {theta} | {off} | {late} |")
    lines += extension_markdown(long_results, extension_figure)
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
