"""Turning simulated runs into one number per placement (lower is better).

Run score (our definition; §6.2 asks for "how the robot does"): the mean, over the route's
waypoints 1..W−1, of the true distance to the waypoint when the robot declared it reached; a
waypoint the run never reached (it failed before, Tables E.4–E.6) counts ``penalty_m``
(default 4 m: the procedure's own abort distance, so failing costs at least as much as the
worst error a reached waypoint can plausibly have).  The placement score is the mean of the
run scores over M runs; its standard error is ``std(run scores, ddof=1) / sqrt(M)``.
"""

from __future__ import annotations

import math

import numpy as np

DEFAULT_PENALTY_M = 4.0


def run_score(run: dict, penalty_m: float = DEFAULT_PENALTY_M) -> float:
    n = int(run["n_waypoints"])
    if n <= 1:
        return 0.0
    errs = {w["waypoint"]: w["error_m"] for w in run["waypoints"] if w["error_m"] is not None}
    vals = [errs.get(i, penalty_m) for i in range(1, n)]
    return float(np.mean(vals))


def summarize(runs: list[dict], penalty_m: float = DEFAULT_PENALTY_M) -> dict:
    scores = np.array([run_score(r, penalty_m) for r in runs], dtype=float)
    m = len(scores)
    se = float(scores.std(ddof=1) / math.sqrt(m)) if m > 1 else math.nan
    reached_errs = [
        w["error_m"]
        for r in runs
        for w in r["waypoints"]
        if w["error_m"] is not None and w["waypoint"] > 0
    ]
    return {
        "score": float(scores.mean()) if m else math.nan,
        "stderr": se,
        "runs": m,
        "completed": int(sum(1 for r in runs if r["ok"])),
        "mean_reached": float(np.mean([r["reached"] for r in runs])) if m else math.nan,
        "mean_error_reached_m": float(np.mean(reached_errs)) if reached_errs else math.nan,
        "run_scores": [round(float(s), 4) for s in scores],
        "penalty_m": penalty_m,
    }
