"""The parser of ``adaptive-rfpt`` and :func:`main`, which turns what a command
raises into one line and an exit code (see :mod:`.exits`)."""

from __future__ import annotations

import argparse
import contextlib
import os
import pickle
import signal
import sys
import traceback

from .. import __version__
from ..errors import InputError
from . import (
    errors,
    excite,
    exits,
    identify,
    messages,
    paper,
    plot,
    realtime,
    replay,
    robots,
    run,
    scenarios,
    signals,
    sweep,
)

#: The commands, in the order ``--help`` lists them.
COMMANDS = (run, paper, plot, replay, robots, scenarios, sweep, identify, excite, realtime)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``adaptive-rfpt``."""
    parser = argparse.ArgumentParser(
        prog="adaptive-rfpt",
        description="Adaptive control of URDF robots: a modified Slotine-Li controller with "
                    "Robust Fixed Point Transformations (RFPT), on Pinocchio.",
        epilog="examples:\n  adaptive-rfpt run\n  adaptive-rfpt run paper-lugre-rfpt "
               "--duration 5\n  adaptive-rfpt paper\n  adaptive-rfpt run --robot ur5 "
               "--model-error 1.2 --duration 2\n\nexit codes: 0 success, 1 a simulation "
               "diverged (or an internal error), 2 bad usage or input, 128 + N stopped by "
               "signal N (130 Ctrl-C)",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"adaptive-rfpt {__version__}")
    parser.add_argument("--debug", action="store_true",
                        help="print the traceback of an internal error")
    subs = parser.add_subparsers(dest="command", metavar="COMMAND")
    for module in COMMANDS:
        module.add_parser(subs)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``adaptive-rfpt``; returns the exit code."""
    # The commands write figures to files and never open a window: a backend
    # named in MPLBACKEND that does not exist would fail the first figure.
    os.environ["MPLBACKEND"] = "agg"
    for stream in (sys.stdout, sys.stderr):  # a name the terminal's encoding lacks: escaped
        with contextlib.suppress(AttributeError, ValueError, OSError):
            stream.reconfigure(errors="backslashreplace")
    try:
        os.getcwd()
    except OSError as exc:  # relative paths (and the parser's imports) need it
        messages.error(f"the working directory cannot be read ({exc.strerror}): was it "
                     "deleted? cd to a folder that exists")
        return exits.EXIT_USAGE
    try:  # the parser imports the layers its choices come from: Ctrl-C may land here
        parser = build_parser()
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help, --version, usage errors (2)
        return exc.code if isinstance(exc.code, int) else (0 if exc.code is None else
                                                           exits.EXIT_USAGE)
    except KeyboardInterrupt:
        print("adaptive-rfpt: interrupted", file=sys.stderr)
        return exits.EXIT_INTERRUPTED
    except OSError as exc:  # e.g. a deleted working directory
        return _os_error(exc)
    if args.command is None:
        parser.print_help(sys.stderr)
        return exits.EXIT_USAGE
    try:
        with signals.stop_signals_raise():
            return args.func(args)
    except InputError as exc:
        messages.error(str(exc))
        return exits.EXIT_USAGE
    except errors.OutputError as exc:  # a full disk: not the input's fault
        if isinstance(exc, errors.StdoutError):  # keep the interpreter's last flush quiet
            with contextlib.suppress(OSError):
                os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        messages.error(str(exc))
        return exits.EXIT_FAILED
    except KeyboardInterrupt:
        signum = signals.stop_signal()
        what = ("interrupted" if signum == signal.SIGINT
                else f"stopped by {signal.Signals(signum).name}")
        print(f"adaptive-rfpt: {what}", file=sys.stderr)
        return signals.interrupted_code()
    except BrokenPipeError:  # e.g. `adaptive-rfpt scenarios --show X | head`
        # Point stdout at /dev/null so the interpreter's final flush stays quiet.
        with contextlib.suppress(OSError):
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return exits.EXIT_OK
    except OSError as exc:  # a full disk, a read-only folder, stdout that cannot be written
        return _os_error(exc)
    except pickle.UnpicklingError as exc:  # only numba's cache is unpickled here
        from ..kernels import kernel_cache_dir

        messages.error(f"the cache of compiled kernels is corrupt ({exc}): remove "
                     f"{kernel_cache_dir()} (it is rebuilt by the next run)")
        return exits.EXIT_USAGE
    except Exception as exc:  # noqa: BLE001 - a bug: one line, the traceback on request
        if getattr(args, "debug", False):
            traceback.print_exc()
        messages.error(f"internal error: {type(exc).__name__}: {exc}"
                     + ("" if getattr(args, "debug", False)
                        else " (rerun with --debug for the traceback)"))
        return exits.EXIT_FAILED


def _os_error(exc: OSError) -> int:
    """One line for an ``OSError`` that reached the top: a failed write (a full disk)
    exits 1, a path that cannot be used (read-only, too long, ...) 2."""
    code, message = exits.os_error_report(exc)
    messages.error(message)
    return code
