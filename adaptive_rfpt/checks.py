"""The name ``adaptive-rfpt realtime`` (:mod:`adaptive_rfpt.cli.realtime`) still imports
from here: :func:`~adaptive_rfpt.output_folder.check_output_folder`.

What this module used to hold lives in :mod:`adaptive_rfpt.output_folder` and
:mod:`adaptive_rfpt.trajectory_limits`; import from those. This module goes once
the realtime command does.
"""

from __future__ import annotations

from .output_folder import check_output_folder

__all__ = ["check_output_folder"]
