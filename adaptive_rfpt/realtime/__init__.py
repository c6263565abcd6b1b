"""The control cycle at wall-clock pace: a :class:`RobotInterface` (read the state
with its timestamp, send a torque), a MuJoCo-simulated robot behind it, and the
paced loop (:class:`RealtimeLoop`) that drives either.

Layering: beside :mod:`adaptive_rfpt.simulation` (it uses the controllers, the
dynamics, the trajectories and the result); only the CLI imports it.
"""

from .interface import RobotInterface
from .pacing import SPIN, Pacer
from .runner import RealtimeLoop, RealtimeProgress, RealtimeRun, percentiles_us

__all__ = ["SPIN", "Pacer", "RealtimeLoop", "RealtimeProgress", "RealtimeRun", "RobotInterface",
           "percentiles_us"]
