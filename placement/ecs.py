"""The ECS site: an approximation of the thesis's experiment floor (§5.1, fig. 5.1, App. E).

The thesis gives only a photo-sized floor plan and a few numbers, so this is a reconstruction
that keeps every number it does give:

* three connected hallway segments (a U: east, north, west), 45.0 m of route;
* hallways 1.6 m wide, with three stretches of 1.8 m and 1.4 m (the "± 0.2 m" areas);
* door recesses (0.9 m wide, 0.25 m deep) on both walls, and a few deeper nooks (an alcove, a
  lounge, a lobby at the first corner);
* 14 waypoints on the hallway centre line, 2.3 – 4.0 m apart, with the corners at waypoints 5
  and 9 (§5.4.1 mentions the robot's trouble "around corners (waypoints 5 and 9)");
* 0.05 m cells (the thesis's ECS scores, 5456 for CD and 71676 for UP, only make sense as cell
  counts at about this resolution), everything that is not hallway is wall.

Regenerate the bundled files deterministically with ``python -m placement.ecs`` (writes
``placement/data/sites/ecs/site.yaml`` + ``site_map.yaml`` + ``site_map.pgm``).
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

from placement.occupancy import OccupancyMap
from placement.placement_file import BUNDLED_DIR as BUNDLED_PLACEMENTS_DIR
from placement.placement_file import BUNDLED_SITES_DIR
from placement.site import MarkerModel, Site
from plumbing.cli_parser import OneLineParser
from plumbing.errors import InputError

RESOLUTION = 0.05
WIDTH_M, HEIGHT_M = 23.0, 18.5
HALL = 1.6  # nominal hallway width

# The route: start, then the gaps (m) of each segment.  Corners are waypoints 5 and 9.
START = (6.0, 2.5)
SEGMENTS = (  # (direction unit vector, gaps along it)
    ((1.0, 0.0), (3.8, 3.4, 3.0, 3.8)),  # east, 14.0 m
    ((0.0, 1.0), (2.3, 3.9, 3.2, 3.6)),  # north, 13.0 m
    ((-1.0, 0.0), (4.0, 3.5, 3.3, 3.6, 3.6)),  # west, 18.0 m
)

BUNDLED_DIR = BUNDLED_SITES_DIR / "ecs"
PLACEMENTS_DIR = BUNDLED_PLACEMENTS_DIR

# Bundled placements (§5.4): 5 % candidate sampling as in the thesis.  The thesis does not say
# how many markers it put on the ECS floor; K = 20 is its simulation study's mean (19.2, Table
# 4.1) rounded, about 1.4 markers per waypoint.  cd.yaml is the best of CD_RUNS seeded runs
# ("the highest scoring placement ... came from a coordinate descent placement").
K = 20
SAMPLE = 0.05
CD_RUNS = 10


def route() -> np.ndarray:
    """The 14 waypoints (m), in order."""
    pts = [START]
    x, y = START
    for (dx, dy), gaps in SEGMENTS:
        for g in gaps:
            x, y = x + dx * g, y + dy * g
            pts.append((round(x, 6), round(y, 6)))
    return np.asarray(pts, dtype=float)


def free_rectangles() -> list[tuple[float, float, float, float, str]]:
    """Free space as axis-aligned rectangles ``(x0, y0, x1, y1, what)`` in metres."""
    wp = route()
    y1 = wp[0, 1]  # south hallway centre line
    xc = wp[4, 0]  # east hallway centre line
    y3 = wp[8, 1]  # north hallway centre line
    h = HALL / 2
    rects = [
        # The three hallways (each runs past its corner to close it).
        (4.5, y1 - h, xc + h, y1 + h, "south hallway"),
        (xc - h, y1 - h, xc + h, y3 + h, "east hallway"),
        (0.8, y3 - h, xc + h, y3 + h, "north hallway"),
        # The "+-0.2 m" stretches.
        (11.5, y1 - h - 0.2, 14.5, y1 + h, "south hallway 1.8 m stretch"),
        (xc - h - 0.1, 8.0, xc + h + 0.1, 11.0, "east hallway 1.8 m stretch"),
        # Nooks and a lobby.
        (7.4, y1 - h - 1.0, 9.6, y1 - h, "alcove (south wall)"),
        (xc + h, y1 - h - 0.6, xc + h + 1.2, y1 + h + 0.9, "lobby at the first corner"),
        (9.0, y3 + h, 12.0, y3 + h + 1.1, "lounge (north wall)"),
        (xc - h - 1.1, 13.0, xc - h, 14.2, "nook (east hallway, inner wall)"),
    ]
    # Door recesses: (x or y along the hallway, side) -> 0.9 m wide, 0.25 m deep.
    d, depth = 0.45, 0.25
    for x in (5.4, 11.0, 15.6, 17.8):
        rects.append((x - d, y1 + h, x + d, y1 + h + depth, "door (south hallway, north wall)"))
    for x in (16.8, 19.0):
        rects.append((x - d, y1 - h - depth, x + d, y1 - h, "door (south hallway, south wall)"))
    for y in (5.2, 7.0, 12.0, 14.6):
        rects.append((xc + h, y - d, xc + h + depth, y + d, "door (east hallway, outer wall)"))
    for y in (4.2, 9.8):
        rects.append((xc - h - depth, y - d, xc - h, y + d, "door (east hallway, inner wall)"))
    for x in (2.4, 6.8, 14.2, 17.5):
        rects.append((x - d, y3 + h, x + d, y3 + h + depth, "door (north hallway, north wall)"))
    for x in (4.0, 8.2, 13.4):
        rects.append((x - d, y3 - h - depth, x + d, y3 - h, "door (north hallway, south wall)"))
    return rects


NARROW = (14.9, 16.9)  # x range where the north hallway is only 1.4 m wide


def build_map() -> OccupancyMap:
    rows, cols = round(HEIGHT_M / RESOLUTION), round(WIDTH_M / RESOLUTION)
    xs = (np.arange(cols) + 0.5) * RESOLUTION
    ys = (np.arange(rows) + 0.5) * RESOLUTION
    free = np.zeros((rows, cols), dtype=bool)
    for x0, y0, x1, y1, _ in free_rectangles():
        cx = (xs > x0) & (xs < x1)
        cy = (ys > y0) & (ys < y1)
        free[np.ix_(cy, cx)] = True
    # Narrow stretch: pillars/cabinets stepping both walls in by 0.1 m (no doors there).
    y3 = route()[8, 1]
    cx = (xs > NARROW[0]) & (xs < NARROW[1])
    band = (np.abs(ys - y3) > 0.7) & (np.abs(ys - y3) < HALL / 2 + 0.3)
    free[np.ix_(band, cx)] = False
    return OccupancyMap.from_free_mask(free, RESOLUTION, (0.0, 0.0), source="<ecs>")


def build_site() -> Site:
    """The ECS site in memory (thesis marker model defaults)."""
    wps = route()
    return Site("ecs", build_map(), wps, Site.default_start(wps), MarkerModel())


def hallway_widths(site: Site | None = None, step: float = 0.1) -> np.ndarray:
    """Free width (m) across the hallway at points along the route, every ``step`` m.

    Counts the run of free cells through the sample point, perpendicular to the (axis-aligned)
    segment; skips 1 m around the two corners, where "across" is not defined.  Used by the tests
    to check the 1.6 ± 0.2 m claim on the built map.
    """
    site = site or build_site()
    occ, wps = site.map, site.waypoints
    corners = {4, 8}
    out = []
    for i, (a, b) in enumerate(zip(wps[:-1], wps[1:])):
        length = float(np.hypot(*(b - a)))
        u = (b - a) / length
        s0 = 1.0 if i in corners else 0.0
        s1 = length - (1.0 if i + 1 in corners else 0.0)
        for s in np.arange(s0, s1 + 1e-9, step):
            r, c = occ.world_to_cell(*(a + s * u))
            line = occ.free[:, c] if abs(u[0]) > 0.5 else occ.free[r, :]
            pos = r if abs(u[0]) > 0.5 else c
            lo = pos
            while lo > 0 and line[lo - 1]:
                lo -= 1
            hi = pos
            while hi < len(line) - 1 and line[hi + 1]:
                hi += 1
            out.append((hi - lo + 1) * occ.resolution)
    return np.asarray(out)


def write(out_dir: str | Path = BUNDLED_DIR) -> Path:
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    return build_site().save(out_dir / "site.yaml")


def write_placements(
    site_yaml: str | Path = BUNDLED_DIR / "site.yaml", out_dir: str | Path = PLACEMENTS_DIR
) -> list[Path]:
    """Regenerate cd/gh/uniform/none.yaml as ``robot-place optimize SITE -k K --sample SAMPLE``
    makes them (deterministic seeds)."""
    from placement.candidates import find_candidates
    from placement.optimized_placement import optimize_to_placement
    from placement.placement_file import Placement
    from placement.problem import make_problem
    from placement.site import load_site

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    jobs = {"cd.yaml": ("cd", CD_RUNS), "gh.yaml": ("gh", 1), "uniform.yaml": ("up", 1)}
    out = []
    for name, (alg, runs) in jobs.items():
        site = load_site(site_yaml)
        poses = find_candidates(site, SAMPLE)
        problem = make_problem(site, poses)
        placement, _ = optimize_to_placement(
            problem, site, poses, alg, K, 0, runs, "set", {}, SAMPLE, None, progress=False
        )
        out.append(placement.save(out_dir / name))
    none = Placement(
        load_site(site_yaml),
        [],
        {"algorithm": "none", "params": {}, "sample_fraction": None, "note": "control: no markers"},
    )
    out.append(none.save(out_dir / "none.yaml"))
    return out


def _out_dir(path: str, flag: str) -> Path:
    """An output folder that exists or can be made; an InputError line otherwise."""
    out = Path(path)
    if out.exists() and not out.is_dir():
        raise InputError(out, "exists and is not a folder", flag)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise InputError(out, f"cannot create the folder: {err.strerror}", flag) from None
    return out


def main(argv: list[str] | None = None) -> int:
    ap = OneLineParser(
        prog="python -m placement.ecs",
        description="Regenerate the bundled ECS site (deterministic), and with --placements "
        "its bundled placements cd/gh/uniform/none.yaml.",
        epilog="examples:\n  python -m placement.ecs --placements\n"
        "  python -m placement.ecs -o /tmp/ecs --placements --placements-dir /tmp/ecs",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    ap.add_argument(
        "-o",
        "--out-dir",
        default=str(BUNDLED_DIR),
        help="folder for site.yaml + site_map.yaml/.pgm (default: the bundled one)",
    )
    ap.add_argument("--placements", action="store_true", help="also rewrite the placements")
    ap.add_argument(
        "--placements-dir",
        default=str(PLACEMENTS_DIR),
        help="folder for the placements (default: the bundled one)",
    )
    args = ap.parse_args(argv)
    try:
        out_dir = _out_dir(args.out_dir, "--out-dir")
        pl_dir = _out_dir(args.placements_dir, "--placements-dir") if args.placements else None
        path = write(out_dir)
    except InputError as err:
        print(str(err), file=sys.stderr)
        return 2
    except OSError as err:  # e.g. a read-only folder: the writes are atomic, nothing half done
        print(
            InputError(err.filename or args.out_dir, f"cannot write: {err.strerror}"),
            file=sys.stderr,
        )
        return 2
    wps = route()
    gaps = np.hypot(*np.diff(wps, axis=0).T)
    print(
        f"wrote {path}: {len(wps)} waypoints, route {gaps.sum():.1f} m, "
        f"gaps {gaps.min():.1f}-{gaps.max():.1f} m, "
        f"{math.ceil(WIDTH_M / RESOLUTION)}x{math.ceil(HEIGHT_M / RESOLUTION)} cells"
    )
    if pl_dir is not None:
        for p in write_placements(path, pl_dir):
            print(f"wrote {p}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
