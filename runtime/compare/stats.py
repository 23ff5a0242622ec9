"""Statistics of the comparison: per-placement aggregates, scorer–outcome correlation, and
paired confidence intervals.

* per placement: runs, completed runs, waypoints reached (mean and App. C whisker figures),
  the mean error at each waypoint over the runs that reached it (fig. 5.5), the mean bumps per
  leg, the failures and their reasons, the penalized run score of :mod:`runtime.simscore.score`;
* correlation between each scorer and each outcome across placements: Spearman's ρ (ranks,
  what an optimizer cares about) and Pearson's r, with the number of placements — with a
  handful of placements these are descriptive, not tests;
* a paired bootstrap CI for "placement A minus placement B" on runs with the same seeds
  (common random numbers: the same simulated worlds), for the mean waypoint error and the
  completed-run rate.  Unpaired runs fall back to an independent bootstrap.
"""

from __future__ import annotations

import math

import numpy as np

from runtime.replay.metrics import whisker_stats
from runtime.simscore.score import DEFAULT_PENALTY_M, run_score


def run_mean_error(r: dict) -> float | None:
    """Mean error over the waypoints this run reached (the start excluded)."""
    e = [w["error_m"] for w in r["waypoints"] if w["error_m"] is not None and w["waypoint"] > 0]
    return float(np.mean(e)) if e else None


def aggregate(rows: list[dict], penalty_m: float = DEFAULT_PENALTY_M) -> dict:
    n = len(rows)
    n_wp = max((r["n_waypoints"] for r in rows), default=0)
    reached = [r["reached"] for r in rows]
    per_wp = []
    for i in range(n_wp):
        errs = [
            w["error_m"]
            for r in rows
            for w in r["waypoints"]
            if w["waypoint"] == i and w["error_m"] is not None
        ]
        bumps = [w["bumps"] for r in rows for w in r["waypoints"] if w["waypoint"] == i]
        per_wp.append(
            {
                "waypoint": i,
                "runs_reached": len(errs),
                "mean_error_m": float(np.mean(errs)) if errs else None,
                "errors_m": [round(e, 4) for e in errs],
                "mean_bumps": float(np.mean(bumps)) if bumps else None,
            }
        )
    legs = sum(r.get("legs", 0) for r in rows)
    bumps = sum(r.get("bumps", 0) for r in rows)
    reasons: dict[str, int] = {}
    for r in rows:
        if not r["ok"]:
            key = (
                r["reason"].split(" m >")[0] if "estimated distance" in r["reason"] else r["reason"]
            )
            key = "estimated distance > max" if "estimated distance" in key else key
            reasons[key] = reasons.get(key, 0) + 1
    mean_errs = [e for e in (run_mean_error(r) for r in rows) if e is not None]
    ws = whisker_stats(reached) if reached else None
    scores = [run_score(r, penalty_m) for r in rows]
    return {
        "runs": n,
        "completed": int(sum(r["ok"] for r in rows)),
        "failures": n - int(sum(r["ok"] for r in rows)),
        "failure_reasons": reasons,
        "reached_mean": float(np.mean(reached)) if reached else None,
        "reached": reached,
        "reached_whiskers": None if ws is None else ws.__dict__ | {"outliers": list(ws.outliers)},
        "mean_waypoint_error_m": float(np.mean(mean_errs)) if mean_errs else None,
        "penalized_score_m": float(np.mean(scores)) if scores else None,
        "bumps_per_leg": bumps / legs if legs else None,
        "bumps": bumps,
        "legs": legs,
        "per_waypoint": per_wp,
        "n_waypoints": n_wp,
    }


def correlations(scores: dict[str, dict[str, float]], outcomes: dict[str, dict]) -> dict:
    """For each scorer and outcome: Spearman ρ and Pearson r across placements."""
    from scipy import stats as st

    labels = [p for p in outcomes if p in scores]
    keys = ("reached_mean", "mean_waypoint_error_m", "penalized_score_m", "completed")
    scorer_names = sorted({s for p in labels for s in scores[p]})
    out: dict = {}
    for s in scorer_names:
        out[s] = {}
        for k in keys:
            xs, ys = [], []
            for p in labels:
                x, y = scores[p].get(s), outcomes[p].get(k)
                if x is None or y is None or not math.isfinite(x) or not math.isfinite(y):
                    continue
                xs.append(float(x))
                ys.append(float(y))
            if len(xs) < 3 or len(set(xs)) < 2 or len(set(ys)) < 2:
                out[s][k] = {"n": len(xs), "spearman": None, "pearson": None}
                continue
            out[s][k] = {
                "n": len(xs),
                "spearman": float(st.spearmanr(xs, ys).statistic),
                "pearson": float(st.pearsonr(xs, ys).statistic),
            }
    return out


def paired_ci(
    a: list[dict], b: list[dict], metric, n_boot: int = 5000, seed: int = 0, level: float = 0.95
) -> dict:
    """Bootstrap CI of mean(metric(A)) − mean(metric(B)); paired on seeds when they match."""
    rng = np.random.default_rng(seed)
    by_a = {r["seed"]: r for r in a}
    by_b = {r["seed"]: r for r in b}
    common = sorted(set(by_a) & set(by_b))
    paired = len(common) >= max(2, min(len(a), len(b)) // 2)
    if paired:
        pairs = [(metric(by_a[s]), metric(by_b[s])) for s in common]
        pairs = [(x, y) for x, y in pairs if x is not None and y is not None]
        d = np.array([x - y for x, y in pairs], dtype=float)
        if len(d) < 2:
            return {"paired": True, "n": len(d), "diff": None, "low": None, "high": None}
        boots = d[rng.integers(0, len(d), (n_boot, len(d)))].mean(axis=1)
        diff = float(d.mean())
        n = len(d)
    else:
        xa = np.array([v for v in map(metric, a) if v is not None], float)
        xb = np.array([v for v in map(metric, b) if v is not None], float)
        if len(xa) < 2 or len(xb) < 2:
            return {
                "paired": False,
                "n": min(len(xa), len(xb)),
                "diff": None,
                "low": None,
                "high": None,
            }
        boots = xa[rng.integers(0, len(xa), (n_boot, len(xa)))].mean(axis=1) - xb[
            rng.integers(0, len(xb), (n_boot, len(xb)))
        ].mean(axis=1)
        diff = float(xa.mean() - xb.mean())
        n = min(len(xa), len(xb))
    lo, hi = np.quantile(boots, [(1 - level) / 2, 1 - (1 - level) / 2])
    return {
        "paired": paired,
        "n": n,
        "diff": diff,
        "low": float(lo),
        "high": float(hi),
        "level": level,
        "excludes_zero": bool(lo > 0 or hi < 0),
    }
