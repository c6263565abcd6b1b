"""The control cycle at wall-clock pace: a :class:`RobotInterface` (read the state
with its timestamp, send a torque), a MuJoCo-simulated robot behind it, and the
paced loop (:class:`RealtimeLoop`) that drives either, with an optional live
view (:class:`LiveView`) and scheduling for latency (:class:`Scheduling`).

Layering: beside :mod:`adaptive_rfpt.simulation` (it uses the controllers, the
dynamics, the trajectories and the result); only the CLI imports it.
"""

from .interface import RobotInterface
from .pacing import SPIN, Pacer
from .runner import RealtimeLoop, RealtimeProgress, RealtimeRun, percentiles_us
from .scheduling import Scheduling, SchedulingError
from .view import LiveView

__all__ = ["SPIN", "LiveView", "Pacer", "RealtimeLoop", "RealtimeProgress", "RealtimeRun",
           "RobotInterface", "Scheduling", "SchedulingError", "percentiles_us"]
