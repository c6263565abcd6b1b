"""Robust Fixed Point Transformation of an acceleration command (docs/method.md §7, paper eq. 9).

The law is :func:`rfpt_command`; :class:`RFPTDeformation` owns its settings
and state. The fixed-point iteration converges only in a region (roughly: the
response's sensitivity to the command, ``H^-1 H^``, must keep
``|1 − B_c A_c |K_c| λ| < 1``). The convergence monitor watches for leaving
it: ``‖h‖`` rising in every one of at least ``window`` consecutive cycles
(default :data:`MONITOR_WINDOW`) and by a factor of at least ``growth``
(default :data:`MONITOR_GROWTH`) since the rise began is a divergence of the
iteration, not the slow drift of a converged one. The growth is measured from
the larger of ``‖h‖`` where the rise began and :data:`ENVELOPE_FRACTION` of
the recent peaks of ``‖h‖`` (an envelope that decays by
:data:`ENVELOPE_DECAY` per cycle without a rise), so a climb out of a
near-zero dip back to the usual level does not count (false-alarm counts on
the built-in scenarios: benchmarks/README.md). Each detection is recorded
(:meth:`RFPTDeformation.diagnostics`: a simulation's
``metadata["rfpt_warnings"]``) and handled by ``fallback``:

- ``"none"`` (default): recorded only; the command is unchanged, so results
  are identical to a run without the monitor;
- ``"reset"``: ``r`` restarts from this cycle's ``ddq_des`` (as in cycle 0);
- ``"off"``: the deformation is switched off for the rest of the run (the
  command is ``ddq_des`` itself, undeformed).
"""

from __future__ import annotations

import math

import numpy as np

from ..kernels import as_array, kernel, record
from .gains import finite_scalar, positive_scalar

#: Below this ‖h‖ the command is kept (docs/method.md §7 [choice]).
H_MIN = 1e-10
#: Convergence monitor: consecutive cycles of rising ‖h‖ ...
MONITOR_WINDOW = 15
#: ... and the growth factor over them that count as leaving the convergence region.
MONITOR_GROWTH = 1e3
#: The growth is measured from at least this fraction of the envelope of recent
#: ‖h‖ peaks, which decays by this factor per cycle in which ‖h‖ does not rise.
ENVELOPE_FRACTION = 0.1
ENVELOPE_DECAY = 0.9995
#: What to do when that happens (see the module docstring).
FALLBACKS = ("none", "reset", "off")
FALLBACK_NONE, FALLBACK_RESET, FALLBACK_OFF = range(3)
#: Detections kept in detail (later ones are only counted).
MAX_WARNINGS = 100
#: The window of a switched-off monitor: more cycles than any run has.
_NEVER = 2**62

#: One recorded detection: cycle index, ‖h‖, growth since the rise began, rising cycles.
WARNING = np.dtype([("cycle", np.int64), ("h_norm", np.float64), ("growth", np.float64),
                    ("rising_cycles", np.int64)])
#: Settings and state of one deformation. Settings: ``K_c, B_c, A_c, h_min``,
#: the monitor's ``window`` (cycles), ``growth`` and ``fallback`` (index into
#: :data:`FALLBACKS`). State: ``cycle`` (commands so far), ``h_norm`` (‖h‖ of
#: the last command), ``has_command`` / ``has_response`` (``r_{n−1}`` and
#: ``f_{n−1}`` exist), ``off`` (fallback "off" happened), the monitor's
#: ``h_last``, ``h_start``, ``envelope``, ``rising``, ``warning_count`` and the
#: first :data:`MAX_WARNINGS` detections (``warnings``, of :data:`WARNING`).
RFPT = np.dtype([
    ("K_c", np.float64), ("B_c", np.float64), ("A_c", np.float64), ("h_min", np.float64),
    ("window", np.int64), ("growth", np.float64), ("fallback", np.int64),
    ("cycle", np.int64), ("h_norm", np.float64), ("has_command", np.bool_),
    ("has_response", np.bool_), ("off", np.bool_), ("h_last", np.float64),
    ("h_start", np.float64), ("envelope", np.float64), ("rising", np.int64),
    ("warning_count", np.int64), ("warnings", WARNING, (MAX_WARNINGS,)),
])
#: The deformation's vectors, joint by joint: the last command ``r`` and the last
#: response ``realized``.
RFPT_JOINT = np.dtype([("r", np.float64), ("realized", np.float64)])


def sigmoid(x: float) -> float:
    """``σ(x) = x / (1 + |x|)``."""
    return x / (1.0 + abs(x))


@kernel
def rfpt_command(rec, ddq_des, realized, r):
    """The deformed command ``r_n`` into ``r`` (n,) (docs/method.md §7).

    ``h = f_{n−1} − ddq_des_n`` (``realized`` holds ``f_{n−1}``); if
    ``‖h‖ > h_min``: ``B = B_c σ(A_c ‖h‖)``, ``r_n = (1 + B) r_{n−1} +
    B K_c h / ‖h‖``; ``r_0 = ddq_des_0``. Runs the convergence monitor and its
    fallback (module docstring); returns 1 when it detected leaving the
    convergence region in this cycle (recorded in the record's ``warnings``
    while there is room), else 0.
    """
    s = rec[0]
    n = ddq_des.shape[0]
    s["cycle"] += 1
    if s["off"] or not (s["has_command"] and s["has_response"]):
        for i in range(n):
            r[i] = ddq_des[i]
        if not s["off"]:
            s["h_norm"] = 0.0
        s["has_command"] = True
        return 0
    ss = 0.0
    for i in range(n):
        h = realized[i] - ddq_des[i]
        ss += h * h
    norm = math.sqrt(ss)
    s["h_norm"] = norm
    detected = 0
    if norm > s["h_last"]:
        s["rising"] += 1
        if s["rising"] >= s["window"] and norm >= s["growth"] * s["h_start"]:
            detected = 1
            count = s["warning_count"]
            if count < MAX_WARNINGS:
                w = s["warnings"][count]
                w["cycle"] = s["cycle"] - 1
                w["h_norm"] = norm
                w["growth"] = norm / s["h_start"] if s["h_start"] > 0.0 else math.inf
                w["rising_cycles"] = s["rising"]
            s["warning_count"] = count + 1
            s["rising"] = 0
            s["h_start"] = norm
            s["h_last"] = norm
            if s["fallback"] != FALLBACK_NONE:
                if s["fallback"] == FALLBACK_OFF:
                    s["off"] = True
                for i in range(n):
                    r[i] = ddq_des[i]
                return detected
    else:
        s["rising"] = 0
        envelope = s["envelope"] * ENVELOPE_DECAY
        if norm > envelope:
            envelope = norm
        s["envelope"] = envelope
        floor = ENVELOPE_FRACTION * envelope
        s["h_start"] = norm if norm > floor else floor
    s["h_last"] = norm
    if norm > s["h_min"]:
        x = s["A_c"] * norm
        B = s["B_c"] * (x / (1.0 + abs(x)))
        c = B * s["K_c"] / norm
        for i in range(n):
            r[i] = (1.0 + B) * r[i] + c * (realized[i] - ddq_des[i])
    return detected


@kernel
def rfpt_observe(rec, acceleration, realized):
    """Store the acceleration realised in this cycle (``f_n``) for the next command."""
    for i in range(realized.shape[0]):
        realized[i] = acceleration[i]
    rec[0]["has_response"] = True


class RFPTDeformation:
    """Adaptive deformation ``r_n`` of a desired acceleration ``ddq_des_n``.

    ``h = f_{n−1} − ddq_des_n`` with ``f_{n−1}`` the acceleration realised in
    the previous cycle; if ``‖h‖ > h_min``: ``B = B_c σ(A_c ‖h‖)``,
    ``r_n = (1 + B) r_{n−1} + B K_c h / ‖h‖``; ``r_0 = ddq_des_0``.
    Any controller that commands an acceleration can wrap its command in it.
    ``window``, ``growth``, ``fallback``: the convergence monitor (module
    docstring; ``window=None`` switches it off).

    State: ``record`` (:data:`RFPT`: settings, scalar state and the recorded
    detections) and ``vectors`` (n,) of :data:`RFPT_JOINT` (the last command
    ``r``, the last response ``realized``). A controller keeps ``record`` in
    a field of its own record (one kernel argument), so ``record`` may be a
    view.
    """

    def __init__(
        self, K_c: float = -1e7, B_c: float = 1.0, A_c: float = 1e-8, h_min: float = H_MIN,
        *, window: int | None = MONITOR_WINDOW, growth: float = MONITOR_GROWTH,
        fallback: str = "none",
    ):
        self.record = record(RFPT)
        s = self.record[0]
        s["K_c"] = finite_scalar(K_c, "K_c", nonzero=True)
        s["B_c"] = finite_scalar(B_c, "B_c", nonzero=True)
        s["A_c"] = positive_scalar(A_c, "A_c")
        s["h_min"] = positive_scalar(h_min, "h_min", allow_zero=True)
        self.vectors = np.zeros(0, dtype=RFPT_JOINT)
        self.monitor(window=window, growth=growth, fallback=fallback)
        self.reset()

    # -- settings ----------------------------------------------------------------------
    K_c = property(lambda self: float(self.record[0]["K_c"]))
    B_c = property(lambda self: float(self.record[0]["B_c"]))
    A_c = property(lambda self: float(self.record[0]["A_c"]))
    h_min = property(lambda self: float(self.record[0]["h_min"]))

    def monitor(self, *, window: int | None = MONITOR_WINDOW, growth: float = MONITOR_GROWTH,
                fallback: str = "none") -> None:
        """Set the convergence monitor: ``window`` cycles (>= 2; None: off),
        ``growth`` factor (> 1), ``fallback`` one of :data:`FALLBACKS`."""
        if window is not None and (
            isinstance(window, bool) or int(window) != window or window < 2
        ):
            raise ValueError(f"RFPT monitor window must be a whole number >= 2, got {window!r}")
        growth = float(growth)
        if not (math.isfinite(growth) and growth > 1.0):
            raise ValueError(f"RFPT monitor growth must be a finite factor > 1, got {growth!r}")
        if fallback not in FALLBACKS:
            raise ValueError(f"RFPT fallback {fallback!r}: choose one of {', '.join(FALLBACKS)}")
        s = self.record[0]
        s["window"] = _NEVER if window is None else int(window)
        s["growth"] = growth
        s["fallback"] = FALLBACKS.index(fallback)

    @property
    def window(self) -> int | None:
        """Cycles of rising ‖h‖ the monitor needs (None: the monitor is off)."""
        w = int(self.record[0]["window"])
        return None if w == _NEVER else w

    growth = property(lambda self: float(self.record[0]["growth"]))
    fallback = property(lambda self: FALLBACKS[int(self.record[0]["fallback"])])

    # -- state -------------------------------------------------------------------------
    def reset(self, n: int | None = None) -> None:
        """Forget the previous command and response (``n``: allocate for n joints)."""
        s = self.record[0]
        s["cycle"] = 0
        s["h_norm"] = 0.0
        s["has_command"] = s["has_response"] = s["off"] = False
        s["h_last"] = math.inf
        s["h_start"] = 0.0
        s["envelope"] = 0.0
        s["rising"] = 0
        s["warning_count"] = 0
        if n is not None:
            self._allocate(n)

    def _allocate(self, n: int) -> None:
        if self.vectors.shape != (n,):
            self.vectors = np.zeros(n, dtype=RFPT_JOINT)

    @property
    def kernel_data(self) -> tuple:
        """``(vectors,)``: the arrays :func:`rfpt_command` takes besides the record (as
        ``vectors['realized'], vectors['r']``)."""
        return (self.vectors,)

    @property
    def r(self) -> np.ndarray | None:
        """The last command ``r_n`` (None before the first)."""
        return self.vectors["r"] if self.record[0]["has_command"] else None

    @property
    def realized(self) -> np.ndarray | None:
        """The last response ``f_n`` given to :meth:`observe` (None before the first)."""
        return self.vectors["realized"] if self.record[0]["has_response"] else None

    cycle = property(lambda self: int(self.record[0]["cycle"]))
    h_norm = property(lambda self: float(self.record[0]["h_norm"]))
    warning_count = property(lambda self: int(self.record[0]["warning_count"]))

    @property
    def warnings(self) -> list[dict]:
        """The recorded detections (at most :data:`MAX_WARNINGS`)."""
        fallback = self.fallback
        kept = min(self.warning_count, MAX_WARNINGS)
        return [{"cycle": int(w["cycle"]), "h_norm": float(w["h_norm"]),
                 "growth": float(w["growth"]), "rising_cycles": int(w["rising_cycles"]),
                 "fallback": fallback} for w in self.record[0]["warnings"][:kept]]

    # -- the law -----------------------------------------------------------------------
    def command(self, ddq_des: np.ndarray) -> np.ndarray:
        """The deformed command ``r_n`` for this cycle, shape (n,) (a copy)."""
        ddq_des = as_array(ddq_des)
        if self.vectors.shape != ddq_des.shape:
            self._allocate(ddq_des.size)
            self.record[0]["has_command"] = self.record[0]["has_response"] = False
        v = self.vectors
        rfpt_command(self.record, ddq_des, v["realized"], v["r"])
        return v["r"].copy()

    def observe(self, realized: np.ndarray) -> None:
        """Store the acceleration the plant realised in this cycle (``f_n``)."""
        realized = as_array(realized)
        self._allocate(realized.size)
        rfpt_observe(self.record, realized, self.vectors["realized"])

    def diagnostics(self, dt: float | None = None) -> dict:
        """The monitor's settings and detections (JSON-able); with ``dt`` [s] each
        detection also has its ``time`` (cycle × dt)."""
        warnings = self.warnings
        if dt is not None:
            for w in warnings:
                w["time"] = w["cycle"] * dt
        return {
            "window": self.window,
            "growth": self.growth,
            "fallback": self.fallback,
            "count": self.warning_count,
            "first_time": warnings[0].get("time") if warnings else None,
            "warnings": warnings,
        }
