"""Visibility grids: the discretized annulus sector of one marker, clipped by line of sight.

Thesis §3.2, fig. 3.6.  A cell belongs to the visibility grid of a marker at ``(x, y)`` facing
``theta`` when

* the cell centre lies at a distance ``d`` with ``r <= d <= R`` (metres) from the marker,
* the bearing from the marker to the cell centre is within ``alpha`` (radians) of ``theta``
  (the sector spans ``2 alpha``),
* the cell itself is free, and
* the straight segment from the marker to the cell centre crosses only free cells
  (line of sight; unknown cells block, like occupied ones).

A marker origin within 1 % of a cell of its cell centre is snapped onto it first (markers are
grid points, §3.2; see :func:`_marker_cell_units` for why positions read back from files need it).

Only free (navigable) cells are ever part of a visibility grid: the score only looks at
navigable area.  The segment is traced with an exact grid traversal (Amanatides & Woo), so a
ray that passes through a wall corner cell is blocked.  The hot loops are numba-compiled.

Units: positions in metres in the map frame, angles in radians, grids ``[row, col]`` with
row 0 at the bottom (see :mod:`placement.occupancy`).
"""

from __future__ import annotations

import math

import numpy as np

from placement.occupancy import FREE, OccupancyMap
from placement.site import MarkerModel
from plumbing.kernel_cache import njit


@njit(cache=True, inline="always")
def _wrap(a):
    while a > math.pi:
        a -= 2.0 * math.pi
    while a < -math.pi:
        a += 2.0 * math.pi
    return a


@njit(cache=True, inline="always")
def _axis(c, x0, d):
    """One axis of the grid walk from ``x0`` (in cell ``c``) along ``d``: the segment fraction
    per cell step and the fraction at the first cell border (1e30 when ``d`` is 0)."""
    if d == 0.0:
        return 1e30, 1e30
    t_step = abs(1.0 / d)
    return t_step, ((c + 1 - x0) if d > 0 else (x0 - c)) * t_step


@njit(cache=True)
def _los(free, x0, y0, x1, y1):
    """True when the segment (x0, y0)->(x1, y1) (cell units: col, row) crosses only free cells.

    The start cell is not tested (the marker sits on its own cell); the end cell is.
    """
    rows, cols = free.shape
    cx = int(math.floor(x0))
    cy = int(math.floor(y0))
    ex = int(math.floor(x1))
    ey = int(math.floor(y1))
    dx = x1 - x0
    dy = y1 - y0
    stepx = 1 if dx > 0 else -1
    stepy = 1 if dy > 0 else -1
    tdx, tmx = _axis(cx, x0, dx)
    tdy, tmy = _axis(cy, y0, dy)
    guard = abs(ex - cx) + abs(ey - cy) + 2
    while (cx != ex or cy != ey) and guard > 0:
        guard -= 1
        if tmx < tmy:
            cx += stepx
            tmx += tdx
        elif tmy < tmx:
            cy += stepy
            tmy += tdy
        else:
            # Exactly through a corner: both neighbours must be free (no squeezing between
            # two diagonal wall cells).
            if 0 <= cx + stepx < cols and 0 <= cy < rows and not free[cy, cx + stepx]:
                return False
            if 0 <= cx < cols and 0 <= cy + stepy < rows and not free[cy + stepy, cx]:
                return False
            cx += stepx
            cy += stepy
            tmx += tdx
            tmy += tdy
        if cx < 0 or cy < 0 or cx >= cols or cy >= rows:
            return False
        if not free[cy, cx]:
            return False
    return True


@njit(cache=True)
def _sector_cells(free, mx, my, theta, alpha, rmin, rmax, out_r, out_c):
    """Fill out_r/out_c with the visible cells; ``mx, my, rmin, rmax`` in cell units."""
    rows, cols = free.shape
    r0 = max(0, int(math.floor(my - rmax)) - 1)
    r1 = min(rows - 1, int(math.floor(my + rmax)) + 1)
    c0 = max(0, int(math.floor(mx - rmax)) - 1)
    c1 = min(cols - 1, int(math.floor(mx + rmax)) + 1)
    n = 0
    rmin2 = rmin * rmin
    rmax2 = rmax * rmax
    full = alpha >= math.pi - 1e-12
    for r in range(r0, r1 + 1):
        py = r + 0.5
        for c in range(c0, c1 + 1):
            if not free[r, c]:
                continue
            px = c + 0.5
            ddx = px - mx
            ddy = py - my
            d2 = ddx * ddx + ddy * ddy
            if d2 < rmin2 * (1 - 1e-12) or d2 > rmax2 * (1 + 1e-12) or d2 == 0.0:
                continue
            if not full and abs(_wrap(math.atan2(ddy, ddx) - theta)) > alpha + 1e-12:
                continue
            if _los(free, mx, my, px, py):
                out_r[n] = r
                out_c[n] = c
                n += 1
    return n


@njit(cache=True)
def _batch(free, mxs, mys, thetas, alpha, rmin, rmax, cap):
    """All candidates at once: CSR (indptr, rows, cols)."""
    m = mxs.shape[0]
    indptr = np.zeros(m + 1, np.int64)
    buf_r = np.empty(cap, np.int32)
    buf_c = np.empty(cap, np.int32)
    # start from the sector's own size (alpha * R^2 cells each) and grow when needed, rather
    # than reserving the whole bounding square per pose
    est = int(alpha * rmax * rmax * 1.2) + 16
    all_r = np.empty(min(cap, est) * max(1, m) + cap, np.int32)
    all_c = np.empty(all_r.shape[0], np.int32)
    pos = 0
    for i in range(m):
        n = _sector_cells(free, mxs[i], mys[i], thetas[i], alpha, rmin, rmax, buf_r, buf_c)
        if pos + n > all_r.shape[0]:
            grow = max(all_r.shape[0] * 2, pos + n)
            nr = np.empty(grow, np.int32)
            nc = np.empty(grow, np.int32)
            nr[:pos] = all_r[:pos]
            nc[:pos] = all_c[:pos]
            all_r = nr
            all_c = nc
        all_r[pos : pos + n] = buf_r[:n]
        all_c[pos : pos + n] = buf_c[:n]
        pos += n
        indptr[i + 1] = pos
    return indptr, all_r[:pos].copy(), all_c[:pos].copy()


# A marker this close to its cell centre (in cells) is put exactly on it.  Placement YAML keeps
# 0.1 mm, so a saved cell centre comes back at most 0.05 mm off: 0.005 cells at 1 cm cells.
SNAP_CELLS = 0.01


def _marker_cell_units(occ: OccupancyMap, x, y):
    """The marker origin in cell units (col, row); snapped to its cell centre when within
    :data:`SNAP_CELLS` of it.  Works on scalars and arrays alike.

    Optimizers place markers on cell centres (markers are grid points, §3.2).  A position that
    went through a file comes back ~1e-15 m beside the centre, and the line-of-sight trace then
    starts beside it: a ray through a wall corner falls on one side or the other and the saved
    placement scores differently from what the optimizer scored.  Snapping here, where the trace
    starts, makes every caller (score, render, runtime) agree.  Positions further from a centre
    are real off-centre markers (the runtime's are measured on the floor) and are kept as they
    are, so their sector stays where the marker is.
    """
    mx = (np.asarray(x, dtype=np.float64) - occ.origin[0]) / occ.resolution
    my = (np.asarray(y, dtype=np.float64) - occ.origin[1]) / occ.resolution
    cx, cy = np.floor(mx) + 0.5, np.floor(my) + 0.5
    near = (np.abs(mx - cx) <= SNAP_CELLS) & (np.abs(my - cy) <= SNAP_CELLS)
    mx, my = np.where(near, cx, mx), np.where(near, cy, my)
    if mx.ndim == 0:
        return float(mx), float(my)
    return np.ascontiguousarray(mx), np.ascontiguousarray(my)


def _capacity(model: MarkerModel, res: float) -> int:
    rc = model.R / res + 2
    return int(math.ceil((2 * rc + 3) ** 2))


def visibility_cells(
    occ: OccupancyMap, x: float, y: float, theta: float, model: MarkerModel
) -> tuple[np.ndarray, np.ndarray]:
    """Sparse visibility grid: ``(rows, cols)`` int32 arrays of the visible free cells.

    ``x, y`` in metres (map frame), ``theta`` = facing direction in radians.
    """
    free = np.ascontiguousarray(occ.state == FREE)
    return _visibility_cells_free(free, occ, x, y, theta, model)


def _sector_in_cells(occ: OccupancyMap, x, y, theta, model) -> tuple:
    """The kernels' sector arguments: marker origin (col, row), heading, half-angle and the
    annulus radii, in cell units.  ``theta`` stays an array for a batch of poses."""
    mx, my = _marker_cell_units(occ, x, y)
    heading = float(theta) if np.ndim(theta) == 0 else theta
    res = occ.resolution
    return mx, my, heading, float(model.alpha), model.r / res, model.R / res


def _visibility_cells_free(free, occ, x, y, theta, model):
    cap = _capacity(model, occ.resolution)
    out_r = np.empty(cap, np.int32)
    out_c = np.empty(cap, np.int32)
    n = _sector_cells(free, *_sector_in_cells(occ, x, y, theta, model), out_r, out_c)
    return out_r[:n].copy(), out_c[:n].copy()


def visibility_grid(
    occ: OccupancyMap, x: float, y: float, theta: float, model: MarkerModel
) -> np.ndarray:
    """Dense visibility grid: bool ``(rows, cols)``, True on the free cells the marker sees.

    ``x, y`` in metres (map frame), ``theta`` = the marker's facing direction in radians
    (the wall's outward normal), ``model`` gives α (rad), r and R (m).
    """
    rr, cc = visibility_cells(occ, x, y, theta, model)
    grid = np.zeros(occ.shape, dtype=bool)
    grid[rr, cc] = True
    return grid


def expand_cells(shape: tuple[int, int], rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
    """Turn a sparse visibility grid into a dense bool array of ``shape``."""
    grid = np.zeros(shape, dtype=bool)
    grid[rows, cols] = True
    return grid


def visibility_batch(
    occ: OccupancyMap, poses: np.ndarray, model: MarkerModel, free: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Visibility grids of many poses ``(N, 3)`` as CSR: ``(indptr, rows, cols)``.

    Cells of pose ``i`` are ``rows[indptr[i]:indptr[i+1]]``, ``cols[...]``.
    """
    poses = np.asarray(poses, dtype=np.float64).reshape(-1, 3)
    if free is None:
        free = occ.state == FREE
    free = np.ascontiguousarray(free, dtype=np.bool_)
    theta = np.ascontiguousarray(poses[:, 2])
    sector = _sector_in_cells(occ, poses[:, 0], poses[:, 1], theta, model)
    return _batch(free, *sector, _capacity(model, occ.resolution))


@njit(cache=True)
def _points_visible(free, mx, my, theta, alpha, rmin, rmax, px, py):
    n = px.shape[0]
    out = np.zeros(n, np.bool_)
    rows, cols = free.shape
    full = alpha >= math.pi - 1e-12
    for i in range(n):
        dx = px[i] - mx
        dy = py[i] - my
        d2 = dx * dx + dy * dy
        if d2 < rmin * rmin * (1 - 1e-12) or d2 > rmax * rmax * (1 + 1e-12) or d2 == 0.0:
            continue
        if not full and abs(_wrap(math.atan2(dy, dx) - theta)) > alpha + 1e-12:
            continue
        c = int(math.floor(px[i]))
        r = int(math.floor(py[i]))
        if r < 0 or c < 0 or r >= rows or c >= cols or not free[r, c]:
            continue
        out[i] = _los(free, mx, my, px[i], py[i])
    return out


def visible_mask_for_points(
    occ: OccupancyMap,
    x: float,
    y: float,
    theta: float,
    model: MarkerModel,
    px: np.ndarray,
    py: np.ndarray,
    free: np.ndarray | None = None,
) -> np.ndarray:
    """For continuous points ``(px, py)`` (metres), whether the marker at ``(x, y, theta)`` sees
    them: same annulus-sector test as :func:`visibility_grid` but on the exact point positions,
    with the line of sight traced on the grid.  Returns a bool array shaped like ``px``.

    Pass a precomputed ``free`` mask (``occ.state == FREE``) when calling in a loop.
    """
    px = np.asarray(px, dtype=np.float64)
    py = np.asarray(py, dtype=np.float64)
    shape = px.shape
    if free is None:
        free = occ.state == FREE
    free = np.ascontiguousarray(free, dtype=np.bool_)
    qx = (px.ravel() - occ.origin[0]) / occ.resolution
    qy = (py.ravel() - occ.origin[1]) / occ.resolution
    out = _points_visible(
        free,
        *_sector_in_cells(occ, x, y, theta, model),
        np.ascontiguousarray(qx),
        np.ascontiguousarray(qy),
    )
    return out.reshape(shape)


__all__ = [
    "expand_cells",
    "visibility_batch",
    "visibility_cells",
    "visibility_grid",
    "visible_mask_for_points",
]
