"""The output stage of ``run`` and ``realtime``: a finished result, its extras and
its summary written into a :class:`~.outputs.RunFolder` as one set.

The result is staged first and the summary last, both with stop signals held
back (a second Ctrl-C or a SIGTERM never loses them); a signal while the
extras (figures, replay, latency histogram) are written skips the rest of them,
which the summary lists as missing.
"""

from __future__ import annotations

import json
import signal
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from ..atomic import write_atomic
from .outputs import RESULT, SUMMARY, RunFolder
from .report import json_safe
from .signals import holding_signals, raise_if_stopped, stop_requested, stop_signal


@dataclass(frozen=True)
class Extra:
    """An output beside the result: the file ``names`` that ``write()`` stages."""

    names: tuple[str, ...]
    write: Callable[[], None]


def result_figures(result, folder: RunFolder) -> Extra:
    """The result's figures (plotting.RESULT_FIGURES) as one :class:`Extra`."""
    from ..plotting import RESULT_FIGURES, write_result_figures

    names = tuple(f"{stem}.png" for stem in RESULT_FIGURES)
    return Extra(names, lambda: folder.write_many(
        list(names), lambda staging: write_result_figures(result, staging)))


def signal_name(signum: int) -> str:
    """``Ctrl-C`` for SIGINT, else the signal's name (``SIGTERM``)."""
    return "Ctrl-C" if signum == signal.SIGINT else signal.Signals(signum).name


def write_output_set(folder: RunFolder, result, summary_of: Callable[[], dict],
                     extras: Sequence[Extra]) -> bool:
    """Stage ``result`` (as :data:`~.outputs.RESULT`), then ``extras`` in order, then
    the summary ``summary_of()`` (made while the result is written, with ``files``
    and ``missing`` added), and commit the set. Returns whether a stop signal
    (or Ctrl-C) came: then the extras not yet staged are missing."""
    with holding_signals():
        folder.write(RESULT, result.save, required=True)
        summary = summary_of()
    stopped = False
    try:
        for extra in extras:
            raise_if_stopped()
            extra.write()
        raise_if_stopped()
    except KeyboardInterrupt:
        stopped = True  # what is not staged is missing
    stopped = stopped or stop_requested()
    if stopped:
        reason = f"interrupted by {signal_name(stop_signal())}"
        for extra in extras:
            for name in extra.names:
                if name not in folder.staged:
                    folder.missing.setdefault(name, reason)
    with holding_signals():
        summary["files"] = [*folder.staged, SUMMARY]
        if folder.missing:
            summary["missing"] = dict(folder.missing)
        folder.write(SUMMARY, lambda p: write_atomic(
            p, json.dumps(json_safe(summary), indent=2) + "\n"))
        folder.commit(last=SUMMARY)
    return stopped or stop_requested()

