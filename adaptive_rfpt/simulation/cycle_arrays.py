"""All arrays of one closed loop, by name, as one kernel argument.

Passing an array from Python to a compiled kernel costs about 0.05 µs, and a
cycle of the closed loop touches some 45 arrays in three kernels. A
:class:`CycleArrays` holds them all (the same arrays: it refers to them, it
copies nothing) and crosses into a kernel in about 0.2 µs. With numba it is a
``numba.experimental.structref`` struct; with ``ADAPTIVE_RFPT_NO_NUMBA=1`` a
plain object with the same attributes. Each field is owned by the object
named in :data:`FIELDS`; :func:`cycle_arrays` builds one (in
:meth:`~adaptive_rfpt.simulation.closed_loop.ClosedLoop.reset` and when the
plant or the log changes).
"""

from __future__ import annotations

from ..kernels import kernel, named_struct, struct_values

#: The fields, grouped by owner (see each owner's documentation):
FIELDS = (
    # the loop (ClosedLoop): record, the plant's state and input, its friction
    # states and table, the reference's sines and hold, the forward dynamics' output and
    # the acceleration the controller gets (ddq, or the sensor's estimate)
    "loop_record", "q", "dq", "loop_joints", "applied", "friction", "table", "sines",
    "offsets", "hold", "ddq", "acceleration",
    # the loop's RK4 stages (ClosedLoop): stage state and input, derivatives, external
    # force at the stage's time, the stage's forward dynamics' output
    "rk4_joints", "rk4_k", "rk4_z", "rk4_ext", "rk4_ddq",
    # the controller (RobotController): its ControllerArrays (the arrays of its metric,
    # RFPT, tuning law, safeguard, parametrization and regressor blocks, by name)
    "controller",
    # the sensor (SensorModel) and its AccelerationEstimator: their SensorArrays and
    # EstimatorArrays
    "sensor", "estimator",
    # the log (CycleLog): its LogArrays
    "log",
)

CycleArrays = named_struct("CycleArrays", FIELDS, __name__)


@kernel
def _make(*fields):
    return CycleArrays(*fields)


def cycle_arrays(**arrays) -> CycleArrays:
    """A :class:`CycleArrays` of the arrays named by :data:`FIELDS` (all of them)."""
    return _make(*struct_values(CycleArrays, arrays))


__all__ = ["FIELDS", "CycleArrays", "cycle_arrays"]
