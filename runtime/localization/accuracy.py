"""Accuracy benchmark: does each filter beat dead reckoning, and does the route get done?

    python -m runtime.localization.accuracy --closed-loop range-bearing --json   # the goals
    python -m runtime.localization.accuracy --engine fast --json     # reference rows, quick

For every placement (default: the bundled ``cd.yaml`` and ``uniform.yaml`` on the ECS site) and
every seed it runs the thesis's waypoint procedure closed loop, once per *closed-loop* filter
(default: the default filter, the ``oracle`` ceiling, the ``dead-reckoning`` floor and
``thesis``), with the full simulator (``robot-run``: rendered cameras through the real detector,
the serial protocols over ptys) or the fast engine.  Then, on the default filter's own
recordings, it replays every *replay* filter (default: the default filter, ``thesis``,
``bearing``, ``dead-reckoning``, ``oracle``) so they are compared on the same data.

Reported per placement and filter (robot-run engine):

* closed loop: runs, runs completed (every waypoint reached), waypoints reached (mean, the start
  counted as in Tables E.1–E.6), the true distance to each waypoint when it was declared reached
  (mean), with 95 % bootstrap confidence intervals over the runs;
* on the same recordings (replay): ATE RMSE (no alignment, as ``evo_ape``), mean waypoint
  estimate error, and in how many runs the filter's ATE is below dead reckoning's.

The goals it checks are the localization issue's: the default filter's ATE below dead
reckoning's in ≥ 9 of 10 runs per placement, its mean ATE ≤ 0.20 m, ≥ 9 of 10 runs completing,
and ``thesis``'s mean ATE ≤ 1.1 × dead reckoning's.  Seeds 1000–1009 are used nowhere else in
the repository; parameters were chosen on seeds 100–299.  Finished runs are kept in the output
folder, so an interrupted benchmark resumes.
"""

from __future__ import annotations

import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from plumbing.cli_parser import OneLineParser
from plumbing.errors import InputError

from .config import DEFAULT_FILTER

CLOSED_LOOP = (DEFAULT_FILTER, "oracle", "dead-reckoning", "thesis")
REPLAYED = (DEFAULT_FILTER, "thesis", "bearing", "dead-reckoning", "oracle")
MAX_SEEDS = 1000


def bootstrap_ci(values, n_boot: int = 2000, seed: int = 0) -> list[float] | None:
    """95 % percentile bootstrap interval of the mean (None for fewer than two values)."""
    v = np.asarray([x for x in values if x is not None and math.isfinite(x)], dtype=float)
    if len(v) < 2:
        return None
    rng = np.random.default_rng(seed)
    means = v[rng.integers(0, len(v), (n_boot, len(v)))].mean(axis=1)
    return [round(float(np.quantile(means, 0.025)), 4), round(float(np.quantile(means, 0.975)), 4)]


def _mean(values) -> float | None:
    v = [x for x in values if x is not None and math.isfinite(x)]
    return round(float(np.mean(v)), 4) if v else None


def closed_loop_rows(rows: list[dict]) -> dict:
    """Aggregate run rows (the shape of :mod:`runtime.compare.outcomes`)."""
    reached = [r["reached"] for r in rows]
    errs = []
    for r in rows:
        e = [w["error_m"] for w in r["waypoints"] if w["waypoint"] > 0 and w["error_m"] is not None]
        errs.append(float(np.mean(e)) if e else None)
    return {
        "runs": len(rows),
        "completed": sum(1 for r in rows if r["ok"]),
        "n_waypoints": rows[0]["n_waypoints"] if rows else 0,
        "reached_mean": _mean(reached),
        "reached_ci95": bootstrap_ci(reached),
        "true_distance_at_waypoints_m": _mean(errs),
        "true_distance_ci95": bootstrap_ci(errs),
        "failures": sorted({r["reason"] for r in rows if not r["ok"]}),
    }


def replay_rows(recordings: list[str], filters, progress) -> dict[str, list[dict]]:
    """Replay every filter over every recording: {filter: [{ate, mean_wp_error, ...}, ...]}."""
    from runtime.replay.engine import replay_filter
    from runtime.replay.inputs import load_inputs
    from runtime.replay.report import filter_report

    out: dict[str, list[dict]] = {f: [] for f in filters}
    for k, path in enumerate(recordings):
        inputs = load_inputs(path, include_images=False)
        for f in filters:
            run = replay_filter(inputs, f, name=f)
            rep = filter_report(inputs, run)
            out[f].append(
                {
                    "recording": Path(path).name,
                    "ate_rmse_m": rep["ate_rmse_m"],
                    "mean_waypoint_error_m": rep["mean_estimate_error_m"],
                    "final_error_m": rep["final_estimate_error_m"],
                }
            )
        progress(f"replayed {k + 1}/{len(recordings)} recordings")
    return out


def summarize_replays(rows: dict[str, list[dict]], floor: str = "dead-reckoning") -> dict:
    base = [r["ate_rmse_m"] for r in rows.get(floor, [])]
    out = {}
    for f, rs in rows.items():
        ate = [r["ate_rmse_m"] for r in rs]
        below = sum(
            1
            for a, b in zip(ate, base)
            if a is not None and b is not None and a < b
        )
        out[f] = {
            "runs": len(rs),
            "ate_mean_m": _mean(ate),
            "ate_ci95": bootstrap_ci(ate),
            "ate_median_m": round(float(np.median([a for a in ate if a is not None])), 4)
            if any(a is not None for a in ate)
            else None,
            "mean_waypoint_error_m": _mean([r["mean_waypoint_error_m"] for r in rs]),
            "ate_below_dead_reckoning": below,
            "ate_ratio_to_dead_reckoning": round(_mean(ate) / _mean(base), 3)
            if _mean(ate) and _mean(base)
            else None,
        }
    return out


def goals(per_placement: dict) -> dict:
    out = {}
    for lab, res in per_placement.items():
        rp, cl = res["replay"], res["closed_loop"]
        d, dr, th = rp.get(DEFAULT_FILTER), rp.get("dead-reckoning"), rp.get("thesis")
        c = cl.get(DEFAULT_FILTER)
        n = d["runs"] if d else 0
        g = {}
        if d and dr:
            g["default_ate_below_dr_in_9_of_10"] = d["ate_below_dead_reckoning"] >= 0.9 * n
            g["default_mean_ate_le_0.20"] = (d["ate_mean_m"] or 1e9) <= 0.20
        if c:
            g["default_9_of_10_complete"] = c["completed"] >= 0.9 * c["runs"]
        if th and dr and th["ate_mean_m"] is not None and dr["ate_mean_m"]:
            g["thesis_ate_le_1.1x_dr"] = th["ate_mean_m"] <= 1.1 * dr["ate_mean_m"]
        out[lab] = g
    return out


def run(
    placements,
    seeds: list[int],
    out_dir: Path,
    engine: str = "robot-run",
    closed_loop=CLOSED_LOOP,
    replayed=REPLAYED,
    jobs: int = 2,
    waypoints: int | None = None,
    progress=lambda s: None,
) -> dict:
    from placement.placement_file import load_placement
    from runtime.compare.outcomes import from_recording

    t0 = time.perf_counter()
    loaded = [(Path(str(spec)).stem, load_placement(spec)) for spec in placements]
    recs: dict = {}
    if engine == "robot-run":
        recs = _robot_runs(loaded, closed_loop, seeds, out_dir, jobs, waypoints, progress)
    per: dict = {}
    for lab, pl in loaded:
        res: dict = {"closed_loop": {}, "replay": {}}
        for f in closed_loop:
            if engine == "fast":
                rows = _fast_rows(pl, f, seeds, waypoints)
            else:
                rows = [from_recording(p)[0] for p in recs[(lab, f)]]
            res["closed_loop"][f] = closed_loop_rows(rows)
            progress(f"{lab} {f}: {res['closed_loop'][f]['completed']}/{len(rows)} completed")
        if recs.get((lab, DEFAULT_FILTER)):
            rr = replay_rows(recs[(lab, DEFAULT_FILTER)], replayed, progress)
            res["replay"] = summarize_replays(rr)
            res["replay_runs"] = rr
        per[lab] = res
    return {
        "engine": engine,
        "seeds": seeds,
        "default_filter": DEFAULT_FILTER,
        "placements": per,
        "goals": goals(per),
        "wall_s": round(time.perf_counter() - t0, 1),
    }


def _robot_runs(loaded, filters, seeds, out_dir: Path, jobs: int, waypoints, progress) -> dict:
    """Every (placement, filter, seed) as a ``robot-run`` subprocess, ``jobs`` at a time;
    finished runs are kept (a ``.NAME.done`` mark), so a rerun resumes."""
    import concurrent.futures as cf

    out_dir.mkdir(parents=True, exist_ok=True)
    tasks = [(lab, pl, f, s) for lab, pl in loaded for f in filters for s in seeds]

    def one(t):
        lab, pl, f, s = t
        name = f"{lab}-{Path(f).stem}-s{s}" + (f"-w{waypoints}" if waypoints else "")
        mark = out_dir / f".{name}.done"
        bag = out_dir / name  # the run's rosbag2 folder
        if not (mark.is_file() and bag.exists()):
            extra = ["--filter", f] + (["--waypoints", str(waypoints)] if waypoints else [])
            bag = Path(_robot_run(str(pl.path), s, str(out_dir), name, extra))
            mark.write_text("ok\n")
        return (lab, f), str(bag)

    out: dict = {}
    with cf.ThreadPoolExecutor(max_workers=jobs) as ex:
        futs = {ex.submit(one, t): t for t in tasks}
        for k, fut in enumerate(cf.as_completed(futs)):
            key, path = fut.result()
            out.setdefault(key, []).append((futs[fut][3], path))
            progress(f"robot-run {k + 1}/{len(tasks)} done ({key[0]} {key[1]})")
    return {key: [p for _, p in sorted(v)] for key, v in out.items()}


def _robot_run(placement: str, seed: int, out_dir: str, name: str, extra: list[str]) -> str:
    """One ``robot-run`` in a subprocess (not niced: the benchmark's own runs come first)."""
    import os
    import subprocess

    cmd = [
        sys.executable, "-c",
        "import sys; from runtime.cli.run import main; sys.exit(main(sys.argv[1:]))",
        "--placement", placement, "--seed", str(seed), "--out", out_dir, "--name", name,
        "--rerun", "off", "--no-frames", "--quiet", *extra,
    ]  # fmt: skip
    from runtime.recording.rosbag2 import bag_paths

    p = subprocess.run(cmd, capture_output=True, text=True, env={**os.environ}, check=False)
    bag, mcap = bag_paths(out_dir, name)
    # 0: the route was done, 1: the run failed (a thesis outcome); anything else (a signal, a
    # bad argument) is not a finished run, whatever part of a recording it left
    if p.returncode not in (0, 1) or not mcap.is_file():
        err = (p.stderr or "").strip().splitlines()
        raise RuntimeError(f"robot-run {name} failed: {err[-1] if err else p.returncode}")
    return str(bag)


def _fast_rows(pl, filt: str, seeds, waypoints) -> list[dict]:
    from runtime.localization import make_filter
    from runtime.robot_config import default_robot_config
    from runtime.simscore.closed_loop import simulate_run
    from runtime.simscore.sensor import FastSensor

    site = pl.site
    rig = default_robot_config().rig()
    sensor = FastSensor(site, pl.markers, rig)
    rows = []
    for s in seeds:
        holder: dict = {}
        f = make_filter(
            filt, site, pl.markers, seed=s, truth=lambda h=holder: h["world"].truth_pose()
        )
        f.reset(site.start)
        r = simulate_run(site, f, sensor, rig, s, route_limit=waypoints, world_hook=holder)
        rows.append(r.to_dict())
    return rows


def _parse_seeds(text: str) -> list[int]:
    out: list[int] = []
    for part in text.split(","):
        a, _, b = part.partition("-")
        try:
            lo, hi = int(a), int(b or a)
        except ValueError:
            raise InputError("<arg>", f"not a seed or range: {part!r}", "--seeds") from None
        if lo < 0 or hi < lo or hi - lo >= MAX_SEEDS:
            raise InputError("<arg>", f"bad seed range {part!r}", "--seeds")
        out.extend(range(lo, hi + 1))
    if not out or len(out) > MAX_SEEDS:
        raise InputError("<arg>", f"1..{MAX_SEEDS} seeds", "--seeds")
    return out


def format_text(res: dict) -> str:
    lines = [f"accuracy benchmark ({res['engine']}), seeds {res['seeds'][0]}..{res['seeds'][-1]}"]
    for lab, r in res["placements"].items():
        lines.append(f"\n{lab}: closed loop")
        head = f"  {'filter':<16}{'completed':>10}{'reached':>9}{'  CI95':<16}{'true d m':>9}"
        lines.append(head)
        for f, c in r["closed_loop"].items():
            ci = c["reached_ci95"]
            lines.append(
                f"  {f:<16}{c['completed']:>5}/{c['runs']:<4}{c['reached_mean'] or 0:>9.1f}"
                f"  {str(ci):<14}{c['true_distance_at_waypoints_m'] or float('nan'):>9.3f}"
            )
        if r["replay"]:
            lines.append(f"{lab}: on the {res['default_filter']} recordings (replay)")
            lines.append(
                f"  {'filter':<16}{'ATE m':>8}{'  CI95':<18}{'wp err m':>9}{'< DR':>6}{'÷ DR':>7}"
            )
            for f, s in r["replay"].items():
                lines.append(
                    f"  {f:<16}{s['ate_mean_m'] or float('nan'):>8.3f}  {str(s['ate_ci95']):<16}"
                    f"{s['mean_waypoint_error_m'] or float('nan'):>9.3f}"
                    f"{s['ate_below_dead_reckoning']:>4}/{s['runs']:<2}"
                    f"{s['ate_ratio_to_dead_reckoning'] or float('nan'):>6.2f}"
                )
    lines.append("\ngoals:")
    for lab, g in res["goals"].items():
        for k, v in g.items():
            lines.append(f"  {lab:<10} {k:<36} {'met' if v else 'NOT MET'}")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    p = OneLineParser(
        prog="python -m runtime.localization.accuracy",
        description="Closed-loop runs and same-recording replays: every filter against dead "
        "reckoning and the oracle.",
        epilog="example: python -m runtime.localization.accuracy --seeds 1000-1009 --json",
    )
    p.add_argument("--placements", nargs="+", default=["cd.yaml", "uniform.yaml"])
    p.add_argument("--seeds", default="1000-1009", help="seeds or ranges, e.g. 1000-1009,2000")
    p.add_argument("--engine", choices=("robot-run", "fast"), default="robot-run")
    p.add_argument("--closed-loop", nargs="+", default=list(CLOSED_LOOP), metavar="FILTER")
    p.add_argument("--replay", nargs="+", default=list(REPLAYED), metavar="FILTER")
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--waypoints", type=int, default=None, help="only the first N waypoints")
    p.add_argument("-o", "--out", type=Path, default=Path("recordings/accuracy"))
    p.add_argument("--json", action="store_true")
    p.add_argument("-q", "--quiet", action="store_true")
    args = p.parse_args(argv)
    say = (lambda s: None) if args.quiet else (lambda s: print(s, file=sys.stderr, flush=True))
    try:
        seeds = _parse_seeds(args.seeds)
        if not 1 <= args.jobs <= 16:
            raise InputError("<arg>", "must be 1..16", "--jobs")
        if args.waypoints is not None and not 2 <= args.waypoints <= 1000:
            raise InputError("<arg>", "must be 2..1000", "--waypoints")
        from .config import load_filter_config

        for f in {*args.closed_loop, *args.replay}:
            load_filter_config(f)
        res = run(
            args.placements, seeds, args.out, args.engine, tuple(args.closed_loop),
            tuple(args.replay), args.jobs, args.waypoints, say,
        )  # fmt: skip
    except InputError as err:
        print(str(err).splitlines()[0], file=sys.stderr)
        return 2
    if args.json:
        res = {k: v for k, v in res.items()}
        print(json.dumps(res, indent=1))
    else:
        print(format_text(res))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
