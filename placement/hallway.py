"""Random office-hallway sites (thesis §4.2, fig. 4.2), seeded by the map ID.

Steps, all drawn from ``numpy.random.default_rng(map_id)`` so a map ID always gives the same
site:

1. **'L' segments.**  The first joins two random points ``p1 != p2`` with a horizontal then a
   vertical leg (or the other way round, at random).  Each further segment starts at a random
   point *on the existing segments* and ends at a new random point.  The number of segments is
   drawn from ``segments`` (inclusive range).
2. **Inflate** the segment points to a hallway ``2·half_width+1`` cells wide (square dilation).
3. **Waypoints** every ``spacing_m`` along each segment, from its start; a waypoint closer than
   half the spacing to an existing one is skipped (branch points).  The route is the waypoints
   in segment order (consecutive waypoints of different segments are joined through the
   hallway network, not by a straight line).
4. **Rooms and nooks**: random rectangles overlaid at random points along the hallway — rooms
   (large, straddling the hallway) and nooks (small, on the hallway's side walls).

The grid is a decimetre grid (resolution 0.1 m, origin 0, 0); everything that is not hallway,
room or nook is occupied, with at least a ``border``-cell wall all round.  The map size is drawn
per map from ``size`` (cells, inclusive).  The result is an in-memory :class:`Site`
(``Site.save`` writes it).
"""

from __future__ import annotations

import math

import numpy as np
from scipy import ndimage as ndi

from placement.occupancy import OccupancyMap
from placement.site import MarkerModel, Site

RESOLUTION = 0.1


def _leg(a: tuple[int, int], b: tuple[int, int]) -> np.ndarray:
    """Cells of an axis-aligned leg from a to b inclusive, (n, 2) rows/cols."""
    (r0, c0), (r1, c1) = a, b
    n = max(abs(r1 - r0), abs(c1 - c0)) + 1
    rr = np.linspace(r0, r1, n).round().astype(int)
    cc = np.linspace(c0, c1, n).round().astype(int)
    return np.column_stack([rr, cc])


def _l_path(p1, p2, vertical_first: bool) -> np.ndarray:
    corner = (p2[0], p1[1]) if vertical_first else (p1[0], p2[1])
    a = _leg(p1, corner)
    b = _leg(corner, p2)
    return np.vstack([a, b[1:]])


def generate_site(
    map_id: int,
    size: tuple[int, int] = (150, 320),
    segments: tuple[int, int] = (2, 6),
    half_width: tuple[int, int] = (6, 9),
    spacing_m: float = 2.5,
    rooms: tuple[int, int] = (2, 7),
    room_size: tuple[int, int] = (10, 40),
    nooks: tuple[int, int] = (3, 10),
    nook_size: tuple[int, int] = (3, 9),
    border: int = 2,
    model: MarkerModel | None = None,
) -> Site:
    """The random hallway site of ``map_id`` (deterministic).  Sizes in cells (0.1 m)."""
    rng = np.random.default_rng(int(map_id))
    rows = int(rng.integers(size[0], size[1] + 1))
    cols = int(rng.integers(size[0], size[1] + 1))
    hw = int(rng.integers(half_width[0], half_width[1] + 1))
    margin = hw + border + 1

    def rand_point() -> tuple[int, int]:
        return (int(rng.integers(margin, rows - margin)), int(rng.integers(margin, cols - margin)))

    n_seg = int(rng.integers(segments[0], segments[1] + 1))
    paths: list[np.ndarray] = []
    for s in range(n_seg):
        if s == 0:
            p1 = rand_point()
        else:
            pts = np.vstack(paths)
            p1 = tuple(int(v) for v in pts[rng.integers(len(pts))])
        p2 = rand_point()
        while p2 == p1:
            p2 = rand_point()
        paths.append(_l_path(p1, p2, bool(rng.integers(2))))
    spine = np.zeros((rows, cols), bool)
    allpts = np.vstack(paths)
    spine[allpts[:, 0], allpts[:, 1]] = True
    free = ndi.binary_dilation(spine, structure=np.ones((2 * hw + 1, 2 * hw + 1), bool))

    lo, hi_r, hi_c = border, rows - border, cols - border

    def rect(cr: int, cc: int, h: int, w: int) -> None:
        r0, r1 = max(lo, cr - h // 2), min(hi_r, cr - h // 2 + h)
        c0, c1 = max(lo, cc - w // 2), min(hi_c, cc - w // 2 + w)
        if r1 > r0 and c1 > c0:
            free[r0:r1, c0:c1] = True

    for _ in range(int(rng.integers(rooms[0], rooms[1] + 1))):
        pr, pc = allpts[rng.integers(len(allpts))]
        h = int(rng.integers(room_size[0], room_size[1] + 1))
        w = int(rng.integers(room_size[0], room_size[1] + 1))
        off = hw + min(h, w) // 2
        rect(pr + int(rng.integers(-off, off + 1)), pc + int(rng.integers(-off, off + 1)), h, w)
    for _ in range(int(rng.integers(nooks[0], nooks[1] + 1))):
        pr, pc = allpts[rng.integers(len(allpts))]
        h = int(rng.integers(nook_size[0], nook_size[1] + 1))
        w = int(rng.integers(nook_size[0], nook_size[1] + 1))
        side = int(rng.integers(4))
        dr, dc = ((hw + h // 2, 0), (-hw - h // 2, 0), (0, hw + w // 2), (0, -hw - w // 2))[side]
        rect(pr + dr, pc + dc, h, w)
    free[:border, :] = free[-border:, :] = False
    free[:, :border] = free[:, -border:] = False

    spacing = spacing_m / RESOLUTION
    wps: list[tuple[int, int]] = []
    for path in paths:
        d = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(path, axis=0).T))])
        for t in np.arange(0.0, d[-1] + 1e-9, spacing):
            r, c = path[int(np.searchsorted(d, t))]
            if all(math.hypot(r - a, c - b) >= spacing / 2 for a, b in wps):
                wps.append((int(r), int(c)))
    occ = OccupancyMap.from_free_mask(free, RESOLUTION, (0.0, 0.0), f"<hallway {map_id}>")
    wr = np.array([w[0] for w in wps])
    wc = np.array([w[1] for w in wps])
    x, y = occ.cell_to_world(wr, wc)
    waypoints = np.column_stack([np.atleast_1d(x), np.atleast_1d(y)])
    return Site(
        name=f"hallway-{int(map_id):03d}",
        map=occ,
        waypoints=waypoints,
        start=Site.default_start(waypoints),
        marker_model=model or MarkerModel(),
    )


def suggested_k(site_or_problem, per_waypoint: float = 0.9, lo: int = 3, hi: int = 42) -> int:
    """Markers for a map, growing with its size as in Table 4.1 (avg ≈ 19, range 3–42).

    The thesis does not give its rule; we use ``clamp(round(per_waypoint · M), lo, hi)`` with
    ``M`` the number of waypoints (route length / 2.5 m), calibrated so that maps 0..29 of
    :func:`generate_site` average close to 19.
    """
    wps = getattr(site_or_problem, "waypoints", None)
    m = len(wps) if wps is not None else int(site_or_problem.n_waypoints)
    return int(min(hi, max(lo, round(per_waypoint * m))))


__all__ = ["RESOLUTION", "generate_site", "suggested_k"]
