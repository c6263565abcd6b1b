"""Identification of a robot's parameters from a log of its joints (docs/method.md §17).

Layer: above simulation (it reads result files); imports robots, dynamics,
trajectories and simulation.result only; only the command line and the
scenarios import it. It calls no Pinocchio algorithm itself: the regressors
come from :mod:`adaptive_rfpt.dynamics`.
"""

from .log import JointLog, LogError
from .pipeline import Identification, IdentifySettings, identify
from .readers import read_log

__all__ = ["Identification", "IdentifySettings", "JointLog", "LogError", "identify",
           "read_log"]
