"""Robust Fixed Point Transformation of an acceleration command (SPEC section 4, paper eq. 9).

The fixed-point iteration converges only in a region (roughly: the
response's sensitivity to the command, ``H^-1 H^``, must keep
``|1 − B_c A_c |K_c| λ| < 1``). :class:`RFPTDeformation` watches for leaving
it: ``‖h‖`` rising in every one of at least ``window`` consecutive cycles
(default :data:`MONITOR_WINDOW` = 15) and by a factor of at least ``growth``
(default :data:`MONITOR_GROWTH` = 1000) since the rise began is a divergence
of the iteration, not the slow drift of a converged one. The growth is
measured from the larger of ``‖h‖`` where the rise began and
:data:`ENVELOPE_FRACTION` of the recent peaks of ``‖h‖`` (an envelope that
decays by :data:`ENVELOPE_DECAY` per cycle without a rise), so a climb out
of a near-zero dip back to the usual level does not count (without that
floor, paper-nominal-rfpt gave one false alarm in 60 s: 3.5e-6 to 3.5e-3
over 1246 cycles). With the floor there is no detection in 60 s of
paper-nominal-rfpt and paper-lugre-rfpt, 20 s of ur5-lugre, 10 s of the
arm settings on the panda and the z1, and one on the xarm7 (at 6.26 s,
where ``‖h‖`` bursts from ~30 to 2.9e4 m/s² in 140 cycles); a diverging
iteration grows by 1.2-2× per cycle. Each
detection is recorded (:meth:`RFPTDeformation.diagnostics`: a simulation's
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

from .gains import finite_scalar, positive_scalar

#: Below this ‖h‖ the command is kept (SPEC section 4 [choice]).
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
#: Detections kept in detail (later ones are only counted).
MAX_WARNINGS = 100


def sigmoid(x: float) -> float:
    """``σ(x) = x / (1 + |x|)``."""
    return x / (1.0 + abs(x))


class RFPTDeformation:
    """Adaptive deformation ``r_n`` of a desired acceleration ``ddq_des_n``.

    ``h = f_{n−1} − ddq_des_n`` with ``f_{n−1}`` the acceleration realised in
    the previous cycle; if ``‖h‖ > h_min``: ``B = B_c σ(A_c ‖h‖)``,
    ``r_n = (1 + B) r_{n−1} + B K_c h / ‖h‖``; ``r_0 = ddq_des_0``.
    Any controller that commands an acceleration can wrap its command in it.
    ``window``, ``growth``, ``fallback``: the convergence monitor (module
    docstring; ``window=None`` switches it off).
    """

    def __init__(
        self, K_c: float = -1e7, B_c: float = 1.0, A_c: float = 1e-8, h_min: float = H_MIN,
        *, window: int | None = MONITOR_WINDOW, growth: float = MONITOR_GROWTH,
        fallback: str = "none",
    ):
        self.K_c = finite_scalar(K_c, "K_c", nonzero=True)
        self.B_c = finite_scalar(B_c, "B_c", nonzero=True)
        self.A_c = positive_scalar(A_c, "A_c")
        self.h_min = positive_scalar(h_min, "h_min", allow_zero=True)
        self.monitor(window=window, growth=growth, fallback=fallback)
        self.reset()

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
        self.window = None if window is None else int(window)
        self.growth = growth
        self.fallback = fallback
        # Off: a window no run reaches.
        self._window = self.window if self.window is not None else 2**62

    def reset(self) -> None:
        """Forget the previous command and response."""
        self.r: np.ndarray | None = None
        self.realized: np.ndarray | None = None
        self.h_norm = 0.0
        # The monitor's state: cycles commanded, the rise of ‖h‖ in progress.
        self.cycle = 0
        self._h_last = math.inf
        self._h_start = 0.0
        self._envelope = 0.0
        self._rising = 0
        self.warnings: list[dict] = []
        self.warning_count = 0
        self.__dict__.pop("command", None)  # undo a fallback "off"

    def command(self, ddq_des: np.ndarray) -> np.ndarray:
        """The deformed command ``r_n`` for this cycle, shape (n,)."""
        self.cycle += 1
        if self.r is None or self.realized is None:
            self.r = np.array(ddq_des, dtype=float)
            self.h_norm = 0.0
            return self.r
        h = self.realized - ddq_des
        norm = math.sqrt(h.dot(h))  # what np.linalg.norm computes, without its overhead
        self.h_norm = norm
        # -- convergence monitor (module docstring) --
        if norm > self._h_last:
            self._rising += 1
            if self._rising >= self._window and norm >= self.growth * self._h_start:
                self._h_last = norm
                handled = self._left_region(ddq_des, norm)
                if handled is not None:
                    return handled
        else:
            self._rising = 0
            envelope = self._envelope * ENVELOPE_DECAY
            self._envelope = envelope = norm if norm > envelope else envelope
            floor = ENVELOPE_FRACTION * envelope
            self._h_start = norm if norm > floor else floor
        self._h_last = norm
        if norm > self.h_min:
            B = self.B_c * sigmoid(self.A_c * norm)
            self.r = (1.0 + B) * self.r + (B * self.K_c / norm) * h
        return self.r

    def observe(self, realized: np.ndarray) -> None:
        """Store the acceleration the plant realised in this cycle (``f_n``)."""
        self.realized = np.array(realized, dtype=float)

    # -- the convergence monitor -------------------------------------------------------
    def _left_region(self, ddq_des: np.ndarray, norm: float) -> np.ndarray | None:
        """Record a detection and apply the fallback; the command to use, or None
        to deform as usual."""
        self.warning_count += 1
        if len(self.warnings) < MAX_WARNINGS:
            self.warnings.append({
                "cycle": self.cycle - 1,
                "h_norm": norm,
                "growth": norm / self._h_start if self._h_start > 0.0 else math.inf,
                "rising_cycles": self._rising,
                "fallback": self.fallback,
            })
        self._rising = 0
        self._h_start = norm
        if self.fallback == "reset":
            self.r = np.array(ddq_des, dtype=float)
            return self.r
        if self.fallback == "off":
            # The instance attribute shadows the method for the rest of the run
            # (reset() removes it): no per-cycle test on the normal path.
            self.command = self._undeformed
            return self._undeformed(ddq_des)
        return None

    def _undeformed(self, ddq_des: np.ndarray) -> np.ndarray:
        self.cycle += 1
        self.r = np.array(ddq_des, dtype=float)
        return self.r

    def diagnostics(self, dt: float | None = None) -> dict:
        """The monitor's settings and detections (JSON-able); with ``dt`` [s] each
        detection also has its ``time`` (cycle × dt)."""
        warnings = []
        for w in self.warnings:
            w = dict(w)
            if dt is not None:
                w["time"] = w["cycle"] * dt
            warnings.append(w)
        return {
            "window": self.window,
            "growth": self.growth,
            "fallback": self.fallback,
            "count": self.warning_count,
            "first_time": warnings[0].get("time") if warnings else None,
            "warnings": warnings,
        }
