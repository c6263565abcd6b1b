"""What ``adaptive-rfpt identify`` writes: ``parameters.toml``, ``report.md``,
``torque.png`` (measured against predicted torque on the held-out samples)
and ``identified.urdf`` (:mod:`.urdf_writer`)."""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any

import numpy as np

from ..atomic import atomic_path, write_atomic
from ..dynamics.joint_columns import SUFFIXES, joint_column_name
from ..dynamics.mujoco_dynamics import locked_joint_names, robot_urdf_text
from ..dynamics.physical_space import LINK_PARAMETERS
from .pipeline import Identification
from .urdf_writer import identified_urdf

PARAMETERS, REPORT, FIGURE, URDF = "parameters.toml", "report.md", "torque.png", "identified.urdf"
#: Format of ``parameters.toml`` (its ``format`` key).
FORMAT = "adaptive_rfpt identified parameters 1"


# -- parameters.toml -----------------------------------------------------------------


def _toml_value(x: Any) -> str:
    if isinstance(x, bool):
        return "true" if x else "false"
    if isinstance(x, (int, np.integer)):
        return str(int(x))
    if isinstance(x, (float, np.floating)):
        x = float(x)
        if math.isnan(x):
            return "nan"
        if math.isinf(x):
            return "inf" if x > 0 else "-inf"
        return repr(x)
    if isinstance(x, str):
        return '"' + x.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(x, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in x) + "]"
    raise TypeError(f"no TOML form for {type(x).__name__}")


def _key(name: str) -> str:
    return _toml_value(name)


def parameters_toml(ident: Identification, source: str) -> str:
    """The text of ``parameters.toml``.

    ``[parameters."NAME"]``: each parameter of the identified space by its name
    (base combinations, ``<joint>.F_v``, ``<joint>.F_c``, ``<joint>.I_a``) with
    the weighted least-squares ``value``, its ``std`` and ``relative_std``
    [%], and ``physical``: the consistent fit's value. ``[links."JOINT"]``: the
    consistent fit's link parameters (``m, mcx, ..., Izz``, inertia about the
    joint frame); ``[joints."JOINT"]``: its friction and armature.
    """
    s = ident.settings
    lines = [f"# identified by adaptive-rfpt identify from {source}",
             f"format = {_toml_value(FORMAT)}",
             f"robot = {_toml_value(ident.robot.name)}",
             f"space = {_toml_value(s.space)}",
             f"joint_names = {_toml_value(list(ident.robot.joint_names))}",
             f"estimator = {_toml_value('weighted least squares')}",
             f"condition_number = {_toml_value(ident.wls.condition)}",
             "",
             "[columns]",
             f"armature = {_toml_value(s.armature)}",
             f"viscous = {_toml_value(s.friction)}",
             f"coulomb = {_toml_value(s.friction)}",
             ""]
    poorly = set(int(k) for k in ident.wls.poorly_excited())
    rel = ident.wls.relative_std
    for k, name in enumerate(ident.space.names):
        lines.append(f"[parameters.{_key(name)}]")
        lines.append(f"value = {_toml_value(ident.wls.theta[k])}")
        lines.append(f"std = {_toml_value(ident.wls.std[k])}")
        lines.append(f"relative_std = {_toml_value(rel[k])}")
        if ident.physical_theta is not None:
            lines.append(f"physical = {_toml_value(ident.physical_theta[k])}")
        if k in poorly:
            lines.append("identifiable = false")
        lines.append("")
    if ident.physical is not None:
        theta = ident.physical.theta_parent
        names = ident.parent.names
        for j, joint in enumerate(ident.robot.joint_names):
            lines.append(f"[links.{_key(joint)}]")
            for p in range(LINK_PARAMETERS):
                short = names[LINK_PARAMETERS * j + p].rsplit(".", 1)[-1]
                lines.append(f"{short} = {_toml_value(theta[LINK_PARAMETERS * j + p])}")
            lines.append("")
        columns = ident.parent.joint_columns
        offset = ident.parent.dim - len(columns)
        by_joint: dict[str, list[str]] = {}
        for m, (j, kind, _) in enumerate(columns):
            joint = ident.robot.joint_names[j]
            by_joint.setdefault(joint, []).append(
                f"{SUFFIXES[kind]} = {_toml_value(theta[offset + m])}")
        for joint, entries in by_joint.items():
            lines += [f"[joints.{_key(joint)}]", *entries, ""]
    return "\n".join(lines)


# -- report.md -------------------------------------------------------------------------


def _row(*cells) -> str:
    return "| " + " | ".join(str(c) for c in cells) + " |"


def report_markdown(ident: Identification, source: str) -> str:
    """The text of ``report.md``."""
    st = ident.states
    names = ident.robot.joint_names
    lines = [f"# Identification of {ident.robot.name} from {source}", ""]
    derived = ", ".join(st.derived) if st.derived else "none (the log has dq and ddq)"
    t = ident.t
    lines += [
        f"- samples used: {len(t)} ({t[0]:.4g} s to {t[-1]:.4g} s), "
        f"{st.edge} dropped at each end by the filter"
        + (", resampled onto an even grid" if st.resampled else ""),
        f"- derived by filtering: {derived}"
        + (f" (Butterworth, cutoff {ident.settings.cutoff:g} Hz, zero phase)"
           if st.derived else ""),
        f"- fitted: the first {ident.fit_samples} samples (every {ident.fit_stride}"
        f"{'st' if ident.fit_stride == 1 else 'th'}); held out: the last "
        f"{len(t) - ident.fit_samples} ({100 * ident.settings.holdout:g} %)"
        + ("; torques and regressor filtered alike (parallel filtering): the held-out "
           "errors are against the filtered torque, the raw column against the logged one"
           if st.filtered else ""),
        f"- parameter space: {ident.settings.space}, {ident.space.dim} parameters",
        f"- condition number of the column-scaled weighted regressor: {ident.wls.condition:.4g}",
        "",
        "## Fit per joint", "",
        _row("joint", "torque RMS [N m]", "fit RMS error", "relative", "held-out RMS error",
             "relative", "held-out RMS error, raw torque", "weight 1/σ"),
        _row(*["---"] * 8)]
    weights = 1.0 / np.maximum(ident.wls.sigma, 1e-300)
    held_scale = np.sqrt(np.mean(ident.held_tau ** 2, axis=0))
    for j, joint in enumerate(names):
        lines.append(_row(joint, f"{ident.fit_torque_rms[j]:.4g}", f"{ident.fit_rms[j]:.4g}",
                          f"{ident.fit_rms[j] / max(ident.fit_torque_rms[j], 1e-300):.3g}",
                          f"{ident.held_rms[j]:.4g}",
                          f"{ident.held_rms[j] / max(held_scale[j], 1e-300):.3g}",
                          f"{ident.held_raw_rms[j]:.4g}", f"{weights[j]:.4g}"))
    if ident.physical is not None:
        lines += ["", "## Physically consistent fit against the unconstrained one", "",
                  _row("joint", "held-out RMS, least squares", "held-out RMS, physical",
                       "ratio"), _row(*["---"] * 4)]
        for j, joint in enumerate(names):
            a, b = ident.held_rms[j], ident.physical_held_rms[j]
            lines.append(_row(joint, f"{a:.4g}", f"{b:.4g}", f"{b / max(a, 1e-300):.3g}"))
        total = float(np.linalg.norm(ident.physical_held_rms) /
                      max(np.linalg.norm(ident.held_rms), 1e-300))
        eig = ident.physical.min_eigenvalues
        smallest = float(np.min(eig)) if eig.size else float("nan")
        verdict = ("Every link is a physical body" if eig.size and smallest > 0.0
                   else "NOT every link is a physical body")
        lines += ["", f"Held-out RMS over all joints, physical / least squares: {total:.4g}. "
                  f"{verdict}: smallest eigenvalue of a link's pseudo-inertia "
                  f"{smallest:.4g} kg m². Optimiser: {ident.physical.message} "
                  f"({ident.physical.iterations} evaluations)."]
    lines += ["", "## Parameters", "",
              _row("parameter", "value", "std", "relative std [%]", "physical"),
              _row(*["---"] * 5)]
    rel = ident.wls.relative_std
    for k, name in enumerate(ident.space.names):
        phys = "" if ident.physical_theta is None else f"{ident.physical_theta[k]:.6g}"
        lines.append(_row(f"`{name}`", f"{ident.wls.theta[k]:.6g}", f"{ident.wls.std[k]:.3g}",
                          f"{rel[k]:.3g}", phys))
    poorly = ident.poorly_identified()
    if poorly:
        lines += ["", "## Not excited by the log", "",
                  "These parameters' columns are (nearly) combinations of the others over "
                  "this log; their values are not identified:", ""]
        lines += [f"- `{name}`: relative std {rel_std:.3g} %" for name, rel_std in poorly]
    if ident.notes:
        lines += ["", "## Notes", "", *[f"- {note}" for note in ident.notes]]
    return "\n".join(lines) + "\n"


# -- the figure ------------------------------------------------------------------------


def write_torque_figure(ident: Identification, path: str | os.PathLike) -> Path:
    """Measured against predicted torque per joint on the held-out samples."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    n = ident.robot.n
    fig = Figure(figsize=(7.0, 1.4 * n + 0.6))
    FigureCanvasAgg(fig)
    axes = fig.subplots(n, 1, sharex=True, squeeze=False)[:, 0]
    for j, ax in enumerate(axes):
        ax.plot(ident.held_t, ident.held_tau[:, j], color="0.6", lw=0.8, label="measured")
        ax.plot(ident.held_t, ident.held_prediction[:, j], color="C0", lw=0.9,
                label="least squares")
        if ident.physical_prediction is not None:
            ax.plot(ident.held_t, ident.physical_prediction[:, j], color="C3", lw=0.8,
                    ls="--", label="physical")
        ax.set_ylabel(f"{ident.robot.joint_names[j]}\n[N m]", fontsize=7)
        ax.tick_params(labelsize=7)
    axes[0].legend(fontsize=7, loc="upper right", ncol=3)
    axes[-1].set_xlabel("t [s] (held-out part of the log)", fontsize=8)
    fig.tight_layout()
    path = Path(path)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=120, format="png")
    return path


# -- identified.urdf -------------------------------------------------------------------


def urdf_text(ident: Identification) -> str | None:
    """The text of ``identified.urdf`` (None without a physically consistent fit)."""
    if ident.physical is None:
        return None
    theta = ident.physical.theta_parent
    n = ident.robot.n
    phi = theta[:LINK_PARAMETERS * n]
    columns = ident.parent.joint_columns
    offset = ident.parent.dim - len(columns)
    values = {joint_column_name(ident.robot.joint_names[j], kind): theta[offset + m]
              for m, (j, kind, _) in enumerate(columns)}
    friction = {}
    for joint in ident.robot.joint_names:
        fv, fc = values.get(f"{joint}.F_v"), values.get(f"{joint}.F_c")
        if fv is not None or fc is not None:
            friction[joint] = (float(fv or 0.0), float(fc or 0.0))
    return identified_urdf(robot_urdf_text(ident.robot), ident.robot.joint_names, phi,
                           friction=friction, locked_joints=locked_joint_names(ident.robot))


def write_outputs(ident: Identification, out: str | os.PathLike, source: str, *,
                  figure: bool = True) -> list[str]:
    """Write every output into ``out`` (created); returns the names written."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    write_atomic(out / PARAMETERS, parameters_toml(ident, source))
    written.append(PARAMETERS)
    text = urdf_text(ident)
    if text is not None:
        write_atomic(out / URDF, text)
        written.append(URDF)
    if figure:
        write_torque_figure(ident, out / FIGURE)
        written.append(FIGURE)
    write_atomic(out / REPORT, report_markdown(ident, source))
    written.append(REPORT)
    return written


__all__ = ["FIGURE", "FORMAT", "PARAMETERS", "REPORT", "URDF", "parameters_toml",
           "report_markdown", "urdf_text", "write_outputs", "write_torque_figure"]
