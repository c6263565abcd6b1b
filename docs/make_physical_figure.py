"""The figure and the README table of the physical-consistency sweep.

Run:  python docs/make_physical_figure.py [docs/physical_sweep.csv]

Reads the CSV that ``benchmarks/physical_sweep.py`` writes and makes
``docs/physical_consistency.png``: per robot and controller, the fraction of
runs whose estimate left physical consistency (some link not a physical body,
or ``H^`` not positive definite), and the distributions of the tracking
error after the transient, of the final base-parameter error and of the cost
per cycle. Prints the Markdown table of the README section "Physically
consistent adaptation".
"""

from __future__ import annotations

import csv
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

HERE = Path(__file__).resolve().parent
CONFIGS = ("unguarded", "safeguard", "log-cholesky", "natural", "composite")
LABELS = {"unguarded": "modified S-L,\nbase, unguarded",
          "safeguard": "modified S-L,\nbase, safeguard",
          "log-cholesky": "modified S-L,\nlog-cholesky",
          "natural": "natural law,\nlog-cholesky",
          "composite": "composite S-L,\nbase, unguarded"}
COLORS = {"panda": "tab:blue", "ur5": "tab:orange"}


def load(path: Path) -> list[dict]:
    with path.open() as f:
        rows = list(csv.DictReader(f))
    for r in rows:
        for key in ("max_abs_error", "base_error_final", "min_eig_H_hat", "us_per_cycle",
                    "simulated_time"):
            r[key] = float(r[key]) if r[key] not in ("", "None") else np.nan
        for key in ("H_definite", "links_consistent"):
            r[key] = r[key] == "True"
    return rows


def summary(rows: list[dict], robot: str, config: str) -> dict:
    sel = [r for r in rows if r["robot"] == robot and r["config"] == config]
    if not sel:
        return {}
    links = np.array([not r["links_consistent"] for r in sel])
    H = np.array([not r["H_definite"] for r in sel])
    err = np.array([r["max_abs_error"] for r in sel])
    base = np.array([r["base_error_final"] for r in sel])
    us = np.array([r["us_per_cycle"] for r in sel])
    return {"runs": len(sel), "links": links.mean(), "H": H.mean(), "either": (links | H).mean(),
            "diverged": np.mean([r["status"] != "completed" for r in sel]), "err": err,
            "base": base, "us": us}


def pct(x, q):
    return float(np.nanpercentile(x, q))


def fixed(x: float, digits: int) -> str:
    """``x`` with ``digits`` decimals, or two significant digits when that shows 0."""
    return f"{x:.{digits}f}" if abs(x) >= 10.0 ** -digits or x == 0 else f"{x:.2g}"


def table(rows: list[dict]) -> str:
    lines = ["| robot | controller (space) | runs | a link leaves physical consistency | "
             "H^ loses definiteness | either | diverged | max abs(e) after 2 s [mrad], "
             "median (90 %) | final base-parameter error, median (90 %) | µs per cycle |",
             "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for robot in ("panda", "ur5"):
        for config in CONFIGS:
            s = summary(rows, robot, config)
            if not s:
                continue
            label = LABELS[config].replace("\n", " ")
            lines.append(
                f"| {robot} | {label} | {s['runs']} | {100 * s['links']:.1f} % | "
                f"{100 * s['H']:.1f} % | {100 * s['either']:.1f} % | "
                f"{100 * s['diverged']:.1f} % | {fixed(1e3 * pct(s['err'], 50), 2)} "
                f"({fixed(1e3 * pct(s['err'], 90), 2)}) | "
                f"{fixed(100 * pct(s['base'], 50), 1)} % "
                f"({fixed(100 * pct(s['base'], 90), 1)} %) | {pct(s['us'], 50):.1f} |")
    return "\n".join(lines)


def figure(rows: list[dict], out: Path) -> None:
    fig, axes = plt.subplots(2, 2, figsize=(12, 8.5))
    x = np.arange(len(CONFIGS))
    width = 0.38
    ax = axes[0, 0]
    for k, robot in enumerate(("panda", "ur5")):
        s = [summary(rows, robot, c) for c in CONFIGS]
        links = [100 * v["links"] for v in s]
        H = [100 * v["H"] for v in s]
        pos = x + (k - 0.5) * width
        ax.bar(pos, links, width, color=COLORS[robot], alpha=0.45,
               label=f"{robot}: a link not physical")
        ax.bar(pos, H, width * 0.5, color=COLORS[robot], label=f"{robot}: H^ not ≻ 0")
        for p, v in zip(pos, links, strict=True):
            ax.text(p, v + 1, f"{v:.0f}%", ha="center", fontsize=8)
    ax.set_ylabel("runs [%]")
    ax.set_ylim(0, 110)
    ax.set_title("estimate leaves physical consistency (any checked row)")
    ax.legend(fontsize=8, loc="center")
    panels = ((axes[0, 1], "err", 1e3, "max |e| after 2 s [mrad]", True),
              (axes[1, 0], "base", 100.0, "final base-parameter error [%]", True),
              (axes[1, 1], "us", 1.0, "µs per cycle (2 workers busy)", False))
    for ax, key, scale, title, log in panels:
        for k, robot in enumerate(("panda", "ur5")):
            data = [scale * summary(rows, robot, c)[key] for c in CONFIGS]
            data = [d[np.isfinite(d)] for d in data]
            parts = ax.boxplot(data, positions=x + (k - 0.5) * width, widths=width * 0.8,
                               patch_artist=True, showfliers=True,
                               flierprops={"markersize": 2})
            for box in parts["boxes"]:
                box.set_facecolor(COLORS[robot])
                box.set_alpha(0.6)
        ax.set_title(title)
        if log:
            ax.set_yscale("log")
    for ax in axes.flat:
        ax.set_xticks(x)
        ax.set_xticklabels([LABELS[c] for c in CONFIGS], fontsize=8)
        ax.grid(axis="y", alpha=0.3)
    runs = {c: summary(rows, "panda", c).get("runs", 0) for c in CONFIGS}
    fewer = "".join(f", {LABELS[c].split(',')[0]} {k}" for c, k in runs.items()
                    if k != runs["unguarded"])
    fig.suptitle(f"{runs['unguarded']} seeded model errors per robot{fewer} (link masses "
                 "0.3–3×, second moments ±30 %, centres of mass ±3 cm), 5 s each; blue: "
                 "panda, orange: ur5", fontsize=10)
    fig.tight_layout()
    fig.savefig(out, dpi=110)


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    path = Path(argv[0]) if argv else HERE / "physical_sweep.csv"
    rows = load(path)
    figure(rows, HERE / "physical_consistency.png")
    print(table(rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
