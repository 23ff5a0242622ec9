"""Candidate marker poses on the inner edges of free space (thesis §4.2.1–4.2.2).

Pipeline (every step is deterministic; parameters in metres so they mean the same at any
resolution):

1. **Navigable free space.**  ``FREE`` cells only (unknown is not free), morphologically
   *opened* with a square of side ``2*round(opening_m/res)+1`` cells, which deletes laser
   streaks (thin free rays that SLAM draws into unknown space) and one-pixel bays of ragged
   walls, then free components smaller than ``min_free_m2`` are dropped.  Axis-aligned
   rectangles wider than the element (all of a generated hallway map) pass unchanged.
2. **Real walls.**  ``OCCUPIED`` 8-connected components with fewer cells than
   ``min_wall_m / res`` are specks and ignored.
3. **Inner edges**  ``G = E - (E ⊖ B)`` with ``B`` the 3×3 square (the thesis's erosion),
   ``E`` the navigable mask from step 1 (the map border counts as non-free).
4. **Wall support.**  An edge cell is kept only if a real-wall cell lies within
   ``wall_gap_m`` (so edges against unknown space — frontiers — are not walls) and at least
   ``min_support_m / res`` real-wall cells lie within ``support_radius_m`` (a wall of some
   length, not the tip of a stray line).
5. **Facing.**  ``theta`` points away from the non-free cells within ``normal_radius_m``
   (each weighted by 1/distance): the wall's outward normal, into free space — exactly
   perpendicular on a straight wall, diagonal in a corner, averaged over the ragged pixels
   of a SLAM wall.  A candidate whose point ``2·res + 0.05 m`` (plus half a cell) ahead is not
   free is dropped (it would face into a wall, e.g. in a one-cell gap); that is the same test
   :func:`placement.placement_file.check_markers` applies.
6. **Order and sampling.**  Edge cells are ordered along the free-space contours
   (``cv2.findContours``, ``CHAIN_APPROX_NONE``; cells that only touch a wall diagonally, i.e.
   not on any traced contour, are left out).  Uniform sampling at fraction ``f`` takes
   ``m = max(1, round(f * n))`` cells at positions ``floor(phase + i * n / m)`` along that
   order ("uniformly spaced", fig. 4.4); ``phase`` is 0 without a seed, otherwise drawn
   uniformly in ``[0, n/m)`` from ``numpy.random.default_rng(seed)``.

The returned array is ``(N, 3)``: ``x, y`` of the cell centre in metres (map frame) and
``theta`` in radians.  The order is the along-the-walls order, which uniform placement (UP)
relies on.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np
from scipy import ndimage as ndi

from placement.occupancy import FREE, OCCUPIED, OccupancyMap
from plumbing.errors import InputError


@dataclass(frozen=True)
class CandidateParams:
    """Tuning of the wall finder (metres / square metres)."""

    opening_m: float = 0.10
    min_free_m2: float = 1.0
    min_wall_m: float = 0.30
    wall_gap_m: float = 0.12
    support_radius_m: float = 0.30
    min_support_m: float = 0.30
    normal_radius_m: float = 0.25


def navigable_mask(occ: OccupancyMap, params: CandidateParams | None = None) -> np.ndarray:
    """Step 1: the cleaned free mask (bool, ``[row, col]``)."""
    p = params or CandidateParams()
    free = occ.state == FREE
    k = int(round(p.opening_m / occ.resolution))
    if k > 0:
        el = np.ones((2 * k + 1, 2 * k + 1), bool)
        free = ndi.binary_opening(free, structure=el, border_value=0)
    lab, n = ndi.label(free)
    if n:
        sizes = np.bincount(lab.ravel())
        keep = sizes * occ.resolution**2 >= p.min_free_m2
        keep[0] = False
        free = keep[lab]
    return free


def wall_mask(occ: OccupancyMap, params: CandidateParams | None = None) -> np.ndarray:
    """Step 2: occupied cells that belong to components of real-wall size."""
    p = params or CandidateParams()
    occd = occ.state == OCCUPIED
    lab, n = ndi.label(occd, structure=np.ones((3, 3), bool))
    if n == 0:
        return occd
    sizes = np.bincount(lab.ravel())
    keep = sizes >= max(1.0, p.min_wall_m / occ.resolution)
    keep[0] = False
    return keep[lab]


def inner_edges(free: np.ndarray) -> np.ndarray:
    """``G = E - (E ⊖ B)`` with the 3×3 square ``B`` (thesis §4.2.1)."""
    eroded = ndi.binary_erosion(free, structure=np.ones((3, 3), bool), border_value=0)
    return free & ~eroded


def _disk(radius_cells: int) -> np.ndarray:
    r = max(1, radius_cells)
    yy, xx = np.mgrid[-r : r + 1, -r : r + 1]
    return (xx * xx + yy * yy) <= r * r


def _contour_order(free: np.ndarray, valid: np.ndarray) -> np.ndarray:
    """Valid cells as flat indices, in the order they appear along the free-space contours."""
    img = free.astype(np.uint8)
    contours, _ = cv2.findContours(img, cv2.RETR_LIST, cv2.CHAIN_APPROX_NONE)
    cols = free.shape[1]
    seen = np.zeros(free.size, bool)
    out: list[np.ndarray] = []
    for cnt in contours:
        pts = cnt.reshape(-1, 2)  # (x=col, y=row)
        flat = pts[:, 1].astype(np.int64) * cols + pts[:, 0]
        flat = flat[valid.ravel()[flat]]
        if flat.size == 0:
            continue
        # first occurrence only (contours revisit cells at one-cell-wide spots)
        _, first = np.unique(flat, return_index=True)
        flat = flat[np.sort(first)]
        flat = flat[~seen[flat]]
        seen[flat] = True
        if flat.size:
            out.append(flat)
    return np.concatenate(out) if out else np.zeros(0, np.int64)


EDGE_STEPS = 5  # the progress steps of edge_poses


def edge_poses(
    occ: OccupancyMap, params: CandidateParams | None = None, progress=None
) -> np.ndarray:
    """All candidate poses (before sampling), ``(n, 3)`` x, y, theta, in along-wall order.

    ``progress(done, total)`` is called after each of its :data:`EDGE_STEPS` steps (on a large
    real map, e.g. a 1674 × 1006 warehouse, the whole takes seconds)."""
    p = params or CandidateParams()
    tick = progress or (lambda done, total: None)
    res = occ.resolution
    free = navigable_mask(occ, p)
    tick(1, EDGE_STEPS)
    edges = inner_edges(free)
    walls = wall_mask(occ, p)
    tick(2, EDGE_STEPS)
    # distance (cells) from every cell to the nearest real-wall cell
    dist_wall = ndi.distance_transform_edt(~walls) if walls.any() else np.full(free.shape, 1e9)
    near = dist_wall <= max(1.5, p.wall_gap_m / res)
    support = ndi.convolve(
        walls.astype(np.int32),
        _disk(int(round(p.support_radius_m / res))).astype(np.int32),
        mode="constant",
    )
    supported = support >= max(2.0, p.min_support_m / res)
    valid = edges & near & supported
    tick(3, EDGE_STEPS)
    if not valid.any():
        tick(EDGE_STEPS, EDGE_STEPS)
        return np.zeros((0, 3))
    # outward normal: away from the non-free cells in a disk around the cell, each weighted
    # by 1/distance (a straight wall gives exactly its perpendicular; corners the diagonal)
    rad = max(1, int(round(p.normal_radius_m / res)))
    yy, xx = np.mgrid[-rad : rad + 1, -rad : rad + 1].astype(np.float64)
    d2 = xx * xx + yy * yy
    inside = (d2 <= rad * rad) & (d2 > 0)
    kx = np.where(inside, -xx / np.where(d2 > 0, d2, 1.0), 0.0)
    ky = np.where(inside, -yy / np.where(d2 > 0, d2, 1.0), 0.0)
    blocked = (~free).astype(np.float64)
    gx = ndi.correlate(blocked, kx, mode="constant", cval=1.0)
    gy = ndi.correlate(blocked, ky, mode="constant", cval=1.0)
    tick(4, EDGE_STEPS)
    order = _contour_order(free, valid)
    rows, cols = np.divmod(order, free.shape[1])
    theta = np.arctan2(gy[rows, cols], gx[rows, cols])
    # face into free space: the point 2*res + 0.05 m (+ half a cell) ahead must be navigable
    ahead = 2.0 + 0.05 / res + 0.5
    ar = np.floor(rows + 0.5 + ahead * np.sin(theta)).astype(np.int64)
    ac = np.floor(cols + 0.5 + ahead * np.cos(theta)).astype(np.int64)
    ok = (ar >= 0) & (ac >= 0) & (ar < free.shape[0]) & (ac < free.shape[1])
    ok[ok] = free[ar[ok], ac[ok]]
    ok &= np.hypot(gx[rows, cols], gy[rows, cols]) > 1e-9
    rows, cols, theta = rows[ok], cols[ok], theta[ok]
    x, y = occ.cell_to_world(rows, cols)
    tick(EDGE_STEPS, EDGE_STEPS)
    return np.column_stack([np.atleast_1d(x), np.atleast_1d(y), theta]).astype(np.float64)


def sample_uniform(n: int, sample_fraction: float, seed: int | None = None) -> np.ndarray:
    """Indices of a uniformly spaced sample of ``round(f*n)`` out of ``n`` ordered items."""
    if not (0.0 < sample_fraction <= 1.0) or not math.isfinite(sample_fraction):
        raise InputError("<arg>", f"must be in (0, 1], got {sample_fraction!r}", "sample_fraction")
    if n == 0:
        return np.zeros(0, np.int64)
    m = max(1, int(round(sample_fraction * n)))
    step = n / m
    phase = 0.0 if seed is None else float(np.random.default_rng(seed).uniform(0.0, step))
    idx = np.floor(phase + np.arange(m) * step).astype(np.int64)
    return np.unique(np.clip(idx, 0, n - 1))


def candidate_poses(
    occ: OccupancyMap,
    sample_fraction: float,
    seed: int | None = None,
    params: CandidateParams | None = None,
    progress=None,
) -> np.ndarray:
    """Candidate marker poses ``(N, 3)``: x, y (m, cell centres), theta (rad, facing direction =
    the wall's outward normal into free space), uniformly sampled at ``sample_fraction`` along
    the walls.  Raises :class:`InputError` for a fraction outside (0, 1]."""
    poses = edge_poses(occ, params, progress)
    return poses[sample_uniform(len(poses), sample_fraction, seed)]


PHASE_QUIET_S = 2.0  # the candidates phase says nothing unless it runs longer (big real maps)


def find_candidates(site, fraction: float, seed: int | None = None, progress: bool = False):
    """:func:`candidate_poses` on the site's map, with its steps shown on stderr when
    ``progress`` (seconds on a large real map)."""
    from plumbing.progress import ProgressLine

    rows, cols = site.map.shape
    bar = ProgressLine(
        f"wall-edge candidates on {rows}x{cols} cells", enabled=progress, quiet_for=PHASE_QUIET_S
    )
    try:
        return candidate_poses(site.map, fraction, seed=seed, progress=bar)
    finally:
        bar.close()


def grid_poses(site, poses) -> np.ndarray:
    """Marker poses with x, y snapped to the centre of their map cell (theta unchanged).

    The score lives on the grid (§3.2: markers are grid points), and the line-of-sight trace
    from a point exactly at a cell centre passes exactly through cell corners; a placement file
    stores x, y rounded to 0.1 mm, which moves them by ~1e-15 m and can flip those corner cases.
    :mod:`placement.visibility` now snaps every marker origin itself, so scoring needs no call
    to this any more; it stays for callers that want the snapped coordinates themselves
    (``runtime.compare.scores`` imports it).
    """
    p = np.array(poses, dtype=float).reshape(-1, 3)
    if len(p):
        r, c = site.map.world_to_cell(p[:, 0], p[:, 1])
        x, y = site.map.cell_to_world(r, c)
        p[:, 0], p[:, 1] = x, y
    return p


__all__ = [
    "CandidateParams",
    "PHASE_QUIET_S",
    "candidate_poses",
    "find_candidates",
    "grid_poses",
    "edge_poses",
    "inner_edges",
    "navigable_mask",
    "sample_uniform",
    "wall_mask",
]
