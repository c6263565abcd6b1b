"""What ``adaptive-rfpt run`` prints about a result: the summary table and the
lines about saturation, sensor faults, plant events and the RFPT's monitor."""

from __future__ import annotations

import math


def reliability_lines(result) -> tuple[list[str], list[str]]:
    """``(info, warnings)``: lines about saturation, sensor faults, plant events and
    the RFPT's convergence monitor of a result (empty when none applies)."""
    meta = result.metadata
    info: list[str] = []
    warn: list[str] = []
    sat = meta.get("saturation")
    if sat:
        hits = [(name, count) for name, count in zip(result.joint_names,
                                                     sat.get("saturated_cycles", []),
                                                     strict=False) if count]
        cycles = max(int(sat.get("cycles", 0)), 1)
        if hits:
            info.append("torque saturation (effort limits of the URDF): " + ", ".join(
                f"{name} {count} cycles ({100 * count / cycles:.2g} %)" for name, count in hits)
                + f"; first at t = {sat.get('first_time'):.4g} s")
        else:
            info.append("torque saturation: on, no joint reached its effort limit")
    faults = meta.get("sensor_faults")
    if faults:
        detected = ", ".join(f"{k} {v}" for k, v in faults["detected"].items() if v)
        info.append(f"sensor faults (joint-cycles): detected {detected or 'none'}, "
                    f"held {sum(faults['held_cycles'])} ({faults['policy']}), "
                    f"undetected {faults['undetected']}")
    for event in meta.get("events", []):
        info.append(f"plant event: {event.get('type')} of {event.get('mass'):g} kg at "
                    f"t = {event.get('applied_at', event.get('time')):.4g} s")
    monitor = meta.get("rfpt_monitor")
    if monitor and monitor.get("count"):
        warn.append(f"the RFPT left its convergence region {monitor['count']} time(s), first at "
                    f"t = {monitor['first_time']:.4g} s (|h| rising for >= {monitor['window']} "
                    f"cycles by >= {monitor['growth']:g}x); fallback: {monitor['fallback']}"
                    + (" (set rfpt_monitor.fallback = 'off' or 'reset' to act on it)"
                       if monitor["fallback"] == "none" else ""))
    return info, warn


def _display_order(result) -> tuple[list[int], list[str]]:
    """Joint columns and labels as presented: paper order for the cart-beam-hamper."""
    from ..robots.cart_beam_hamper import JOINT_NAMES, PAPER_FROM_MODEL

    if tuple(result.joint_names) == tuple(JOINT_NAMES):
        units = {"cart": "m", "beam": "rad", "hamper": "rad"}
        order = [int(i) for i in PAPER_FROM_MODEL]
        return order, [f"q{k + 1} {result.joint_names[i]} [{units[result.joint_names[i]]}]"
                       for k, i in enumerate(order)]
    return list(range(result.n)), list(result.joint_names)


def format_summary(result, transient: float) -> str:
    """The short table ``adaptive-rfpt run`` prints (ASCII)."""
    order, labels = _display_order(result)
    mx = result.max_abs_error(transient)
    rms = result.rms_error(transient)
    width = max(12, *(len(label) for label in labels))
    lines = []
    meta = result.metadata
    head = f"{meta.get('scenario', {}).get('name', 'run')}: {result.status}"
    if "wall_time" in meta:
        head += (f", {float(result.t[-1]) if len(result.t) else 0.0:.4g} s simulated in "
                 f"{meta['wall_time']:.2f} s wall time (real-time factor "
                 f"{meta.get('real_time_factor', float('nan')):.2f})")
    lines.append(head)
    lines.append(f"tracking error after the transient (t >= {transient:g} s):")
    lines.append(f"  {'joint':<{width}}  {'max |e|':>10}  {'RMS e':>10}")
    for col, label in zip(order, labels, strict=True):
        lines.append(f"  {label:<{width}}  {mx[col]:>10.3e}  {rms[col]:>10.3e}")
    perr = result.parameter_error()
    if perr is not None and len(perr):
        lines.append(f"parameter error |Theta^ - Theta|/|Theta|: {perr[0]:.4g} at start, "
                     f"{perr[-1]:.4g} at the end")
    return "\n".join(lines)


_ASCII = str.maketrans({"≥": ">=", "≤": "<=", "×": "x", "‖": "|", "Θ": "Theta", "−": "-",
                        "→": "->", "δ": "d"})


def ascii_text(text: str) -> str:
    """Console text without the report's mathematical symbols."""
    return text.replace("\\|", "|").translate(_ASCII)


def json_safe(value):
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_safe(v) for v in value]
    return value
