"""The two engines side by side: ``robot-run``'s full simulator and the fast engine, same seeds.

Both engines run the same runtime code (:mod:`runtime.simscore.closed_loop`); they differ in
the sensor path (rendered frames + the detector against the fitted detection model), the serial
framing and the physics step.  A seed draws the same world errors in both (wheel radii, wheel
base, the start pose, the gyro's scale and bias), so their runs are paired.

:func:`run_engine` gives run rows of one shape for either engine; :func:`summarize` the
figures per engine (waypoints reached, runs completed, mean waypoint error, wall time per
run); :func:`compare` the differences with their standard error.  Used by
``python -m runtime.simscore.bench --engines`` and ``tests/runtime/test_engines_agree.py``.
"""

from __future__ import annotations

import asyncio
import math
import statistics
import time

ENGINES = ("robot-run", "fast")


def _robot_run_row(
    pl, seed: int, filter_config: str, route_limit, max_sim_s: float, poses: bool = False
) -> dict:
    from runtime.pipeline.session import RunOptions, run_session
    from runtime.robot_config import default_robot_config

    opts = RunOptions(
        placement=pl,
        robot=default_robot_config(),
        filter_config=filter_config,
        filter_name=filter_config,
        seed=int(seed),
        rerun="off",
        handle_signals=False,
        max_sim_s=max_sim_s,
        route_limit=route_limit,
        record_frames=False,
    )
    t0, c0, k0 = time.perf_counter(), time.process_time(), _children_cpu()
    rep = asyncio.run(run_session(opts))
    wall = time.perf_counter() - t0
    # the process's CPU (the event loop, the renderer and the detector threads) and its
    # children's (the recorder's process, joined when the run ends)
    cpu = time.process_time() - c0 + _children_cpu() - k0
    o = rep.outcome
    wps = [{"waypoint": w.index, "error_m": w.error_m, "legs": w.legs} for w in o.waypoints]
    if poses:  # as the fast engine's rows (SimRunResult.to_dict(poses=True))
        for row, w in zip(wps, o.waypoints, strict=True):
            row["estimate"] = list(w.estimate) if w.estimate is not None else None
            row["truth"] = list(w.truth) if w.truth is not None else None
    n = len(pl.site.waypoints) if route_limit is None else min(len(pl.site.waypoints), route_limit)
    return {
        "seed": int(seed),
        "ok": bool(o.ok),
        "reason": o.reason,
        "failed_at": o.failed_at,
        "reached": sum(1 for w in wps if w["error_m"] is not None),
        "n_waypoints": n,
        "waypoints": wps,
        "sim_s": round(rep.sim_s, 3),
        "wall_s": round(wall, 3),
        "cpu_s": round(cpu, 3),
    }


def _children_cpu() -> float:
    """User + system CPU seconds of this process's ended and waited-for children."""
    import resource

    ru = resource.getrusage(resource.RUSAGE_CHILDREN)
    return ru.ru_utime + ru.ru_stime


def run_engine(
    engine: str,
    pl,
    seeds: list[int],
    filter_config: str = "range-bearing",
    route_limit: int | None = None,
    max_sim_s: float = 3600.0,
    poses: bool = False,
) -> list[dict]:
    """Run rows (``seed``, ``ok``, ``reached``, ``waypoints``, ``sim_s``, ``wall_s``) of one
    engine on placement ``pl``, one per seed, in this process (``poses``: each waypoint's row
    also has the estimate and the truth when it was accepted)."""
    if engine == "robot-run":
        return [_robot_run_row(pl, s, filter_config, route_limit, max_sim_s, poses) for s in seeds]
    if engine != "fast":
        raise ValueError(f"engine must be one of {ENGINES}, not {engine!r}")
    from runtime.simscore.runs import markers_tuple, run_batch

    opts: dict = {"max_sim_s": float(max_sim_s)}
    if route_limit is not None:
        opts["route_limit"] = int(route_limit)
    # the first run builds the filter and compiles kernels: a warm-up that is not timed
    run_batch(pl.site, markers_tuple(pl.markers), [seeds[0]], filter_config, {**opts})
    rows = []
    for s in seeds:  # one at a time, for each run's CPU time
        c0 = time.process_time()
        (row,) = run_batch(pl.site, markers_tuple(pl.markers), [s], filter_config, opts, poses)
        row["cpu_s"] = round(time.process_time() - c0, 3)
        rows.append(row)
    return rows


def _run_error(row: dict) -> float | None:
    """Mean true distance to the waypoints the run reached (the start excluded)."""
    wps = row["waypoints"]
    errs = [w["error_m"] for w in wps if w["waypoint"] > 0 and w["error_m"] is not None]
    return statistics.fmean(errs) if errs else None


def summarize(rows: list[dict]) -> dict:
    errs = [
        w["error_m"]
        for r in rows
        for w in r["waypoints"]
        if w["waypoint"] > 0 and w["error_m"] is not None
    ]
    walls = [r["wall_s"] for r in rows]
    cpus = [r["cpu_s"] for r in rows if "cpu_s" in r]
    return {
        "runs": len(rows),
        "completed": sum(1 for r in rows if r["ok"]),
        "reached_mean": statistics.fmean(r["reached"] for r in rows) if rows else math.nan,
        "mean_waypoint_error_m": statistics.fmean(errs) if errs else math.nan,
        "wall_s_median": statistics.median(walls) if walls else math.nan,
        "cpu_s_median": statistics.median(cpus) if cpus else math.nan,
        "sim_s_median": statistics.median(r["sim_s"] for r in rows) if rows else math.nan,
    }


def _diff(a: list[float], b: list[float]) -> tuple[float, float]:
    """Difference of the means and its (Welch) standard error."""
    d = statistics.fmean(a) - statistics.fmean(b)
    va = statistics.variance(a) / len(a) if len(a) > 1 else 0.0
    vb = statistics.variance(b) / len(b) if len(b) > 1 else 0.0
    return d, math.sqrt(va + vb)


def compare(fast: list[dict], robot: list[dict]) -> dict:
    """fast − robot-run: waypoints reached and the per-run mean waypoint error (means over
    the runs, each with its standard error), and the wall-time ratio of the medians."""
    d_reached, se_reached = _diff([r["reached"] for r in fast], [r["reached"] for r in robot])
    ef = [e for e in map(_run_error, fast) if e is not None]
    er = [e for e in map(_run_error, robot) if e is not None]
    d_err, se_err = _diff(ef, er) if ef and er else (math.nan, math.nan)
    sf, sr = summarize(fast), summarize(robot)
    return {
        "reached_diff": d_reached,
        "reached_diff_se": se_reached,
        "error_diff_m": d_err,
        "error_diff_se_m": se_err,
        "completed": (sf["completed"], sr["completed"]),
        "speed_ratio": sr["wall_s_median"] / sf["wall_s_median"]
        if sf["wall_s_median"] > 0
        else math.nan,
    }


def speed_figures(robot: list[dict], fast: list[dict]) -> dict:
    """The engines' cost per run: medians of wall and CPU seconds, the ratios robot-run /
    fast, and what the filter takes of a fast run.

    Both engines run the same filter code (:class:`closed_loop._TimedFilter` times it in the
    fast engine as ``filter_s``), so ``robot-run CPU / fast filter_s`` is the highest ratio a
    fast engine that keeps this filter could reach if everything else in it cost nothing:
    ``ratio_cpu_ceiling``.  The filter runs in the run's own thread, so its wall seconds are
    its CPU seconds.  A run row without ``filter_s`` (robot-run's) counts only in the medians
    of its engine.
    """
    med = {
        name: {
            "wall_s": statistics.median(r["wall_s"] for r in rows) if rows else math.nan,
            "cpu_s": statistics.median(r["cpu_s"] for r in rows) if rows else math.nan,
        }
        for name, rows in (("robot-run", robot), ("fast", fast))
    }
    filt = [r["filter_s"] for r in fast if r.get("filter_s") is not None]
    share = [r["filter_s"] / r["cpu_s"] for r in fast if r.get("filter_s") and r["cpu_s"] > 0]
    f_med = statistics.median(filt) if filt else math.nan

    def ratio(a: float, b: float) -> float:
        return a / b if b > 0 else math.nan  # NaN stays NaN: no figure, not a fake one

    return {
        "robot-run": med["robot-run"],
        "fast": {**med["fast"], "filter_s": f_med},
        "ratio_wall": ratio(med["robot-run"]["wall_s"], med["fast"]["wall_s"]),
        "ratio_cpu": ratio(med["robot-run"]["cpu_s"], med["fast"]["cpu_s"]),
        "fast_filter_share": statistics.median(share) if share else math.nan,
        "ratio_cpu_ceiling": ratio(med["robot-run"]["cpu_s"], f_med),
    }


__all__ = ["ENGINES", "compare", "run_engine", "speed_figures", "summarize"]
