"""A site from a user's ROS map and route: read the route CSV, check it, build the :class:`Site`.

``robot-place site MAP.yaml --route FILE.csv -o site.yaml`` (:mod:`placement.commands.site`)
is a thin shell around :func:`build_site`.  The route is checked against what the robot and the
thesis procedure (§5.4, ``runtime/navigation/procedure.py``) need:

* every waypoint lies on the map, in free space, at least the robot's radius from any non-free
  cell (unknown counts as a wall: the robot must not be put down on a map's blank area);
* every leg is **reachable**: its two ends lie in the same connected piece of the free space
  shrunk by the robot's radius (the configuration space, 8-connected), i.e. a path exists;
* every leg is **straight-drivable**: the procedure drives a straight line from waypoint to
  waypoint, so the segment itself must stay in that configuration space (a leg around a corner
  needs a waypoint at the corner);
* no leg is longer than ``max_leg_m`` (5 m by default): the procedure fails a run when, after
  its first metre toward a waypoint, the estimate is more than 4 m from it.  ``split_legs``
  cuts long legs into equal pieces instead.

Route CSV: one waypoint per row, ``x,y`` in map metres (the map frame of the YAML's origin);
an optional header row ``x,y``; blank rows and rows starting with ``#`` are skipped.  Errors name
the CSV's row number as an editor shows it (1 = the first line).
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy import ndimage as ndi

from placement.occupancy import FREE, OccupancyMap
from placement.site import MAX_COORD_M, MAX_WAYPOINTS, MarkerModel, Site
from plumbing.errors import InputError
from plumbing.yaml_input import read_bounded

MAX_ROUTE_BYTES = 1_000_000  # 10 000 rows of "x,y" are ~200 kB
ROBOT_RADIUS_M = 0.17  # the Create's bumper radius (runtime FilterConfig.robot_radius)
MAX_LEG_M = 5.0  # longer legs break the procedure's 4 m rule after the first metre
SPLIT_LEG_M = 4.0  # the thesis route's longest legs (ECS: 2.3–4.0 m)
# --route auto (auto_route): the clearance a leg keeps beyond the robot's radius where the map
# has room, and the wall cost of its grid paths (1 + AUTO_WALL_COST at the radius, falling off
# by e per AUTO_DECAY_M: nav2's inflation layer's default cost_scaling_factor is 10 per m).
# Set once, from nav2's defaults and the robot's few-centimetre estimate error, not tuned.
# python -m runtime.simscore.auto_route_bench: on the five bundled maps' auto routes the fast
# engine completes 20 of 20 runs (seeds 900..903), routes at the bare radius 17 of 20, and the
# first version's (clearance to cell centres, legs within 0.145 m of a wall) 0 of 20.
AUTO_MARGIN_M = 0.15
AUTO_WALL_COST = 20.0
AUTO_DECAY_M = 0.10


@dataclass(frozen=True)
class Route:
    """Waypoints (W, 2) m and, for each, where it came from (a CSV row, or a label)."""

    xy: np.ndarray
    rows: tuple[str, ...]


def read_route_csv(path: str | Path) -> Route:
    """Parse a route CSV (see the module docstring); every problem is one InputError naming the
    file and the row."""
    path = Path(path)
    raw = read_bounded(path, MAX_ROUTE_BYTES, "route CSV")
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        raise InputError(path, f"route CSV is not UTF-8 text (byte {err.start})") from None
    if "\x00" in text:
        raise InputError(path, "route CSV contains NUL bytes (a binary file?)")
    pts: list[tuple[float, float]] = []
    rows: list[str] = []
    reader = csv.reader(io.StringIO(text, newline=""))
    try:
        for line in reader:
            n = reader.line_num
            cells = [c.strip() for c in line]
            if not cells or all(c == "" for c in cells) or cells[0].startswith("#"):
                continue
            if not pts and [c.lower() for c in cells] == ["x", "y"]:
                continue  # the header
            field = f"row {n}"
            if len(cells) != 2:
                raise InputError(path, f"expected 2 columns x,y, got {len(cells)}", field)
            xy = []
            for name, c in zip(("x", "y"), cells):
                try:
                    if "_" in c:  # float() reads "1_0" as 10: a typo, not a coordinate
                        raise ValueError
                    v = float(c)
                except ValueError:
                    raise InputError(path, f"{name} is not a number: {c[:40]!r}", field) from None
                if not math.isfinite(v):
                    raise InputError(path, f"{name} is not finite: {c[:40]!r}", field)
                if abs(v) > MAX_COORD_M:
                    raise InputError(path, f"{name} = {v:g} is beyond +-{MAX_COORD_M:g} m", field)
                xy.append(v)
            if len(pts) >= MAX_WAYPOINTS:
                raise InputError(path, f"more than {MAX_WAYPOINTS} waypoints", field)
            pts.append((xy[0], xy[1]))
            rows.append(field)
    except csv.Error as err:
        raise InputError(path, f"malformed CSV: {err}", f"row {reader.line_num}") from None
    if len(pts) < 2:
        raise InputError(path, f"a route needs at least 2 waypoints, found {len(pts)}")
    return Route(np.asarray(pts, dtype=np.float64), tuple(rows))


def clearance_map(occ: OccupancyMap) -> np.ndarray:
    """Per cell, metres from its centre to the nearest non-free cell's *square* (0 off the free
    space): what the simulator's disk collides with (``runtime/sim/world.py``,
    ``nearest_solid``).  A lower bound: the distance between cell centres less half a cell's
    diagonal, at most (√2 − 1)/2 ≈ 0.21 of a cell short of the exact figure (along a flat
    wall).  (Until 2026-12-25 the check measured to the non-free cells' centres, and took a
    cell's figure for every point in it: a waypoint could lie 0.03 m inside the radius.)"""
    free = occ.state == FREE
    d = ndi.distance_transform_edt(free) * occ.resolution - occ.resolution / math.sqrt(2.0)
    return np.where(free, np.maximum(d, 0.0), 0.0)


def config_space(occ: OccupancyMap, radius_m: float) -> np.ndarray:
    """Free cells whose centre is at least ``radius_m`` from every non-free cell's square."""
    return clearance_map(occ) >= radius_m


def clearance_at(occ: OccupancyMap, clear: np.ndarray, x, y) -> np.ndarray:
    """A lower bound on the distance (m) from points (x, y) to every non-free cell's square:
    their cell's :func:`clearance_map` figure less the point's distance from the cell's centre
    (the triangle inequality); 0 off the map."""
    x = np.atleast_1d(np.asarray(x, np.float64))
    y = np.atleast_1d(np.asarray(y, np.float64))
    r, c = occ.world_to_cell(x, y)
    r, c = np.atleast_1d(r), np.atleast_1d(c)
    ok = occ.in_bounds(r, c)
    out = np.zeros(x.shape)
    cx, cy = occ.cell_to_world(r[ok], c[ok])
    out[ok] = clear[r[ok], c[ok]] - np.hypot(x[ok] - cx, y[ok] - cy)
    return out


def distance_to_walls(occ: OccupancyMap, x, y, within_m: float) -> np.ndarray:
    """Exact distance (m) from each point (x, y) to the nearest non-free cell's square, as the
    simulator's disk meets it (``runtime/sim/world.py``, ``nearest_solid``); ``within_m``
    where none is that near.  Cells off the map count as walls; a point off the map gets 0.
    The route check uses it (a few thousand points); the auto route's planner uses the
    cheaper lower bound :func:`clearance_at`, so what it builds passes."""
    x = np.atleast_1d(np.asarray(x, np.float64))
    y = np.atleast_1d(np.asarray(y, np.float64))
    r, c = occ.world_to_cell(x, y)
    r, c = np.atleast_1d(r), np.atleast_1d(c)
    solid = occ.state != FREE
    rows, cols = solid.shape
    half = 0.5 * occ.resolution
    best = np.full(x.shape, float(within_m))
    w = int(math.ceil(within_m / occ.resolution)) + 1
    for dr in range(-w, w + 1):  # one vectorised pass per offset of the window
        for dc in range(-w, w + 1):
            rr, cc = r + dr, c + dc
            inside = (rr >= 0) & (rr < rows) & (cc >= 0) & (cc < cols)
            wall = np.ones(x.shape, bool)
            wall[inside] = solid[rr[inside], cc[inside]]
            if not wall.any():
                continue
            cx, cy = occ.cell_to_world(rr, cc)
            d = np.hypot(
                np.maximum(np.abs(x - cx) - half, 0.0), np.maximum(np.abs(y - cy) - half, 0.0)
            )
            best = np.where(wall, np.minimum(best, d), best)
    best[~occ.in_bounds(r, c)] = 0.0
    return best


def _segment_points(occ: OccupancyMap, a, b) -> tuple[np.ndarray, np.ndarray]:
    """Points of segment a→b, every half cell, both ends included."""
    length = math.hypot(b[0] - a[0], b[1] - a[1])
    n = max(2, int(math.ceil(length / (0.5 * occ.resolution))) + 1)
    t = np.linspace(0.0, 1.0, n)
    return a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t


def _segment_blocked(occ: OccupancyMap, a, b, radius_m: float) -> tuple[float, float] | None:
    """The first point of segment a→b (sampled every half cell) closer than ``radius_m`` to
    a non-free cell's square (:func:`distance_to_walls`), or None."""
    x, y = _segment_points(occ, a, b)
    bad = np.flatnonzero(distance_to_walls(occ, x, y, radius_m) < radius_m)
    if bad.size == 0:
        return None
    return float(x[bad[0]]), float(y[bad[0]])


def split_long_legs(route: Route, max_leg_m: float = SPLIT_LEG_M) -> Route:
    """Cut every leg longer than ``max_leg_m`` into equal pieces (new waypoints on the leg)."""
    out, rows = [route.xy[0]], [route.rows[0]]
    for i in range(1, len(route.xy)):
        a, b = route.xy[i - 1], route.xy[i]
        pieces = max(1, int(math.ceil(float(np.hypot(*(b - a))) / max_leg_m - 1e-9)))
        for k in range(1, pieces):
            out.append(a + (b - a) * (k / pieces))
            rows.append(f"{route.rows[i]} (split {k}/{pieces})")
        out.append(b)
        rows.append(route.rows[i])
    return Route(np.asarray(out), tuple(rows))


def _piece_of(occ: OccupancyMap, labels: np.ndarray, p, radius_m: float) -> int:
    """The connected piece of the configuration space (``labels``, 0 = none) point ``p`` is
    in: its cell's, or, for a point whose cell's centre is too near a wall though the point
    is not, that of a neighbouring cell it reaches in a straight line with the radius."""
    r, c = occ.world_to_cell(p[0], p[1])
    r, c = min(max(r, 0), labels.shape[0] - 1), min(max(c, 0), labels.shape[1] - 1)
    if labels[r, c]:
        return int(labels[r, c])
    for dr in (-1, 0, 1):
        for dc in (-1, 0, 1):
            rr, cc = r + dr, c + dc
            if not (occ.in_bounds(rr, cc) and labels[rr, cc]):
                continue
            centre = np.asarray(occ.cell_to_world(rr, cc))
            if _segment_blocked(occ, np.asarray(p), centre, radius_m) is None:
                return int(labels[rr, cc])
    return 0


def check_route(
    occ: OccupancyMap,
    route: Route,
    source: str | Path,
    radius_m: float = ROBOT_RADIUS_M,
    max_leg_m: float = MAX_LEG_M,
) -> None:
    """Raise one InputError (``source``, the row, the problem) for the first bad waypoint or leg."""
    free = occ.state == FREE
    if not free.any():
        raise InputError(occ.source, "the map has no free space (an empty or all-unknown map)")
    cspace = config_space(occ, radius_m)  # for the legs' reachability
    x0, y0 = occ.origin
    x1, y1 = x0 + occ.width_m, y0 + occ.height_m
    for i, (x, y) in enumerate(route.xy):  # first, so that cell indices cannot overflow
        if not (x0 <= x < x1 and y0 <= y < y1):
            raise InputError(
                source,
                f"waypoint ({x:g}, {y:g}) is off the map, which spans x {x0:g}..{x1:g}, "
                f"y {y0:g}..{y1:g} m",
                route.rows[i],
            )
    r, c = occ.world_to_cell(route.xy[:, 0], route.xy[:, 1])
    r, c = np.atleast_1d(r), np.atleast_1d(c)
    # a point on the far edge can round onto the cell past it
    r, c = np.minimum(r, occ.shape[0] - 1), np.minimum(c, occ.shape[1] - 1)
    wp_clear = distance_to_walls(occ, route.xy[:, 0], route.xy[:, 1], radius_m)
    for i, (x, y) in enumerate(route.xy):
        row = route.rows[i]
        if not free[r[i], c[i]]:
            raise InputError(source, f"waypoint ({x:g}, {y:g}) is not in free space", row)
        if wp_clear[i] < radius_m:
            raise InputError(
                source,
                f"waypoint ({x:g}, {y:g}) is closer than the robot's radius "
                f"({radius_m:g} m) to a wall or unknown space",
                row,
            )
    labels, _ = ndi.label(cspace, structure=np.ones((3, 3), bool))
    piece = [_piece_of(occ, labels, p, radius_m) for p in route.xy]
    for i in range(1, len(route.xy)):
        a, b = route.xy[i - 1], route.xy[i]
        leg = f"{route.rows[i - 1]} -> {route.rows[i]}"
        hit = _segment_blocked(occ, a, b, radius_m)
        if hit is not None and (piece[i - 1] == 0 or piece[i - 1] != piece[i]):
            raise InputError(
                source,
                f"waypoint ({b[0]:g}, {b[1]:g}) is unreachable from ({a[0]:g}, {a[1]:g}): no "
                f"path through free space wide enough for the robot ({radius_m:g} m radius)",
                route.rows[i],
            )
        if hit is not None:
            raise InputError(
                source,
                f"the straight leg {leg} passes within the robot's radius of a wall near "
                f"({hit[0]:.2f}, {hit[1]:.2f}); the robot drives straight between waypoints: "
                "add a waypoint where the path bends",
                route.rows[i],
            )
        length = float(np.hypot(*(b - a)))
        if length > max_leg_m:
            raise InputError(
                source,
                f"the leg {leg} is {length:.2f} m long; legs over {max_leg_m:g} m fail the "
                "procedure's 4 m rule: add waypoints or use --split-legs",
                route.rows[i],
            )


def _segment_clearance(occ: OccupancyMap, clear: np.ndarray, a, b) -> float:
    """The least :func:`clearance_at` along segment a→b, sampled every half cell."""
    x, y = _segment_points(occ, a, b)
    return float(clearance_at(occ, clear, x, y).min())


def _pull_string(
    occ: OccupancyMap,
    clear: np.ndarray,
    pts: np.ndarray,
    pts_clear: np.ndarray,
    max_leg_m: float,
    want_m: float,
) -> list[np.ndarray]:
    """Vertices of a polyline through ``pts`` (a grid path, metres, with each point's clearance
    ``pts_clear``) whose straight pieces are at most ``max_leg_m`` long: from each vertex, the
    farthest path point the straight piece reaches with ``want_m`` of clearance, or with as
    much as the grid path itself has somewhere between them where it has less (a door).  So
    a shortcut never passes closer to a wall than the grid path comes between its ends; one
    that spans a door may pass a corner in the open at the door's clearance, which is still
    at least the radius."""
    out = [pts[0]]
    i = 0
    while i < len(pts) - 1:
        # path points are at least a cell apart, so none beyond this many can be within
        # max_leg_m (a curving path's are nearer; those beyond are simply not tried)
        j_max = min(len(pts) - 1, i + int(max_leg_m / occ.resolution) + 1)
        best = i + 1
        for j in range(j_max, i + 1, -1):
            if float(np.hypot(*(pts[j] - pts[i]))) > max_leg_m:
                continue
            need = min(want_m, float(pts_clear[i : j + 1].min()))
            if _segment_clearance(occ, clear, pts[i], pts[j]) >= need:
                best = j
                break
        out.append(pts[best])
        i = best
    return out


def auto_route(
    occ: OccupancyMap,
    n: int = 15,
    radius_m: float = ROBOT_RADIUS_M,
    source: str = "auto",
    margin_m: float = AUTO_MARGIN_M,
    wall_cost: float = AUTO_WALL_COST,
) -> Route:
    """A drivable corridor route over the map's main free space: ``n`` corridor points spread
    by farthest-point sampling (:func:`placement.routes.corridor_route`), joined by
    least-cost grid paths through the configuration space, pulled straight into legs of at
    most :data:`SPLIT_LEG_M`.  Deterministic.

    The robot drives these legs on its estimate, which is a few centimetres off, so a route at
    the bare radius from a wall bumps.  Two things keep it off the walls, as a costmap's
    inflation layer does for a planner (nav2's ``inflation_layer``): a cell's cost rises
    toward walls (:data:`AUTO_WALL_COST`, falling off by e per :data:`AUTO_DECAY_M`), so the
    grid paths keep to the middle of corridors; and a straight leg keeps ``margin_m`` of
    clearance beyond the radius, or as much as the grid path has where a door leaves less.
    ``margin_m = 0, wall_cost = 0`` gives routes at the bare radius (the auto-route
    benchmark's baseline, ``python -m runtime.simscore.auto_route_bench``).
    (The first version took shortest paths and measured clearance to the wall cells'
    centres: its legs came within 0.145 m of a wall, inside the radius, and every fast run on
    them ended in bumps.)"""
    from skimage.graph import route_through_array

    from placement.routes import corridor_route

    clear = clearance_map(occ)
    # planned through cells whose centre has half a cell's diagonal more than the radius: a
    # leg between two such neighbours then keeps the radius at every point (clearance_at),
    # so even the tightest door passes check_route
    plan = clear >= radius_m + occ.resolution / math.sqrt(2.0)
    if not plan.any():
        raise InputError(occ.source, "the map has no free space wide enough for the robot")
    anchors = [a for a in corridor_route(occ, n) if plan[occ.world_to_cell(a[0], a[1])]]
    if not anchors:
        raise InputError(occ.source, "found no corridor wide enough for the robot")
    # finite costs; a path through 1e9 cells is refused
    inflation = wall_cost * np.exp(-(clear - radius_m) / AUTO_DECAY_M)
    cost = np.where(plan, 1.0 + inflation, 1e9)
    cur = anchors[0]
    pts = [cur]
    for b in anchors[1:]:
        rc_a = occ.world_to_cell(cur[0], cur[1])
        rc_b = occ.world_to_cell(b[0], b[1])
        path, total = route_through_array(cost, rc_a, rc_b, fully_connected=True)
        if total >= 1e9:
            continue  # an anchor the robot cannot reach from the route so far: skip it
        cells = np.asarray(path)
        x, y = occ.cell_to_world(cells[:, 0], cells[:, 1])
        pts_clear = clear[cells[:, 0], cells[:, 1]]
        legs = _pull_string(
            occ, clear, np.column_stack([x, y]), pts_clear, SPLIT_LEG_M, radius_m + margin_m
        )
        pts.extend(legs[1:])
        cur = b
    xy = [pts[0]]
    for p in pts[1:]:  # drop repeats (a skipped anchor, a zero-length join)
        if float(np.hypot(*(p - xy[-1]))) > 1e-9:
            xy.append(p)
    if len(xy) < 2:
        raise InputError(occ.source, "found no corridor route through the map's free space")
    return Route(np.asarray(xy), tuple(f"auto waypoint {i}" for i in range(len(xy))))


def build_site(
    occ: OccupancyMap,
    route: Route,
    source: str | Path,
    name: str = "site",
    radius_m: float = ROBOT_RADIUS_M,
    split_legs: bool = False,
    marker_model: MarkerModel | None = None,
) -> Site:
    """The checked :class:`Site` for ``route`` on ``occ`` (raises InputError naming ``source``)."""
    if split_legs:
        route = split_long_legs(route)
    check_route(occ, route, source, radius_m)
    wps = route.xy
    return Site(name, occ, wps, Site.default_start(wps), marker_model or MarkerModel())


__all__ = [
    "AUTO_MARGIN_M",
    "MAX_LEG_M",
    "ROBOT_RADIUS_M",
    "Route",
    "auto_route",
    "build_site",
    "check_route",
    "clearance_at",
    "clearance_map",
    "config_space",
    "distance_to_walls",
    "read_route_csv",
    "split_long_legs",
]
