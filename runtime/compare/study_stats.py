"""Statistics of a declared experiment: scorer-outcome correlations across the placements of
all sites with bootstrap CIs, the held-out paired test, the engines' speed and agreement.

Correlation CIs: a two-level percentile bootstrap.  Each resample draws the placements with
replacement (the cases whose scores and outcomes are correlated) and, independently, the run
seeds with replacement (one draw for all placements, as the seeds are paired: the same worlds),
recomputes every placement's mean outcome and then Spearman's ρ and Pearson's r.  So the CI
holds both the few placements and the run-to-run noise of their outcomes.  Resamples where a
side is constant (ρ undefined) are dropped; their count is reported.
"""

from __future__ import annotations

import math
from statistics import median

import numpy as np

from runtime.compare.stats import paired_ci, run_mean_error
from runtime.simscore.score import run_score

OUTCOMES = {
    "mean_waypoint_error_m": run_mean_error,
    "reached": lambda r: float(r["reached"]),
}


def _rank(x: np.ndarray) -> np.ndarray:
    from scipy.stats import rankdata

    return rankdata(x)


def _corr(x: np.ndarray, y: np.ndarray) -> tuple[float, float]:
    if len(x) < 3 or np.ptp(x) == 0 or np.ptp(y) == 0:
        return math.nan, math.nan
    rx, ry = _rank(x), _rank(y)
    if np.ptp(rx) == 0 or np.ptp(ry) == 0:
        return math.nan, math.nan
    return float(np.corrcoef(rx, ry)[0, 1]), float(np.corrcoef(x, y)[0, 1])


def outcome_matrix(rows_by_placement: dict, seeds: list[int], metric) -> np.ndarray:
    """(placements, seeds) of ``metric`` per run; NaN where a run is missing or has none."""
    labs = list(rows_by_placement)
    m = np.full((len(labs), len(seeds)), np.nan)
    for i, lab in enumerate(labs):
        by_seed = {r["seed"]: r for r in rows_by_placement[lab]}
        for j, s in enumerate(seeds):
            r = by_seed.get(s)
            v = None if r is None else metric(r)
            if v is not None:
                m[i, j] = float(v)
    return m


def correlation_with_ci(
    scores: dict,
    rows_by_placement: dict,
    seeds: list[int],
    n_boot: int = 2000,
    seed: int = 0,
    outcomes: dict | None = None,
) -> dict:
    """For each scorer (``scores[placement][scorer]``) and outcome (``outcomes``, name ->
    run row -> value or None; default :data:`OUTCOMES`): ρ and r across the placements with
    95 % bootstrap CIs (module doc)."""
    labs = [lab for lab in rows_by_placement if lab in scores]
    scorer_names = sorted({s for lab in labs for s in scores[lab]})
    rng = np.random.default_rng(seed)
    n_p, n_s = len(labs), len(seeds)
    pick_p = rng.integers(0, n_p, (n_boot, n_p)) if n_p else None
    pick_s = rng.integers(0, n_s, (n_boot, n_s)) if n_s else None
    out: dict = {}
    for k, metric in (OUTCOMES if outcomes is None else outcomes).items():
        mat = outcome_matrix({lab: rows_by_placement[lab] for lab in labs}, seeds, metric)
        with np.errstate(invalid="ignore"):
            y_all = np.nanmean(mat, axis=1) if n_s else np.full(n_p, np.nan)
        for s in scorer_names:
            x_all = np.array([_num(scores[lab].get(s)) for lab in labs], float)
            ok = np.isfinite(x_all) & np.isfinite(y_all)
            rho, r = _corr(x_all[ok], y_all[ok])
            boots_rho, boots_r, dropped = [], [], 0
            if ok.sum() >= 3 and n_s:
                for b in range(n_boot):
                    sub = mat[pick_p[b]][:, pick_s[b]]
                    with np.errstate(invalid="ignore"), _quiet():
                        yb = np.nanmean(sub, axis=1)
                    xb = x_all[pick_p[b]]
                    good = np.isfinite(xb) & np.isfinite(yb)
                    a, c = _corr(xb[good], yb[good])
                    if math.isnan(a):
                        dropped += 1
                        continue
                    boots_rho.append(a)
                    boots_r.append(c)
            out.setdefault(s, {})[k] = {
                "n": int(ok.sum()),
                "spearman": None if math.isnan(rho) else rho,
                "pearson": None if math.isnan(r) else r,
                "spearman_ci": _pct(boots_rho),
                "pearson_ci": _pct(boots_r),
                "boot": len(boots_rho),
                "boot_dropped": dropped,
            }
    return out


class _quiet:
    def __enter__(self):
        import warnings

        self._w = warnings.catch_warnings()
        self._w.__enter__()
        warnings.simplefilter("ignore", RuntimeWarning)

    def __exit__(self, *a):
        self._w.__exit__(*a)


def _num(v) -> float:
    return math.nan if v is None else float(v)


def _pct(v: list[float]) -> list[float] | None:
    if len(v) < 20:
        return None
    lo, hi = np.quantile(np.asarray(v), [0.025, 0.975])
    return [float(lo), float(hi)]


def held_out_test(cand_rows: list[dict], uniform_rows: list[dict]) -> dict:
    """Paired CIs of candidate − uniform: mean waypoint error (over the reached waypoints),
    penalized error (unreached waypoints at 4 m), waypoints reached, completed runs."""
    return {
        "mean_waypoint_error_m": paired_ci(cand_rows, uniform_rows, run_mean_error),
        "penalized_error_m": paired_ci(cand_rows, uniform_rows, run_score),
        "reached": paired_ci(cand_rows, uniform_rows, lambda r: float(r["reached"])),
        "completed": paired_ci(cand_rows, uniform_rows, lambda r: float(r["ok"])),
        "runs": [len(cand_rows), len(uniform_rows)],
    }


def speeds_by_group(costs: list[tuple]) -> dict:
    """``costs``: ``(task, cost)`` pairs (a task has engine, site, placement, filter, seed).
    -> :func:`speed` per site, over all sites, and over all sites per filter when there is
    more than one filter (the filters differ in cost: the thesis filter's mode search is
    shared by both engines, so it weighs more in the fast engine's run)."""
    sites: dict[str, dict] = {}
    every: dict[str, dict] = {}
    per_filter: dict[str, dict] = {}
    filters = {t.filter for t, _ in costs}
    for t, c in costs:
        cell = (t.placement, t.filter, t.seed)
        sites.setdefault(t.site, {})[(t.engine, cell)] = c
        every.setdefault("all sites", {})[(t.engine, (t.site, *cell))] = c
        if len(filters) > 1:
            per_filter.setdefault(f"all sites, {t.filter}", {})[(t.engine, (t.site, *cell))] = c
    # the sites first, then the totals (the report lists them in this order)
    return {g: speed(c) for g, c in (sites | every | per_filter).items()}


def speed(costs: dict) -> dict:
    """``costs[(engine, cell)] = {"wall_s", "cpu_s"[, "filter_s"]}`` -> per engine medians over
    the cells both engines ran, and the ratios robot-run / fast: of the medians (CPU and
    wall), of the totals, and the median over the cells of each cell's own CPU ratio
    (``ratio_paired_median_cpu``).

    When every fast cell has its filter seconds: their median (``fast.median_filter_s``) and
    ``ratio_cpu_ceiling``, robot-run's median CPU over it.  Both engines run the same filter,
    so no fast engine that keeps it can pass that ratio
    (:func:`runtime.simscore.agreement.speed_figures`, the bench's figure)."""
    cells = {c for e, c in costs if e == "robot-run"} & {c for e, c in costs if e == "fast"}
    out: dict = {"cells": len(cells)}
    if not cells:
        return out
    for e in ("robot-run", "fast"):
        out[e] = {
            "median_wall_s": median(costs[(e, c)]["wall_s"] for c in cells),
            "median_cpu_s": median(costs[(e, c)]["cpu_s"] for c in cells),
            # fsum: exact, so the total does not depend on the set's (hash-seeded) order
            "total_cpu_s": math.fsum(costs[(e, c)]["cpu_s"] for c in cells),
        }
    f, r = out["fast"], out["robot-run"]
    out["ratio_median_cpu"] = r["median_cpu_s"] / f["median_cpu_s"] if f["median_cpu_s"] else None
    out["ratio_median_wall"] = (
        r["median_wall_s"] / f["median_wall_s"] if f["median_wall_s"] else None
    )
    out["ratio_total_cpu"] = r["total_cpu_s"] / f["total_cpu_s"] if f["total_cpu_s"] else None
    # The ratio of the medians is the goal's measure; the median of each cell's own ratio is
    # beside it, because the medians of a mixed population (two filters, two sites) need not
    # come from comparable runs, while a cell's two runs drove the same placement and seed.
    paired = [  # a fast run of 0 CPU seconds (never seen) has no ratio and is left out
        costs[("robot-run", c)]["cpu_s"] / costs[("fast", c)]["cpu_s"]
        for c in cells
        if costs[("fast", c)]["cpu_s"] > 0
    ]
    out["ratio_paired_median_cpu"] = median(paired) if paired else None
    filt = [costs[("fast", c)].get("filter_s") for c in cells]
    if all(v is not None for v in filt):  # a mix would be a median of part of the runs
        f["median_filter_s"] = median(filt)
        out["ratio_cpu_ceiling"] = (
            r["median_cpu_s"] / f["median_filter_s"] if f["median_filter_s"] else None
        )
    return out


__all__ = ["correlation_with_ci", "held_out_test", "outcome_matrix", "speed", "speeds_by_group"]
