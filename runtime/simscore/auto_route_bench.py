"""Benchmark: can the robot drive the routes ``robot-place site --route auto`` builds?

    python -m runtime.simscore.auto_route_bench [--maps intel,depot] [--seeds 900-903] [--json]

For each bundled map it builds two auto routes, ours (:func:`placement.site_builder.auto_route`
with its wall cost and 0.15 m margin) and a baseline at the bare radius (``margin_m = 0,
wall_cost = 0``: least-length grid paths, pulled straight as far as the radius allows, which is
what the first version did), places markers on each with GH on ``ekf-measured-waypoints`` at
the two-site experiment's density (20 markers per 45 m of route, ECS's), and drives every seed
with the fast engine (robot-run's robot, the default filter). It prints, per map and route,
the runs completed, the waypoints reached, the bumps, and the least and median clearance of
the legs (exact distance to the wall cells' squares); then the completion rates of both over
all maps and their difference.  The default seeds were used to check the route builder, never
to set its figures (docstring of ``placement.site_builder``).
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys

import numpy as np

MARKERS_PER_M = 20 / 45.0  # the ECS site's k over its route (the experiment's rule)
VARIANTS = {"ours": {}, "bare-radius": {"margin_m": 0.0, "wall_cost": 0.0}}


def leg_clearances(site) -> list[float]:
    """Per leg, the least exact distance to a wall cell's square (sampled every 5 mm)."""
    from placement.site_builder import distance_to_walls

    out = []
    for a, b in zip(site.waypoints[:-1], site.waypoints[1:]):
        t = np.linspace(0.0, 1.0, max(2, int(math.hypot(*(b - a)) / 0.005) + 1))[:, None]
        p = a + (b - a) * t
        out.append(float(distance_to_walls(site.map, p[:, 0], p[:, 1], 2.0).min()))
    return out


def bench_map(name: str, seeds: list[int], say) -> dict:
    """Both variants' routes on bundled map ``name``, and their runs."""
    from placement.bundled_maps import bundled_map
    from placement.candidates import find_candidates
    from placement.occupancy import OccupancyMap
    from placement.optimized_placement import optimize_to_placement
    from placement.problem import make_problem
    from placement.site_builder import auto_route, build_site
    from runtime.simscore.runs import markers_tuple, run_batch

    occ = OccupancyMap.load(bundled_map(name))
    out = {}
    for variant, opts in VARIANTS.items():
        route = auto_route(occ, **opts)
        site = build_site(occ, route, f"{name} ({variant} auto route)", name)
        length = float(np.sum(np.hypot(*np.diff(site.waypoints, axis=0).T)))
        poses = find_candidates(site, 0.05)
        k = min(len(poses), max(1, round(MARKERS_PER_M * length)))
        pl, _ = optimize_to_placement(
            make_problem(site, poses), site, poses, "gh", k, 0, 1,
            "ekf-measured-waypoints", {}, 0.05, None, progress=False,
        )  # fmt: skip
        say(f"{name}, {variant}: {len(site.waypoints)} route points, {length:.1f} m, k = {k}")
        rows = run_batch(site, markers_tuple(pl.markers), seeds, "range-bearing", {})
        clear = leg_clearances(site)
        out[variant] = {
            "route_points": len(site.waypoints),
            "route_m": round(length, 2),
            "k": k,
            "runs": len(rows),
            "completed": sum(1 for r in rows if r["ok"]),
            "reached_share": statistics.fmean(r["reached"] / r["n_waypoints"] for r in rows),
            "bumps_median": statistics.median(r["bumps"] for r in rows),
            "leg_clearance_min_m": round(min(clear), 4),
            "leg_clearance_median_m": round(statistics.median(clear), 4),
        }
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        prog="python -m runtime.simscore.auto_route_bench",
        description="Drive the auto routes of the bundled maps, ours against bare-radius ones.",
        epilog="example: python -m runtime.simscore.auto_route_bench --maps depot --seeds 900-901",
    )
    p.add_argument("--maps", default=None, help="comma list (default: every bundled map)")
    p.add_argument("--seeds", default="900-903", help="fast-engine seeds (0,1,5 or 0-19)")
    p.add_argument("--json", action="store_true", help="print the figures as JSON")
    args = p.parse_args(argv)
    from placement.bundled_maps import NAMES
    from plumbing.errors import InputError
    from runtime.compare.seed_list import parse_seeds

    try:
        seeds = parse_seeds(args.seeds)
        maps = NAMES if args.maps is None else tuple(m for m in args.maps.split(",") if m)
        unknown = [m for m in maps if m not in NAMES]
        if unknown or not maps:
            raise InputError("<arg>", f"maps are {', '.join(NAMES)}; got {args.maps!r}", "--maps")
    except InputError as err:
        print(str(err), file=sys.stderr)
        return 2

    def say(msg: str) -> None:
        print(f"  {msg}", file=sys.stderr, flush=True)

    try:
        res = {"seeds": seeds, "maps": {m: bench_map(m, seeds, say) for m in maps}}
    except InputError as err:  # a map whose route cannot be built: one line
        print(str(err), file=sys.stderr)
        return 2
    tot = {v: sum(res["maps"][m][v]["completed"] for m in maps) for v in VARIANTS}
    runs = {v: sum(res["maps"][m][v]["runs"] for m in maps) for v in VARIANTS}
    res["completed"] = tot
    res["runs"] = runs
    res["completion_rate_difference"] = tot["ours"] / runs["ours"] - (
        tot["bare-radius"] / runs["bare-radius"]
    )
    if args.json:
        print(json.dumps(res, indent=1))
        return 0
    print(f"auto routes driven by the fast engine, seeds {args.seeds}")
    print(
        f"  {'map':<10} {'route':<12} {'points':>6} {'m':>6} {'k':>3} {'completed':>9} "
        f"{'reached':>7} {'bumps':>5} {'leg clearance min / median (m)':>31}"
    )
    for m in maps:
        for v, x in res["maps"][m].items():
            print(
                f"  {m:<10} {v:<12} {x['route_points']:>6} {x['route_m']:>6.1f} {x['k']:>3} "
                f"{x['completed']:>4}/{x['runs']:<4} {100 * x['reached_share']:>6.0f}% "
                f"{x['bumps_median']:>5g} {x['leg_clearance_min_m']:>15.3f} / "
                f"{x['leg_clearance_median_m']:.3f}"
            )
    print(
        f"completed: ours {tot['ours']}/{runs['ours']}, bare radius "
        f"{tot['bare-radius']}/{runs['bare-radius']} (difference in rate "
        f"{res['completion_rate_difference']:+.2f})"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
