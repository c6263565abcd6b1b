"""Which samples a Coulomb-plus-viscous model can fit under LuGre friction: batch least squares.

Run:  nice python benchmarks/friction_rows.py [--duration 10] [--bandwidth 20]
      [--speeds 0.05 0.1 0.2 0.3 0.5] [--guards 0.02 0.05 0.1 0.2]

One run of ``ur5-lugre`` (LuGre at the elbow: σ0 = 1e4, σ1 = 100, σ2 = 0.4, Fc = 3,
Fs = 4.5, vs = 0.01) with ``composite-slotine-li-rfpt``, viscous and Coulomb columns at
the elbow (base space) and ``friction_min_speed = 0`` (the law without the rule), logged
every cycle. On its exact ``q, dq, ddq, τ`` the script fits ``Θ`` by least squares,
``Z(q, dq, ddq) Θ = τ`` over the logged rows, leaving out the elbow's rows (the only
rows the friction enters) of the cycles a selection names, and prints the
base-parameter error ``‖Θ_fit − Θ‖ / ‖Θ‖`` and the friction estimates against LuGre's
steady-sliding equivalents (``F_v = σ2``, ``F_c = Fc``, docs/method.md §15):

- **raw**: every cycle's ``Z`` and ``τ``; left out: ``|dq| < v_min`` (``--speeds``),
  and/or the ``--guards`` seconds after each reversal of the elbow's velocity;
- **filtered**: the composite law's samples are filtered (``λ/(s + λ)``, λ =
  ``--bandwidth``, docs/method.md §18), so ``F[Z] Θ = F[τ]``; left out: slow at the
  sample only, slow anywhere in the window ``3/λ`` before it, or the law's rule
  (:mod:`adaptive_rfpt.controllers.slow_rows`: the slow share ``F[|dq| < v_min]`` above
  ``SLOW_SHARE``, started at 0 or, as the law does, at 1).

The raw fits start at 0.2 s and the filtered at 0.3 s unless said ("from 0"): the
run's first millisecond holds the bristle's start (z = 0 on a joint moving at
0.5 rad/s: a presliding spike of up to 57 N m).
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np


def logged_run(duration: float):
    """The run (log every cycle), its space and ``Z`` of every row (K, n, dim)."""
    from adaptive_rfpt.scenarios import get_scenario

    sc = get_scenario("ur5-lugre")
    sc = sc.replace(controller="composite-slotine-li-rfpt", duration=duration, log_every=1,
                    parameter_space={"kind": "base", "viscous": ["elbow_joint"],
                                     "coulomb": ["elbow_joint"]},
                    gains={**sc.gains, "friction_min_speed": 0.0})
    built = sc.build()
    result = built.run()
    space = built.controller.space
    Z = np.empty((len(result.t), result.n, space.dim))
    for k in range(len(result.t)):
        Z[k] = space.regressor(result.q[k], result.dq[k], result.ddq[k])
    return result, space, Z


def first_order(u: np.ndarray, a: float, start: float = 0.0) -> np.ndarray:
    """``F[u]_k = a F[u]_{k−1} + (1 − a) u_k`` along axis 0, ``F[u]_{−1} = start``."""
    out = np.empty_like(u, dtype=float)
    acc = np.full(u.shape[1:], start, dtype=float)
    for k in range(u.shape[0]):
        acc = a * acc + (1.0 - a) * u[k]
        out[k] = acc
    return out


def fit(Z: np.ndarray, tau: np.ndarray, keep: np.ndarray) -> np.ndarray:
    """Least squares over the rows ``keep`` (K, n) of ``Z`` (K, n, dim), ``tau`` (K, n)."""
    rows = keep.reshape(-1)
    return np.linalg.lstsq(Z.reshape(-1, Z.shape[2])[rows], tau.reshape(-1)[rows],
                           rcond=None)[0]


def since_reversal(t: np.ndarray, v: np.ndarray) -> np.ndarray:
    """The time since the last sign change of ``v`` at each row [s] (inf before the first)."""
    flips = np.flatnonzero(np.diff(np.sign(v)) != 0) + 1
    if not flips.size:
        return np.full(len(t), np.inf)
    last = np.searchsorted(flips, np.arange(len(t)), side="right") - 1
    return np.where(last >= 0, t - t[flips[np.maximum(last, 0)]], np.inf)


def main(argv=None) -> list[dict]:
    """Print the table; returns its rows (``samples``, ``selection``, ``left_out``,
    ``error``, ``F_v``, ``F_c``)."""
    from adaptive_rfpt.controllers.slow_rows import SLOW_SHARE

    parser = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    parser.add_argument("--duration", type=float, default=10.0)
    parser.add_argument("--bandwidth", type=float, default=20.0)
    parser.add_argument("--speeds", type=float, nargs="+", default=[0.05, 0.1, 0.2, 0.3, 0.5])
    parser.add_argument("--guards", type=float, nargs="+", default=[0.02, 0.05, 0.1, 0.2])
    args = parser.parse_args(argv)
    t0 = time.perf_counter()
    result, space, Z = logged_run(args.duration)
    t, tau, theta = result.t, result.tau, result.theta_true
    names = space.names
    iv, ic = names.index("elbow_joint.F_v"), names.index("elbow_joint.F_c")
    elbow = result.joint("elbow_joint")
    v = result.dq[:, elbow]
    K, n = tau.shape
    norm = np.linalg.norm(theta)
    print(f"# friction rows: ur5-lugre, {args.duration:g} s logged every cycle, "
          f"{time.strftime('%Y-%m-%d %H:%M')}; LuGre's equivalents F_v = {theta[iv]:g}, "
          f"F_c = {theta[ic]:g}\n")
    print("| samples | selection (elbow rows left out) | left out | error | F_v | F_c |")
    print("|---|---|---:|---:|---:|---:|")

    rows = []

    def row(kind, label, Zs, taus, slow, start):
        keep = np.ones((K, n), bool)
        keep[:, elbow] = ~slow
        keep &= (t >= start)[:, None]
        x = fit(Zs, taus, keep)
        out = 100 * slow[t >= start].mean()
        rows.append(dict(samples=kind, selection=label, left_out=out / 100, F_v=x[iv], F_c=x[ic],
                         error=np.linalg.norm(x - theta) / norm))
        print(f"| {kind} | {label} | {out:.0f} % | {100 * np.linalg.norm(x - theta) / norm:.3g} %"
              f" | {x[iv]:.3f} | {x[ic]:.3f} |", flush=True)

    none = np.zeros(K, bool)
    row("raw", "none", Z, tau, none, 0.2)
    row("raw", "none, from 0", Z, tau, none, 0.0)
    for v_min in args.speeds:
        row("raw", f"\\|dq\\| < {v_min:g}", Z, tau, np.abs(v) < v_min, 0.2)
        row("raw", f"\\|dq\\| < {v_min:g}, from 0", Z, tau, np.abs(v) < v_min, 0.0)
    since = since_reversal(t, v)
    for guard in args.guards:
        row("raw", f"{guard:g} s after a reversal", Z, tau, since < guard, 0.2)
    a = math.exp(-args.bandwidth * (t[1] - t[0]))
    Zf, tf = first_order(Z, a), first_order(tau, a)
    window = max(1, round(3.0 / args.bandwidth / (t[1] - t[0])))
    row("filtered", "none", Zf, tf, none, 0.3)
    for v_min in args.speeds:
        slow = (np.abs(v) < v_min).astype(float)
        row("filtered", f"\\|dq\\| < {v_min:g} at the sample", Zf, tf, slow > 0, 0.3)
        recent = np.convolve(slow, np.ones(window))[:K] > 0  # slow within the window
        row("filtered", f"\\|dq\\| < {v_min:g} within 3/λ", Zf, tf, recent, 0.3)
        previous = np.concatenate([[0.0], slow[:-1]])  # the flag one cycle late, like τ_f
        for start in (0.0, 1.0):
            share = first_order(previous, a, start)
            row("filtered", f"share of \\|dq\\| < {v_min:g} > {SLOW_SHARE:g}, s_0 = {start:g}, "
                "from 0", Zf, tf, share > SLOW_SHARE, 0.0)
    print(f"\nreversals of the elbow's velocity: {int((np.diff(np.sign(v)) != 0).sum())}; "
          f"total wall time {time.perf_counter() - t0:.0f} s")
    return rows


if __name__ == "__main__":
    main()
