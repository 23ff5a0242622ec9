"""The comparison's figures (matplotlib, Agg): fig. 5.6 and fig. 5.5 of the thesis.

* :func:`reached_boxplot` — box and whiskers of the waypoints reached per placement, drawn with
  ``Axes.bxp`` from :func:`runtime.replay.metrics.whisker_stats` (App. C's quartiles: medians
  of the halves *including* the median; whiskers: the most extreme points within 1.5 IQR), so
  the figure shows exactly the statistics the report prints, not matplotlib's percentiles.
* :func:`error_lines` — mean error at each waypoint per placement, over the runs that reached
  it; the thinner lines are the single runs.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from plumbing.atomic import write_atomic  # noqa: E402
from runtime.replay.metrics import whisker_stats  # noqa: E402


def _save(fig, path: Path) -> str:
    try:
        write_atomic(path, lambda tmp: fig.savefig(tmp, dpi=110, bbox_inches="tight"))
    finally:
        plt.close(fig)
    return str(path)


def reached_boxplot(groups: dict[str, list[dict]], path: Path, n_waypoints: int) -> str:
    labels = list(groups)
    stats = []
    for lab in labels:
        reached = [r["reached"] for r in groups[lab]]
        w = whisker_stats(reached)
        stats.append(
            {
                "label": f"{lab}\n(n={len(reached)})",
                "med": w.median,
                "q1": w.q1,
                "q3": w.q3,
                "whislo": w.low_whisker,
                "whishi": w.high_whisker,
                "fliers": list(w.outliers),
            }
        )
    fig, ax = plt.subplots(figsize=(1.6 + 1.3 * len(labels), 4.0))
    ax.bxp(stats, showfliers=True)
    ax.set_ylabel("waypoints reached (start included)")
    ax.set_ylim(0, n_waypoints + 0.5)
    ax.set_title("Waypoints reached per placement (fig. 5.6; whiskers per App. C)")
    ax.grid(axis="y", alpha=0.3)
    return _save(fig, path)


def error_lines(groups: dict[str, list[dict]], path: Path, n_waypoints: int) -> str:
    fig, ax = plt.subplots(figsize=(7.5, 4.2))
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for k, (lab, rows) in enumerate(groups.items()):
        c = colors[k % len(colors)]
        for r in rows:
            pts = [
                (w["waypoint"], w["error_m"]) for w in r["waypoints"] if w["error_m"] is not None
            ]
            if pts:
                ax.plot(*zip(*pts), color=c, alpha=0.15, lw=0.8)
        means = []
        for i in range(n_waypoints):
            e = [
                w["error_m"]
                for r in rows
                for w in r["waypoints"]
                if w["waypoint"] == i and w["error_m"] is not None
            ]
            if e:
                means.append((i, sum(e) / len(e)))
        if means:
            ax.plot(*zip(*means), color=c, lw=2.2, marker="o", ms=4, label=lab)
    ax.set_xlabel("waypoint")
    ax.set_ylabel("error at waypoint (m)")
    ax.set_title("Error by waypoint (fig. 5.5): mean over the runs that reached it")
    ax.set_xticks(range(n_waypoints))
    ax.grid(alpha=0.3)
    ax.legend()
    return _save(fig, path)
