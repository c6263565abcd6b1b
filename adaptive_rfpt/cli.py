"""The command line ``adaptive-rfpt``: run scenarios, reproduce the paper, plot, replay.

Commands (``adaptive-rfpt COMMAND --help`` shows each one's options and an
example)::

    adaptive-rfpt run [NAME | FILE.toml] [options]   simulate one scenario
    adaptive-rfpt run --from-result RESULT.npz      re-run the scenario a result stored
    adaptive-rfpt paper [--out DIR] [--duration S]  the paper's Figures 1-7 and report
    adaptive-rfpt plot RESULT.npz [--out DIR]       figures of a saved result
    adaptive-rfpt replay RESULT.npz [--live] ...    Meshcat replay (HTML file or live)
    adaptive-rfpt robots                            robots available
    adaptive-rfpt scenarios [--show NAME]           built-in scenarios (as TOML)
    adaptive-rfpt sweep FILE.toml --out DIR         a parameter sweep (adaptive_rfpt.sweeps)

Exit codes: 0 success; 1 a simulation diverged (its partial result is saved);
2 bad usage or input; 130 interrupted (Ctrl-C; a run saves its partial result).
"""

from __future__ import annotations

import argparse
import contextlib
import copy
import difflib
import json
import math
import os
import re
import sys
import time
import warnings
from pathlib import Path
from typing import Any

from . import __version__
from .errors import InputError

#: Exit codes.
EXIT_OK = 0
EXIT_DIVERGED = 1
EXIT_USAGE = 2
EXIT_INTERRUPTED = 130

#: The scenario ``adaptive-rfpt run`` runs without an argument.
DEFAULT_SCENARIO = "paper-nominal-rfpt"
#: Scenario fields that belong to a robot (reset when ``--robot`` changes it).
_ROBOT_FIELDS = ("model", "trajectory", "parameter_space", "disturbances", "plant_engine",
                 "gains", "safeguard", "initial_state")
#: Shorthands of ``--friction`` types.
_FRICTION_TYPES = {"lugre": "lugre", "viscous": "viscous-coulomb",
                   "viscous-coulomb": "viscous-coulomb"}
#: Positional values of ``--friction`` after the joints, per type.
_FRICTION_POSITIONAL = {"lugre": (), "viscous-coulomb": ("viscous", "coulomb", "v_eps")}


class CLIError(InputError):
    """Bad usage or input: printed as ``adaptive-rfpt: error: ...``, exit code 2."""


# -- small helpers -----------------------------------------------------------------


def _say(args, *parts: Any) -> None:
    if not getattr(args, "quiet", False):
        print(*parts, flush=True)


def _error(message: str) -> None:
    print(f"adaptive-rfpt: error: {message}", file=sys.stderr, flush=True)


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(value) or value <= 0.0:
        raise argparse.ArgumentTypeError(f"must be a positive finite number, got {text!r}")
    return value


def _nonnegative_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(value) or value < 0.0:
        raise argparse.ArgumentTypeError(f"must be a finite number >= 0, got {text!r}")
    return value


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {text!r}")
    return value


def parse_friction(text: str) -> list[dict[str, Any]]:
    """One ``--friction`` value as scenario disturbances (a list: empty for ``none``).

    ``TYPE:JOINTS[:VALUE...][:KEY=VALUE,...]``: TYPE ``lugre`` or ``viscous``
    (``viscous-coulomb``), JOINTS comma-separated joint names or model indices;
    ``viscous`` takes the values ``b`` [N s/m or N m s/rad], then the Coulomb
    level and its smoothing velocity in order; ``KEY=VALUE`` sets any parameter
    of the friction model (``sigma0, sigma1, sigma2, Fc, Fs, vs`` for LuGre;
    ``viscous, coulomb, v_eps``).
    """
    from .scenario_files import DISTURBANCE_TYPES

    text = text.strip()
    if text.lower() == "none":
        return []
    parts = text.split(":")
    kind = _FRICTION_TYPES.get(parts[0].strip().lower())
    if kind is None:
        raise argparse.ArgumentTypeError(
            f"unknown friction type {parts[0]!r} in {text!r}: lugre or viscous "
            "(e.g. lugre:cart, viscous:0:2.5, none)")
    if len(parts) < 2 or not parts[1].strip():
        raise argparse.ArgumentTypeError(f"{text!r} names no joint: write {parts[0]}:JOINT")
    joints: list[Any] = []
    for j in parts[1].split(","):
        j = j.strip()
        if not j:
            raise argparse.ArgumentTypeError(f"empty joint name in {text!r}")
        joints.append(int(j) if j.isdigit() else j)
    spec: dict[str, Any] = {"type": kind, "joints": joints}
    allowed = [f for f in DISTURBANCE_TYPES[kind].__dataclass_fields__ if f != "joints"]
    positional = list(_FRICTION_POSITIONAL[kind])
    for chunk in parts[2:]:
        for item in chunk.split(","):
            item = item.strip()
            if not item:
                continue
            if "=" in item:
                key, value = (s.strip() for s in item.split("=", 1))
                if key not in allowed:
                    close = difflib.get_close_matches(key, allowed, n=1)
                    hint = f" (did you mean {close[0]!r}?)" if close else ""
                    raise argparse.ArgumentTypeError(
                        f"unknown {kind} parameter {key!r}{hint} in {text!r}: "
                        f"{', '.join(allowed)}")
            else:
                if not positional:
                    raise argparse.ArgumentTypeError(
                        f"too many values in {text!r}: use KEY=VALUE with {', '.join(allowed)}")
                key, value = positional.pop(0), item
            try:
                number = float(value)
            except ValueError:
                raise argparse.ArgumentTypeError(
                    f"{key} = {value!r} in {text!r} is not a number") from None
            if not math.isfinite(number) or number < 0:
                raise argparse.ArgumentTypeError(
                    f"{key} = {value} in {text!r} must be finite and >= 0")
            spec[key] = number
    return [spec]


# -- scenarios from the command line -----------------------------------------------


def _resolve_scenario(arg: str | None):
    """``(scenario, where)`` for the ``run`` argument: a built-in name or a TOML file."""
    from .scenario_files import load_scenario
    from .scenarios import BUILTIN_SCENARIOS, get_scenario

    if arg is None:
        return get_scenario(DEFAULT_SCENARIO), f"built-in scenario {DEFAULT_SCENARIO!r}"
    path = Path(arg)
    if arg.lower().endswith(".toml") or path.is_file():
        return load_scenario(path), str(path)
    if arg in BUILTIN_SCENARIOS:
        return get_scenario(arg), f"built-in scenario {arg!r}"
    close = difflib.get_close_matches(arg, list(BUILTIN_SCENARIOS), n=1)
    hint = f" (did you mean {close[0]!r}?)" if close else ""
    raise CLIError(f"unknown scenario {arg!r}{hint}: give a .toml file or one of "
                   f"{', '.join(BUILTIN_SCENARIOS)} (see: adaptive-rfpt scenarios)")


def _robot_argument(text: str) -> str:
    from .robots import BUNDLED

    if text in BUNDLED or text.lstrip().startswith("<"):
        return text
    path = Path(text).expanduser()
    if text.lower().endswith(".urdf") or os.sep in text or "/" in text or path.exists():
        return str(path.resolve())
    return text


def _apply_overrides(scenario, where: str, args):
    """The scenario with the ``run`` options applied and validated, plus notes to print."""
    from .robots import load_robot
    from .scenario_files import scenario_from_dict
    from .scenarios import ARM_GAINS, DEFAULT_SAFEGUARD, REFERENCE_START, get_scenario

    data = scenario.to_dict()
    notes: list[str] = []
    changed = False
    if args.controller is not None:
        data["controller"] = args.controller
        changed = True
    if args.robot is not None:
        name = _robot_argument(args.robot)
        if name != data["robot"].get("name"):
            changed = True
            data["robot"] = {"name": name}
            if name == "cart_beam_hamper":
                base = get_scenario(DEFAULT_SCENARIO).to_dict()
                for key in _ROBOT_FIELDS:
                    data[key] = base[key]
            else:
                robot = load_robot(name)  # fails early, with the loader's message
                # The settings of the built-in arm scenarios (scenarios.ARM_GAINS).
                data.update(model={}, parameter_space="auto", disturbances=[],
                            plant_engine="pinocchio", trajectory={"type": "excitation"},
                            gains=copy.deepcopy(ARM_GAINS),
                            safeguard=copy.deepcopy(DEFAULT_SAFEGUARD),
                            initial_state=REFERENCE_START)
                reset = [text for option, text in (
                    ("model_error", "the plant's own model"),
                    ("space", "the base parameter space"),
                    ("friction", "no disturbance")) if getattr(args, option) is None]
                notes.append(f"note: robot {robot.name} ({robot.n} joints): using "
                             + ", ".join([*reset, "the arm gains (K_D relative to the "
                                          "inertia), the inertia safeguard and the default "
                                          "excitation trajectory, starting on it"])
                             + f" (the settings of {scenario.name!r} are for "
                               f"{scenario.robot.get('name')})")
            stem = Path(name).stem
            data["name"] = f"{stem}-{data['controller']}"
            data["description"] = f"{scenario.name} settings on {stem}"
    for option, key in (("duration", "duration"), ("dt", "dt"), ("integrator", "integrator"),
                        ("log_every", "log_every"), ("space", "parameter_space")):
        value = getattr(args, option)
        if value is not None:
            data[key] = value
            changed = True
    if args.model_error is not None:
        data["model"] = {"mass_scale": args.model_error}
        changed = True
    if getattr(args, "saturation", None) is not None:
        data["saturation"] = args.saturation
        changed = True
    if args.friction is not None:
        data["disturbances"] = [d for specs in args.friction for d in specs]
        changed = True
    source = f"{where} with the command-line options" if changed else where
    return scenario_from_dict(data, source=source), source, notes


def _scenario_of_result(path_text: str):
    """``(scenario, where, notes)`` stored in a result file's metadata (``run --from-result``)."""
    from .scenario_files import scenario_from_dict
    from .simulation import SimulationResult

    result = SimulationResult.load(path_text)  # ResultFileError -> exit 2
    data = result.metadata.get("scenario")
    if not isinstance(data, dict):
        raise CLIError(f"{path_text} stores no scenario in its metadata (it was not written by "
                       "adaptive-rfpt run or Scenario.run): run its scenario file instead")
    notes = []
    version = result.metadata.get("version")
    if version != __version__:
        notes.append(f"adaptive-rfpt: warning: {path_text} was written by adaptive-rfpt "
                     f"{version}, this is {__version__}: the numbers may differ")
    where = f"the scenario of {path_text}"
    return scenario_from_dict(data, source=where), where, notes


def _print_warnings(caught) -> None:
    for w in caught:
        print(f"adaptive-rfpt: warning: {w.message}", file=sys.stderr, flush=True)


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


# -- progress ----------------------------------------------------------------------


class ProgressBar:
    """A one-line progress display on a terminal (plain text and ``\\r``):
    simulated time, real-time factor and the current max |e|."""

    def __init__(self, stream=None, width: int = 24):
        self.stream = stream if stream is not None else sys.stderr
        self.width = width
        self._length = 0

    def __call__(self, p) -> None:
        frac = min(max(p.t / p.duration, 0.0), 1.0) if p.duration > 0 else 1.0
        filled = int(frac * self.width + 0.5)
        rtf = p.real_time_factor
        line = (f"[{'#' * filled}{'.' * (self.width - filled)}] {100 * frac:3.0f}%  "
                f"t = {p.t:.2f} / {p.duration:g} s  real-time x{rtf:.2f}  "
                f"max|e| = {p.max_abs_error:.2e}")
        pad = max(self._length - len(line), 0)
        self.stream.write("\r" + line + " " * pad)
        self.stream.flush()
        self._length = len(line)

    def close(self) -> None:
        """End the line (if anything was drawn)."""
        if self._length:
            self.stream.write("\n")
            self.stream.flush()
            self._length = 0


def _progress_wanted(args) -> bool:
    if args.no_progress or args.quiet:
        return False
    try:
        return sys.stderr.isatty()
    except (AttributeError, ValueError):
        return False


# -- summary -----------------------------------------------------------------------


def _display_order(result) -> tuple[list[int], list[str]]:
    """Joint columns and labels as presented: paper order for the cart-beam-hamper."""
    from .robots.cart_beam_hamper import JOINT_NAMES, PAPER_FROM_MODEL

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


def _ascii(text: str) -> str:
    """Console text without the report's mathematical symbols."""
    return text.replace("\\|", "|").translate(_ASCII)


def _json_safe(value):
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: _json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_safe(v) for v in value]
    return value


def _write_json(path: Path, data) -> Path:
    from .atomic import write_atomic

    return write_atomic(path, json.dumps(_json_safe(data), indent=2) + "\n")


def _write_replay(result, path: Path, robot=None) -> Path:
    # Imported lazily: Meshcat is only needed for replays.
    from .visualization import write_replay_html

    return write_replay_html(result, path, robot=robot)


# -- commands ----------------------------------------------------------------------


def _cmd_run(args) -> int:
    from .checks import OutputFolderError, check_output_folder
    from .plotting import transient_time, write_result_figures
    from .simulation import DivergenceError, SimulationInterrupted

    rerun = getattr(args, "from_result", None) is not None
    if rerun:
        if args.scenario is not None:
            raise CLIError(f"give a scenario ({args.scenario}) or --from-result RESULT.npz, "
                           "not both")
        scenario, where, warned = _scenario_of_result(args.from_result)
        for line in warned:
            print(line, file=sys.stderr)
    else:
        scenario, where = _resolve_scenario(args.scenario)
    scenario, source, notes = _apply_overrides(scenario, where, args)
    for note in notes:
        _say(args, note)
    if args.out:
        out = Path(args.out)
    else:
        out = Path("runs") / (f"{scenario.name}-rerun" if rerun else scenario.name)
    try:
        check_output_folder(out)  # before simulating: never lose a run to an unwritable folder
    except OutputFolderError as exc:
        raise CLIError(str(exc)) from None
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            built = scenario.build()
        except (ValueError, TypeError) as exc:  # RobotLoadError, GainError, unknown joints, ...
            raise CLIError(f"{source}: {exc}") from None
    _print_warnings(caught)
    _say(args, f"{scenario.name}: {scenario.controller} on {built.robot.name} "
               f"({built.robot.n} joints, {scenario.parameter_space} parameter space), "
               f"{scenario.duration:g} s at dt = {scenario.dt:g} s ({scenario.integrator})")
    bar = ProgressBar(sys.stderr) if _progress_wanted(args) else None
    partial = out / "result.partial.npz"
    try:
        result = built.run(progress=bar)
    except DivergenceError as exc:
        if bar:
            bar.close()
        path = exc.result.save(partial)
        print(f"adaptive-rfpt: {scenario.name} {exc}; the partial result "
              f"({len(exc.result.t)} logged rows) is in {path}", file=sys.stderr)
        for line in reliability_lines(exc.result)[1]:
            print(f"adaptive-rfpt: warning: {line}", file=sys.stderr)
        return EXIT_DIVERGED
    except SimulationInterrupted as exc:
        if bar:
            bar.close()
        path = exc.result.save(partial)
        print(f"adaptive-rfpt: {exc}; the partial result ({len(exc.result.t)} logged rows) "
              f"is in {path}", file=sys.stderr)
        return EXIT_INTERRUPTED
    if bar:
        bar.close()
    partial.unlink(missing_ok=True)  # from an earlier failed run into the same folder
    written = [result.save(out / "result.npz")]
    transient = transient_time(scenario.duration)
    summary = result.summary(transient=transient)
    summary["scenario"] = scenario.to_dict()
    for key in ("saturation", "sensor_faults", "events", "rfpt_monitor", "rfpt_warnings",
                "safeguard", "initial_state", "version"):
        if key in result.metadata:
            summary[key] = result.metadata[key]
    if not args.no_figures:
        written += write_result_figures(result, out)
    if not args.no_replay:
        try:
            written.append(_write_replay(result, out / "replay.html", robot=built.robot))
        except ImportError as exc:
            print(f"adaptive-rfpt: warning: no replay.html (visualization unavailable: {exc})",
                  file=sys.stderr)
        except Exception as exc:  # a replay is a bonus: the run itself succeeded
            print(f"adaptive-rfpt: warning: could not write replay.html: {exc}", file=sys.stderr)
    summary["files"] = [p.name for p in written] + ["summary.json"]
    written.append(_write_json(out / "summary.json", summary))
    _say(args, format_summary(result, transient))
    info, warned = reliability_lines(result)
    for line in info:
        _say(args, line)
    for line in warned:
        print(f"adaptive-rfpt: warning: {line}", file=sys.stderr)
    _say(args, f"wrote {out}{os.sep}: " + ", ".join(p.name for p in written))
    return EXIT_OK


def _paper_worker(name: str, duration: float | None, log_every: int | None = None):
    """Run one paper scenario (in a worker process): ``(status, result)``."""
    from .scenarios import run_scenario
    from .simulation import DivergenceError, SimulationInterrupted

    overrides: dict[str, Any] = {} if duration is None else {"duration": duration}
    if log_every is not None:
        overrides["log_every"] = log_every
    try:
        return "completed", run_scenario(name, **overrides)
    except DivergenceError as exc:
        return "diverged", exc.result
    except SimulationInterrupted as exc:
        return "interrupted", exc.result


#: Log interval of the long runs of ``adaptive-rfpt paper`` (they only judge Θ^).
_LONG_LOG_EVERY = 10


def _cmd_paper(args) -> int:
    from concurrent.futures import ProcessPoolExecutor, as_completed

    from .paper_report import (
        LONG_DURATION,
        LONG_SCENARIOS,
        PAPER_SCENARIOS,
        evaluate_claims,
        paper_report_markdown,
    )
    from .plotting import write_paper_figures

    out = Path(args.out) if args.out else Path("runs") / "paper"
    out.mkdir(parents=True, exist_ok=True)
    duration = args.duration
    long_duration = args.long_duration
    if long_duration is None:  # the paper's 20 s -> 60 s; a shorter --duration scales it
        long_duration = LONG_DURATION * (duration or 20.0) / 20.0
    jobs = [(name, duration, None, False) for name in PAPER_SCENARIOS]
    if long_duration > 0:  # the long runs first: they take longest
        jobs = [(name, long_duration, _LONG_LOG_EVERY, True) for name in LONG_SCENARIOS] + jobs
    _say(args, f"running {', '.join(PAPER_SCENARIOS)} for {duration or 20:g} s each"
               + (f", and {', '.join(LONG_SCENARIOS)} for {long_duration:g} s (Fig. 4's "
                  "mis-learning)" if long_duration > 0 else "")
               + f" ({args.jobs} in parallel) ...")
    start = time.perf_counter()
    results, long_results = {}, {}
    failed = []
    with ProcessPoolExecutor(max_workers=args.jobs) as pool:
        futures = {pool.submit(_paper_worker, name, T, every): (name, long)
                   for name, T, every, long in jobs}
        for future in as_completed(futures):
            name, long = futures[future]
            status, result = future.result()
            (long_results if long else results)[name] = result
            wall = result.metadata.get("wall_time", float("nan"))
            label = f"{name} ({long_duration:g} s)" if long else name
            _say(args, f"  {label}: {status} ({wall:.1f} s)")
            if status != "completed":
                failed.append((f"{name}-{long_duration:g}s" if long else name, status, result))
    if failed:
        for name, _, result in failed:
            path = result.save(out / f"{name}.partial.npz")
            print(f"adaptive-rfpt: {name} {result.message}; the partial result is in {path}",
                  file=sys.stderr)
        interrupted = any(status == "interrupted" for _, status, _ in failed)
        return EXIT_INTERRUPTED if interrupted else EXIT_DIVERGED
    written = []
    if not args.no_results:
        for name in PAPER_SCENARIOS:
            written.append(results[name].save(out / "results" / f"{name}.npz"))
        for name in long_results:
            written.append(long_results[name].save(
                out / "results" / f"{name}-{long_duration:g}s.npz"))
    figures = write_paper_figures(results, out)
    elapsed = time.perf_counter() - start
    report = paper_report_markdown(results, {n: p.name for n, p in figures.items()},
                                   wall_time=elapsed, long_results=long_results or None)
    report_path = out / "report.md"
    from .atomic import write_atomic

    write_atomic(report_path, report)
    for claim in evaluate_claims(results, long_results or None):
        _say(args, f"claim {claim.number} holds: {claim.holds}  "
                   f"(criterion: {_ascii(claim.criterion)})")
    _say(args, f"Figures 1-7: {', '.join(str(p) for p in figures.values())}")
    _say(args, f"report: {report_path}")
    if written:
        _say(args, f"results: {out / 'results'}{os.sep} ({', '.join(p.name for p in written)})")
    _say(args, f"done in {time.perf_counter() - start:.1f} s")
    return EXIT_OK


def _cmd_plot(args) -> int:
    from .plotting import write_result_figures
    from .simulation import SimulationResult

    result = SimulationResult.load(args.result)
    out = Path(args.out) if args.out else Path(args.result).parent
    paths = write_result_figures(result, out)
    if not paths:
        raise CLIError(f"{args.result} holds fewer than two logged rows: nothing to plot")
    for path in paths:
        _say(args, path)
    return EXIT_OK


def _robot_row(name: str) -> tuple[str, str, str]:
    from .robots import RobotLoadError, load_robot

    try:
        robot = load_robot(name)
    except RobotLoadError as exc:
        reason = str(exc).split("\n")[0]
        return "-", "no", reason
    joints = ", ".join(robot.joint_names)
    return str(robot.n), "yes", joints if len(joints) <= 60 else joints[:57] + "..."


def _cmd_robots(args) -> int:
    from .robots import BUNDLED, STANDARD_ARMS
    from .robots.loader import example_robot_data_names

    try:
        others = [n for n in example_robot_data_names() if n not in BUNDLED]
    except Exception as exc:  # example-robot-data missing or broken
        others = []
        print(f"adaptive-rfpt: warning: example-robot-data unavailable: {exc}", file=sys.stderr)
    checked = [*BUNDLED, *(n for n in STANDARD_ARMS if n in others)]
    if args.all:
        checked += [n for n in others if n not in checked]
    rows = [(name, *_robot_row(name)) for name in checked]
    width = max(len(r[0]) for r in rows)
    print(f"{'name':<{width}}  DoF  fixed-base usable  joints (model order) / reason")
    for name, dof, usable, detail in rows:
        where = " (bundled)" if name in BUNDLED else ""
        print(f"{name:<{width}}  {dof:>3}  {usable:<17}  {detail}{where}")
    rest = [n for n in others if n not in checked]
    if rest:
        print("\nOther example-robot-data robots (not loaded; `adaptive-rfpt robots --all` "
              "checks each, slowly):")
        line = " "
        for name in rest:
            if len(line) + len(name) + 2 > 88:
                print(line.rstrip(", "))
                line = " "
            line += f" {name},"
        print(line.rstrip(","))
    print("\nUse one with: adaptive-rfpt run --robot NAME (or a URDF path)")
    return EXIT_OK


def _cmd_scenarios(args) -> int:
    from .scenario_files import scenario_to_toml
    from .scenarios import BUILTIN_SCENARIOS

    if args.show is not None:
        if args.show.lower().endswith(".npz"):  # the scenario a result stored
            scenario, _, warned = _scenario_of_result(args.show)
            for line in warned:
                print(line, file=sys.stderr)
        else:
            scenario, _ = _resolve_scenario(args.show)
        sys.stdout.write(scenario_to_toml(scenario))
        return EXIT_OK
    width = max(len(name) for name in BUILTIN_SCENARIOS)
    for name, s in BUILTIN_SCENARIOS.items():
        print(f"{name:<{width}}  {s.description}")
    print("\nRun one with: adaptive-rfpt run NAME; write one out as TOML with: "
          "adaptive-rfpt scenarios --show NAME > my.toml")
    return EXIT_OK


def _cmd_replay(args) -> int:
    from .simulation import SimulationResult

    result = SimulationResult.load(args.result)  # ResultFileError -> exit 2
    robot = None
    if getattr(args, "robot", None) is not None:
        from .robots import load_robot
        from .visualization.replay_input import robot_for_result

        robot = load_robot(_robot_argument(args.robot))  # RobotLoadError -> exit 2
        robot_for_result(result, robot)  # joints must match: ValueError -> exit 2
    live = (args.live or args.zmq_url is not None or args.speed is not None or args.loop
            or args.port is not None)
    if args.zmq_url is not None and args.port is not None:
        raise CLIError("--port applies to a Meshcat server started here, not to --zmq-url")
    import_error = None
    try:
        from . import visualization
    except ImportError as exc:
        import_error = exc
    if import_error is not None:
        raise CLIError(f"replays need the visualization package (Meshcat): {import_error}")
    if args.html is not None or not live:
        path = Path(args.html) if args.html else _default_html_path(Path(args.result))
        options = {} if args.fps is None else {"fps": args.fps}
        if robot is not None:
            options["robot"] = robot
        visualization.write_replay_html(result, path, ghost=not args.no_ghost, **options)
        _say(args, f"wrote {path} (open it in a browser; works offline)")
    if live:
        def show_url(url: str) -> None:
            _say(args, f"open {url} in a browser; the replay starts when it is shown "
                       "(Ctrl-C ends it)")

        try:
            visualization.play_live(result, robot=robot, zmq_url=args.zmq_url,
                                    speed=args.speed or 1.0, loop=args.loop,
                                    ghost=not args.no_ghost,
                                    open_url_callback=show_url, wait_for_browser=True,
                                    web_port=args.port)
        except visualization.ViewerError as exc:
            raise CLIError(str(exc)) from None
    return EXIT_OK


def _default_html_path(result_path: Path) -> Path:
    stem = result_path.name.removesuffix(".npz")
    name = "replay.html" if stem == "result" else f"{stem}.replay.html"
    return result_path.with_name(name)


# -- parser ------------------------------------------------------------------------


_FRICTION_HELP = """\
friction at some joints, replacing the scenario's disturbances (repeatable):
TYPE:JOINTS[:VALUES][:KEY=VALUE,...] with TYPE lugre or viscous and JOINTS
comma-separated names or model indices. Examples: lugre:cart (the paper's
LuGre values), lugre:0:Fc=20,Fs=30, viscous:beam:2.5 (b = 2.5 N m s/rad),
viscous:0,1:1.0:coulomb=0.5; 'none' removes all disturbances. LuGre keys:
sigma0 sigma1 sigma2 Fc Fs vs; viscous keys: viscous coulomb v_eps"""


#: What argparse takes for a negative number (its own pattern misses ``-1e-4`` and
#: ``-inf``, so ``--dt -1e-4`` said "expected one argument" instead of the real problem).
_NEGATIVE_NUMBER = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?$|^-(inf|infinity|nan)$",
                              re.IGNORECASE)


def _subparser(subs, name: str, help_text: str, epilog: str):
    parser = subs.add_parser(name, help=help_text, description=help_text, epilog=epilog,
                             formatter_class=argparse.RawDescriptionHelpFormatter)
    parser._negative_number_matcher = _NEGATIVE_NUMBER  # no option of ours looks like one
    return parser


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``adaptive-rfpt``."""
    from .controllers import CONTROLLERS
    from .dynamics import SPACE_NAMES
    from .simulation import INTEGRATORS

    parser = argparse.ArgumentParser(
        prog="adaptive-rfpt",
        description="Adaptive control of URDF robots: a modified Slotine-Li controller with "
                    "Robust Fixed Point Transformations (RFPT), on Pinocchio.",
        epilog="examples:\n  adaptive-rfpt run\n  adaptive-rfpt run paper-lugre-rfpt "
               "--duration 5\n  adaptive-rfpt paper\n  adaptive-rfpt run --robot ur5 "
               "--model-error 1.2 --duration 2\n\nexit codes: 0 success, 1 a simulation "
               "diverged, 2 bad usage or input, 130 interrupted",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"adaptive-rfpt {__version__}")
    subs = parser.add_subparsers(dest="command", metavar="COMMAND")

    run = _subparser(
        subs, "run", "simulate one scenario and write its result, summary, figures and replay",
        "examples:\n"
        "  adaptive-rfpt run                       # paper-nominal-rfpt, the paper's plant\n"
        "  adaptive-rfpt run paper-lugre --duration 5 --out runs/lugre5\n"
        "  adaptive-rfpt run my.toml --no-replay\n"
        "  adaptive-rfpt run --robot ur5 --model-error 1.2 --friction viscous:0:2 "
        "--duration 2\n\n"
        "  adaptive-rfpt run --from-result runs/ur5/result.npz --duration 1\n\n"
        "writes into DIR: result.npz, summary.json, tracking_error.png, parameters.png,\n"
        "phase.png, tracking.png, acceleration.png, replay.html. A diverging run saves\n"
        "DIR/result.partial.npz and exits with 1; Ctrl-C saves it too and exits with 130.")
    run.add_argument("scenario", nargs="?", metavar="NAME | FILE.toml",
                     help=f"built-in scenario (adaptive-rfpt scenarios) or scenario file; "
                          f"default {DEFAULT_SCENARIO}")
    run.add_argument("--robot", help="plant robot: bundled or example-robot-data name, or URDF "
                                     "path; another robot than the scenario's gets the plant's "
                                     "own model (see --model-error), the base space, the arm "
                                     "gains and the default excitation trajectory")
    run.add_argument("--controller", choices=list(CONTROLLERS))
    run.add_argument("--duration", type=_positive_float, metavar="S", help="simulated time [s]")
    run.add_argument("--dt", type=_positive_float, metavar="S",
                     help="control period and integration step [s]")
    run.add_argument("--integrator", choices=list(INTEGRATORS))
    run.add_argument("--friction", action="append", type=parse_friction, metavar="SPEC",
                     help=_FRICTION_HELP)
    run.add_argument("--model-error", type=_positive_float, metavar="FACTOR",
                     help="the controller's model: the plant with masses and inertias "
                          "scaled by FACTOR")
    run.add_argument("--space", choices=[*SPACE_NAMES, "auto"],
                     help="parameter space (default: the scenario's; auto: paper for "
                          "cart_beam_hamper, base for other robots)")
    run.add_argument("--saturation", action=argparse.BooleanOptionalAction, default=None,
                     help="clip the torque to the URDF's effort limits (default: the "
                          "scenario's saturation, auto: on except for cart_beam_hamper)")
    run.add_argument("--from-result", metavar="RESULT.npz",
                     help="re-run the exact scenario stored in a saved result (other options "
                          "change it; default output folder runs/SCENARIO-rerun/)")
    run.add_argument("--out", metavar="DIR", help="output folder (default runs/SCENARIO/)")
    run.add_argument("--log-every", type=_positive_int, metavar="N",
                     help="log one row every N control cycles")
    run.add_argument("--no-figures", action="store_true", help="write no PNG figures")
    run.add_argument("--no-replay", action="store_true", help="write no replay.html")
    run.add_argument("--no-progress", action="store_true",
                     help="no progress bar (it is off anyway when stderr is not a terminal)")
    run.add_argument("--quiet", "-q", action="store_true",
                     help="print nothing but warnings and errors")
    run.set_defaults(func=_cmd_run)

    paper = _subparser(
        subs, "paper", "reproduce the paper: run its four scenarios, write Figures 1-7 and "
                       "report.md (the four claims checked)",
        "example:\n  adaptive-rfpt paper --out runs/paper   # about 1 min on 2 cores\n\n"
        "writes fig1_...png to fig7_...png, report.md and results/*.npz into DIR")
    paper.add_argument("--out", metavar="DIR", help="output folder (default runs/paper/)")
    paper.add_argument("--duration", type=_positive_float, metavar="S",
                       help="simulated time of each run [s] (default 20, as in the paper)")
    paper.add_argument("--long-duration", type=_nonnegative_float, metavar="S",
                       help="simulated time of the runs that judge Fig. 4's mis-learning "
                            "[s] (default 60, or 3 x --duration; 0: skip them)")
    paper.add_argument("--jobs", type=_positive_int, default=2, metavar="N",
                       help="scenarios run in parallel processes (default 2)")
    paper.add_argument("--no-results", action="store_true",
                       help="do not keep the four result files (about 65 MB each)")
    paper.add_argument("--quiet", "-q", action="store_true", help="print only errors")
    paper.set_defaults(func=_cmd_paper)

    plot = _subparser(subs, "plot", "write the figures of a saved result",
                      "example:\n  adaptive-rfpt plot runs/paper-nominal-rfpt/result.npz "
                      "--out figures/")
    plot.add_argument("result", metavar="RESULT.npz")
    plot.add_argument("--out", metavar="DIR", help="output folder (default: the result's)")
    plot.add_argument("--quiet", "-q", action="store_true")
    plot.set_defaults(func=_cmd_plot)

    robots = _subparser(subs, "robots", "list the robots: bundled and example-robot-data",
                        "example:\n  adaptive-rfpt robots")
    robots.add_argument("--all", action="store_true",
                        help="load every example-robot-data robot to show its DoF (slow)")
    robots.set_defaults(func=_cmd_robots)

    scen = _subparser(subs, "scenarios", "list the built-in scenarios, or print one as TOML",
                      "examples:\n  adaptive-rfpt scenarios\n"
                      "  adaptive-rfpt scenarios --show paper-lugre-rfpt > my.toml\n"
                      "  adaptive-rfpt run my.toml")
    scen.add_argument("--show", metavar="NAME", help="print this scenario (a name, a .toml file, "
                                                     "or the scenario a RESULT.npz stored) as "
                                                     "TOML")
    scen.set_defaults(func=_cmd_scenarios)

    replay = _subparser(
        subs, "replay", "replay a saved result in Meshcat: an offline HTML file, or live",
        "examples:\n  adaptive-rfpt replay runs/paper-lugre-rfpt/result.npz --html lugre.html\n"
        "  adaptive-rfpt replay runs/paper-lugre-rfpt/result.npz --live --speed 0.5 --loop\n\n"
        "without --live it writes replay.html next to the result (or --html OUT)")
    replay.add_argument("result", metavar="RESULT.npz")
    replay.add_argument("--live", action="store_true", help="play in a live Meshcat viewer")
    replay.add_argument("--html", metavar="OUT", help="write the replay to this HTML file")
    replay.add_argument("--zmq-url", metavar="URL",
                        help="use the running Meshcat server at URL (implies --live)")
    replay.add_argument("--speed", type=_positive_float, metavar="X",
                        help="live replay speed factor (default 1, implies --live)")
    replay.add_argument("--loop", action="store_true", help="repeat the live replay")
    replay.add_argument("--port", type=_positive_int, metavar="PORT",
                        help="web port of the live viewer started here (implies --live)")
    replay.add_argument("--fps", type=_positive_float, metavar="F",
                        help="frames per second of simulated time in the HTML replay "
                             "(default 30)")
    replay.add_argument("--no-ghost", action="store_true",
                        help="hide the translucent robot following the nominal motion")
    replay.add_argument("--robot", help="show the motion on this robot (name or URDF path) "
                                        "instead of the one in the result's metadata; its "
                                        "joints must be the result's")
    replay.add_argument("--quiet", "-q", action="store_true")
    replay.set_defaults(func=_cmd_replay)

    from .sweeps.cli import add_sweep_command

    add_sweep_command(subs)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``adaptive-rfpt``; returns the exit code."""
    from .robots import RobotLoadError
    from .simulation import ResultFileError

    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help, --version, usage errors (2)
        return exc.code if isinstance(exc.code, int) else (0 if exc.code is None else EXIT_USAGE)
    if args.command is None:
        parser.print_help(sys.stderr)
        return EXIT_USAGE
    try:
        return args.func(args)
    except (CLIError, RobotLoadError, ResultFileError, FileNotFoundError, ValueError) as exc:
        _error(str(exc))
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("adaptive-rfpt: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:  # e.g. `adaptive-rfpt scenarios --show X | head`
        # Point stdout at /dev/null so the interpreter's final flush stays quiet.
        with contextlib.suppress(OSError):
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_OK
    except OSError as exc:  # a file that cannot be read or written
        where = f"{exc.filename}: " if exc.filename else ""
        _error(f"{where}{exc.strerror or exc}")
        return EXIT_USAGE


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
