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

from ..declarations import Component, Setting, StateField
from ..kernels import as_array, kernel
from .gains import GainError

#: Detections kept in detail (later ones are only counted).
MAX_WARNINGS = 100
#: The window of a switched-off monitor: more cycles than any run has.
_NEVER = 2**62
#: The envelope of recent ‖h‖ peaks: the growth is measured from at least this
#: fraction of it, and it decays by this factor per cycle in which ‖h‖ does not rise.
ENVELOPE_FRACTION = 0.1
ENVELOPE_DECAY = 0.9995
#: What to do when the monitor detects leaving the region (see the module docstring).
FALLBACKS = ("none", "reset", "off")
FALLBACK_NONE, FALLBACK_RESET, FALLBACK_OFF = range(3)

#: One recorded detection: cycle index, ‖h‖, growth since the rise began, rising cycles.
WARNING = np.dtype([("cycle", np.int64), ("h_norm", np.float64), ("growth", np.float64),
                    ("rising_cycles", np.int64)])

#: The deformation's declaration: its settings (``K_c, B_c, A_c, h_min`` of the law,
#: the monitor's ``window``, ``growth``, ``fallback``) and its state.
DECLARATION = Component(
    "rfpt",
    doc="The RFPT deformation of the acceleration command and its convergence monitor.",
    section="§7",
    error=GainError,
    settings=(
        Setting("K_c", np.float64, -1e7, "the deformation's gain (its sign: docs/method.md §7)",
                unit="rad/s^2 or m/s^2", nonzero=True),
        Setting("B_c", np.float64, 1.0, "the factor of the sigmoid B = B_c σ(A_c ‖h‖)",
                nonzero=True),
        Setting("A_c", np.float64, 1e-8, "the sigmoid's scale of ‖h‖", unit="s^2/rad or s^2/m",
                low=0.0, strict=True),
        Setting("h_min", np.float64, 1e-10, "below this ‖h‖ the command is kept [choice]",
                unit="rad/s^2 or m/s^2", low=0.0),
        Setting("window", np.int64, 15, "the monitor's window: consecutive cycles of rising "
                "‖h‖ that (with growth) count as leaving the convergence region",
                unit="cycles", low=2, high=10**9, off=_NEVER),
        Setting("growth", np.float64, 1e3, "the monitor's factor of ‖h‖ over the window that "
                "counts as leaving the convergence region", low=1.0, strict=True),
        Setting("fallback", np.int64, "none", "what a detection does: none (recorded only), "
                "reset (r restarts from ddq_des), off (the deformation stops)",
                choices=FALLBACKS),
    ),
    state=(
        StateField("cycle", np.int64, "commands so far"),
        StateField("h_norm", np.float64, "‖h‖ of the last command [rad/s^2 or m/s^2]"),
        StateField("has_command", np.bool_, "r_{n−1} exists"),
        StateField("has_response", np.bool_, "f_{n−1} exists"),
        StateField("off", np.bool_, "the fallback 'off' happened"),
        StateField("h_last", np.float64, "the monitor's previous ‖h‖", reset=math.inf),
        StateField("h_start", np.float64, "‖h‖ where the current rise began (or the "
                   "envelope's floor)"),
        StateField("envelope", np.float64, "the envelope of recent ‖h‖ peaks"),
        StateField("rising", np.int64, "cycles of rising ‖h‖ so far"),
        StateField("warning_count", np.int64, "detections so far"),
        StateField("warnings", WARNING, f"the first {MAX_WARNINGS} detections",
                   shape=(MAX_WARNINGS,)),
    ),
)
#: The settings that are gains of a scenario (``gains.K_c``), and those of its monitor
#: (``rfpt_monitor.window``); ``h_min`` is no scenario key.
GAIN_SETTINGS = ("K_c", "B_c", "A_c")
MONITOR_SETTINGS = ("window", "growth", "fallback")
#: Below this ‖h‖ the command is kept (docs/method.md §7 [choice]).
H_MIN = DECLARATION.default("h_min")
#: Convergence monitor: consecutive cycles of rising ‖h‖ ...
MONITOR_WINDOW = DECLARATION.default("window")
#: ... and the growth factor over them that count as leaving the convergence region.
MONITOR_GROWTH = DECLARATION.default("growth")
#: The settings record of a deformation (the fields of :data:`DECLARATION`'s settings).
RFPT = DECLARATION.settings_dtype
#: The state record of a deformation (the fields of :data:`DECLARATION`'s state).
RFPT_STATE = DECLARATION.state_dtype
#: The deformation's vectors, joint by joint: the last command ``r`` and the last
#: response ``realized``.
RFPT_JOINT = np.dtype([("r", np.float64), ("realized", np.float64)])


@kernel
def sigmoid(x: float) -> float:
    """``σ(x) = x / (1 + |x|)`` (the sigmoid of :func:`rfpt_command`)."""
    return x / (1.0 + abs(x))


@kernel
def rfpt_command(settings, state, ddq_des, realized, r):
    """The deformed command ``r_n`` into ``r`` (n,) (docs/method.md §7).

    ``h = f_{n−1} − ddq_des_n`` (``realized`` holds ``f_{n−1}``); if
    ``‖h‖ > h_min``: ``B = B_c σ(A_c ‖h‖)``, ``r_n = (1 + B) r_{n−1} +
    B K_c h / ‖h‖``; ``r_0 = ddq_des_0``. Runs the convergence monitor and its
    fallback (module docstring); returns 1 when it detected leaving the
    convergence region in this cycle (recorded in the state's ``warnings``
    while there is room), else 0. ``settings``, ``state``: the records
    :data:`RFPT`, :data:`RFPT_STATE`.
    """
    c = settings[0]
    s = state[0]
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
        if s["rising"] >= c["window"] and norm >= c["growth"] * s["h_start"]:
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
            if c["fallback"] != FALLBACK_NONE:
                if c["fallback"] == FALLBACK_OFF:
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
    if norm > c["h_min"]:
        B = c["B_c"] * sigmoid(c["A_c"] * norm)
        step = B * c["K_c"] / norm
        for i in range(n):
            r[i] = (1.0 + B) * r[i] + step * (realized[i] - ddq_des[i])
    return detected


@kernel
def rfpt_observe(state, acceleration, realized):
    """Store the acceleration realised in this cycle (``f_n``) for the next command
    (``state``: the record :data:`RFPT_STATE`)."""
    for i in range(realized.shape[0]):
        realized[i] = acceleration[i]
    state[0]["has_response"] = True


class RFPTDeformation:
    """Adaptive deformation ``r_n`` of a desired acceleration ``ddq_des_n``.

    ``h = f_{n−1} − ddq_des_n`` with ``f_{n−1}`` the acceleration realised in
    the previous cycle; if ``‖h‖ > h_min``: ``B = B_c σ(A_c ‖h‖)``,
    ``r_n = (1 + B) r_{n−1} + B K_c h / ‖h‖``; ``r_0 = ddq_des_0``.
    Any controller that commands an acceleration can wrap its command in it.
    ``window``, ``growth``, ``fallback``: the convergence monitor (module
    docstring; ``window=None`` switches it off). The settings, their defaults
    and their allowed values are those of :data:`DECLARATION`.

    ``settings`` (:data:`RFPT`) and ``state`` (:data:`RFPT_STATE`: scalar state
    and the recorded detections) are records; ``vectors`` (n,) of
    :data:`RFPT_JOINT` the last command ``r`` and the last response
    ``realized``. A controller keeps both records in fields of its own record
    (one kernel argument), so they may be views.
    """

    def __init__(self, K_c: float = DECLARATION.defaults["K_c"],
                 B_c: float = DECLARATION.defaults["B_c"],
                 A_c: float = DECLARATION.defaults["A_c"], h_min: float = H_MIN, *,
                 window: int | None = MONITOR_WINDOW, growth: float = MONITOR_GROWTH,
                 fallback: str = DECLARATION.defaults["fallback"]):
        self.settings = DECLARATION.settings_record(
            {"K_c": K_c, "B_c": B_c, "A_c": A_c, "h_min": h_min, "window": window,
             "growth": growth, "fallback": fallback})
        self.state = DECLARATION.state_record()
        self.vectors = np.zeros(0, dtype=RFPT_JOINT)

    # -- settings ----------------------------------------------------------------------
    def setting(self, name: str):
        """The Python value of the setting ``name`` (of :data:`DECLARATION`)."""
        return DECLARATION[name].python(self.settings[0][name])

    K_c = property(lambda self: self.setting("K_c"))
    B_c = property(lambda self: self.setting("B_c"))
    A_c = property(lambda self: self.setting("A_c"))
    h_min = property(lambda self: self.setting("h_min"))
    window = property(lambda self: self.setting("window"),
                      doc="Cycles of rising ‖h‖ the monitor needs (None: the monitor is off).")
    growth = property(lambda self: self.setting("growth"))
    fallback = property(lambda self: self.setting("fallback"))

    def with_monitor(self, *, window: int | None = MONITOR_WINDOW,
                     growth: float = MONITOR_GROWTH,
                     fallback: str = DECLARATION.defaults["fallback"]) -> RFPTDeformation:
        """A new deformation with these gains and another convergence monitor:
        ``window`` cycles (>= 2; None: off), ``growth`` factor (> 1), ``fallback``
        one of :data:`FALLBACKS`. (Settings are frozen once built: this one is
        left as it is.)"""
        return RFPTDeformation(self.K_c, self.B_c, self.A_c, self.h_min, window=window,
                               growth=growth, fallback=fallback)

    # -- state -------------------------------------------------------------------------
    def reset(self, n: int | None = None) -> None:
        """Forget the previous command and response (``n``: allocate for n joints)."""
        DECLARATION.reset(self.state)
        if n is not None:
            self._allocate(n)

    def _allocate(self, n: int) -> None:
        if self.vectors.shape != (n,):
            self.vectors = np.zeros(n, dtype=RFPT_JOINT)

    @property
    def r(self) -> np.ndarray | None:
        """The last command ``r_n`` (None before the first)."""
        return self.vectors["r"] if self.state[0]["has_command"] else None

    @property
    def realized(self) -> np.ndarray | None:
        """The last response ``f_n`` given to :meth:`observe` (None before the first)."""
        return self.vectors["realized"] if self.state[0]["has_response"] else None

    cycle = property(lambda self: int(self.state[0]["cycle"]))
    h_norm = property(lambda self: float(self.state[0]["h_norm"]))
    warning_count = property(lambda self: int(self.state[0]["warning_count"]))

    @property
    def warnings(self) -> list[dict]:
        """The recorded detections (at most :data:`MAX_WARNINGS`)."""
        fallback = self.fallback
        kept = min(self.warning_count, MAX_WARNINGS)
        return [{"cycle": int(w["cycle"]), "h_norm": float(w["h_norm"]),
                 "growth": float(w["growth"]), "rising_cycles": int(w["rising_cycles"]),
                 "fallback": fallback} for w in self.state[0]["warnings"][:kept]]

    # -- the law -----------------------------------------------------------------------
    def command(self, ddq_des: np.ndarray) -> np.ndarray:
        """The deformed command ``r_n`` for this cycle, shape (n,) (a copy)."""
        ddq_des = as_array(ddq_des)
        if self.vectors.shape != ddq_des.shape:
            self._allocate(ddq_des.size)
            self.state[0]["has_command"] = self.state[0]["has_response"] = False
        v = self.vectors
        rfpt_command(self.settings, self.state, ddq_des, v["realized"], v["r"])
        return v["r"].copy()

    def observe(self, realized: np.ndarray) -> None:
        """Store the acceleration the plant realised in this cycle (``f_n``)."""
        realized = as_array(realized)
        self._allocate(realized.size)
        rfpt_observe(self.state, realized, self.vectors["realized"])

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
