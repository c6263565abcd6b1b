"""The arguments of the commands: number and port types, ``--robot`` values, the
size limit of a result file read, and the sub-command parser every command is built on."""

from __future__ import annotations

import argparse
import math
import os
import re
from pathlib import Path

from .errors import CLIError

#: The most logged rows ``plot`` and ``replay`` read from a result (checked before
#: reading: a file may declare any number).
MAX_RESULT_ROWS = 2_000_000


def positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(value) or value <= 0.0:
        raise argparse.ArgumentTypeError(f"must be a positive finite number, got {text!r}")
    return value


def nonnegative_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(value) or value < 0.0:
        raise argparse.ArgumentTypeError(f"must be a finite number >= 0, got {text!r}")
    return value


def whole_number(minimum: int, maximum: int | None = None):
    """An argparse type: a whole number in ``[minimum, maximum]``."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f"must be >= {minimum}, got {value}")
        if maximum is not None and value > maximum:
            raise argparse.ArgumentTypeError(f"must be <= {maximum}, got {value}")
        return value

    return parse


#: A TCP port.
port = whole_number(1, 65535)


def robot_argument(text: str) -> str:
    """A ``--robot`` value: bundled or example-robot-data name, URDF string, or a
    path (made absolute)."""
    from ..robots import BUNDLED

    if not text.strip():
        raise CLIError("--robot: is empty: give a robot name (adaptive-rfpt robots) or a "
                       "URDF path")
    if text in BUNDLED or text.lstrip().startswith("<"):
        return text
    path = Path(text).expanduser()
    try:
        if (text.lower().endswith((".urdf", ".xacro")) or os.sep in text or "/" in text
                or path.exists()):
            return str(path.resolve())
    except (RuntimeError, OSError) as exc:  # a loop of symbolic links
        raise CLIError(f"--robot: cannot resolve the URDF path {text}: {exc}") from None
    return text


#: What argparse takes for a negative number (its own pattern misses ``-1e-4`` and
#: ``-inf``, so ``--dt -1e-4`` said "expected one argument" instead of the real problem).
NEGATIVE_NUMBER = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?$|^-(inf|infinity|nan)$",
                             re.IGNORECASE)


def subparser(subs, name: str, help_text: str, epilog: str, *, description: str | None = None):
    """A sub-command's parser (with ``--debug``)."""
    parser = subs.add_parser(name, help=help_text, description=description or help_text,
                             epilog=epilog, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser._negative_number_matcher = NEGATIVE_NUMBER  # no option of ours looks like one
    parser.add_argument("--debug", action="store_true", default=argparse.SUPPRESS,
                        help="print the traceback of an internal error")
    return parser
