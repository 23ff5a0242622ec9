"""``robot-place site``: a site YAML from a ROS map and a route (CSV of x,y, or ``auto``)."""

from __future__ import annotations

from pathlib import Path

from placement.commands._common import add_subparser

EPILOG = """The map is a ROS map_server YAML (+ PGM/PNG image); the route a CSV with one waypoint
x,y (map metres) per row, an optional header row x,y, '#' comments.  Every waypoint must be on
the map, in free space and the robot's radius from walls; every leg reachable and drivable in a
straight line (add waypoints at bends), at most 5 m long (--split-legs cuts longer ones).
'--route auto' builds a corridor route over the map's main free space.  Writes the site YAML
and a copy of the map beside it (<stem>_map.yaml/.pgm), all or nothing.

examples:
  robot-place site placement/data/maps/intel.yaml --route route.csv -o intel.yaml
  robot-place site placement/data/maps/aces.yaml --route auto --waypoints 12 -o aces.yaml
  robot-place optimize intel.yaml -a gh -k 20 --sample 0.05 --scorer ekf -o intel-gh.yaml
  robot-run --placement intel-gh.yaml --waypoints 3 --rerun off
"""


def register(subparsers) -> None:
    p = add_subparser(subparsers, "site", "make a site YAML from a ROS map and a route", EPILOG)
    p.add_argument("map", type=Path, help="ROS map_server YAML")
    p.add_argument("--route", required=True, help="route CSV (x,y rows), or 'auto'")
    p.add_argument("-o", "--output", type=Path, required=True, help="site YAML to write")
    p.add_argument("--name", default=None, help="site name (default: the output's stem)")
    p.add_argument(
        "--waypoints", type=int, default=15, help="with --route auto: corridor points (default 15)"
    )
    p.add_argument(
        "--robot-radius", type=float, default=None, help="clearance in m (default 0.17, a Create)"
    )
    p.add_argument("--split-legs", action="store_true", help="cut legs over 4 m into equal ones")
    p.add_argument("--json", action="store_true", help="print a JSON summary")
    p.set_defaults(func=run)


def _refuse_overwriting_inputs(output: Path, inputs: list[Path], map_yaml: Path) -> None:
    """The site YAML and its map copy must not replace the map or the route they are made from
    (``-o map.yaml`` would turn the user's map into a site file)."""
    from plumbing.errors import InputError
    from plumbing.yaml_input import read_yaml

    image = read_yaml(map_yaml, "map").get("image")
    if isinstance(image, str):
        inputs = [*inputs, map_yaml.parent / image]
    out = output.parent / output.stem
    targets = [output, out.with_name(out.name + "_map.yaml"), out.with_name(out.name + "_map.pgm")]
    seen = {p.resolve() for p in inputs if p.exists()}
    for t in targets:
        if t.exists() and t.resolve() in seen:
            raise InputError(output, f"would overwrite the input file {t}", "-o")


def run(args) -> int:
    import math

    from placement.commands._common import check_output_dir, print_json, save_site_atomic
    from placement.occupancy import OccupancyMap
    from placement.site_builder import (
        ROBOT_RADIUS_M,
        auto_route,
        build_site,
        read_route_csv,
    )
    from plumbing.errors import InputError

    radius = ROBOT_RADIUS_M if args.robot_radius is None else args.robot_radius
    if not (math.isfinite(radius) and 0.0 < radius <= 5.0):
        raise InputError("<arg>", f"must be in (0, 5] m, got {radius!r}", "--robot-radius")
    if not 2 <= args.waypoints <= 1000:
        raise InputError("<arg>", f"must be in 2..1000, got {args.waypoints}", "--waypoints")
    name = args.name if args.name is not None else args.output.stem
    if not name or len(name) > 200:
        raise InputError("<arg>", "must be 1..200 characters", "--name")
    check_output_dir(args.output)  # before the work: a bad -o never costs a route search
    occ = OccupancyMap.load(args.map)
    inputs = [args.map, Path(occ.source)]
    if args.route != "auto":
        inputs.append(Path(args.route))
    _refuse_overwriting_inputs(args.output, inputs, args.map)
    if args.route == "auto":
        route = auto_route(occ, args.waypoints, radius)
        source = f"{args.map} (auto route)"
    else:
        route = read_route_csv(args.route)
        source = args.route
    site = build_site(occ, route, source, name, radius, split_legs=args.split_legs)
    site = save_site_atomic(site, args.output)
    lengths = [math.dist(a, b) for a, b in zip(site.waypoints[:-1], site.waypoints[1:])]
    info = {
        "site": str(args.output),
        "map": str(args.map),
        "waypoints": len(site.waypoints),
        "route_m": round(sum(lengths), 3),
        "longest_leg_m": round(max(lengths), 3),
        "cells": list(site.map.shape),
        "resolution": site.map.resolution,
    }
    if args.json:
        print_json(info)
    else:
        print(
            f"wrote {args.output}: {info['waypoints']} route points, {info['route_m']:.1f} m "
            f"of route (longest leg {info['longest_leg_m']:.2f} m) on {args.map}"
        )
    return 0
