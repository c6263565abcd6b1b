"""Lost tracking: a run that completed but ends farther from its nominal motion
than the motion is large (docs/method.md §15).

The criterion is scale-free, per joint ``j``: the run has *lost tracking*
when, over the final :data:`FINAL_WINDOW` of its logged time,

    max |e_j|  >  size_j = (max qN_j − min qN_j) + |e_j(0)| + SIZE_FLOOR

(the peak-to-peak range of the joint's nominal motion over the run, plus the
error it started with). A controller that let the joint stand still where it
started would stay within ``size_j``, so a larger error is worse than doing
nothing. :data:`SIZE_FLOOR` (1 mrad or 1 mm) is the only absolute tolerance:
a joint whose nominal motion does not move and that starts on it is judged
against it alone, so a tracking error of a few µrad on a still joint is not
"lost". A non-finite error (or nominal motion) in the window counts as lost.
"""

from __future__ import annotations

import numpy as np

#: The final part of a run that is judged, as a fraction of its logged time span.
FINAL_WINDOW = 0.1
#: Absolute floor of a joint's motion size [rad or m] (see the module docstring).
SIZE_FLOOR = 1e-3
#: The status of a run that completed but lost tracking.
LOST_TRACKING = "lost-tracking"


def lost_tracking(t: np.ndarray, e: np.ndarray, qN: np.ndarray,
                  joint_names: list[str]) -> str | None:
    """The message of a run that lost tracking, or None.

    ``t`` (K,) [s]; ``e``, ``qN`` (K, n): the logged error and nominal motion.
    """
    t, e, qN = np.asarray(t), np.asarray(e), np.asarray(qN)
    if t.size == 0:
        return None
    start = t[-1] - FINAL_WINDOW * (t[-1] - t[0])
    final = np.max(np.abs(e[t >= start]), axis=0)
    size = np.ptp(qN, axis=0) + np.abs(e[0]) + SIZE_FLOOR
    # "not <=" also catches NaN in the error or in the size.
    lost = [j for j in range(e.shape[1]) if not final[j] <= size[j]]
    if not lost:
        return None
    worst = ", ".join(f"{joint_names[j]} {final[j]:.3g} (its motion spans {size[j]:.3g})"
                      for j in lost)
    return (f"lost tracking: over the last {FINAL_WINDOW:.0%} of the run max |e| exceeds the "
            f"size of the nominal motion on {len(lost)} joint(s): {worst}")


__all__ = ["FINAL_WINDOW", "LOST_TRACKING", "SIZE_FLOOR", "lost_tracking"]
