"""Visibility grids: annulus-sector geometry, line of sight, units."""

from __future__ import annotations

import math

import numpy as np

from placement.occupancy import OccupancyMap
from placement.site import MarkerModel
from placement.visibility import (
    visibility_batch,
    visibility_cells,
    visibility_grid,
    visible_mask_for_points,
)


def _room(rows, cols, res=0.1):
    free = np.zeros((rows, cols), bool)
    free[1:-1, 1:-1] = True
    return OccupancyMap.from_free_mask(free, res)


def test_sector_geometry_and_area_in_open_room():
    occ = _room(120, 120)
    model = MarkerModel()  # alpha 30 deg, r 0.7, R 4.5
    x, y, theta = 6.0, 6.0, math.radians(20)
    grid = visibility_grid(occ, x, y, theta, model)
    rows, cols = np.nonzero(grid)
    cx, cy = occ.cell_to_world(rows, cols)
    d = np.hypot(cx - x, cy - y)
    ang = np.angle(np.exp(1j * (np.arctan2(cy - y, cx - x) - theta)))
    assert d.min() >= model.r - 1e-9 and d.max() <= model.R + 1e-9
    assert np.abs(ang).max() <= model.alpha + 1e-9
    # discretized area close to the continuous sector area alpha (R^2 - r^2)
    area = grid.sum() * occ.resolution**2
    assert abs(area - model.sector_area) / model.sector_area < 0.03
    # and every cell that passes the geometric test is in (no obstacles here)
    fr, fc = np.nonzero(occ.free)
    fx, fy = occ.cell_to_world(fr, fc)
    fd = np.hypot(fx - x, fy - y)
    fa = np.abs(np.angle(np.exp(1j * (np.arctan2(fy - y, fx - x) - theta))))
    expect = (fd >= model.r) & (fd <= model.R) & (fa <= model.alpha)
    assert expect.sum() == grid.sum()


def test_wall_blocks_line_of_sight():
    free = np.zeros((80, 80), bool)
    free[1:-1, 1:-1] = True
    free[20:60, 40] = False  # a wall at x = 4.0..4.1 m
    occ = OccupancyMap.from_free_mask(free, 0.1)
    model = MarkerModel(alpha=math.radians(30))
    grid = visibility_grid(occ, 2.05, 4.05, 0.0, model)
    # cells straight behind the wall are hidden, cells before it are seen
    assert grid[40, 30] and grid[40, 38]
    assert not grid[40, 42:65].any()
    assert not grid[~occ.free].any()  # only free cells are part of a visibility grid


def test_units_same_area_at_two_resolutions():
    model = MarkerModel()
    a = visibility_grid(_room(100, 100, 0.1), 5.0, 5.0, 1.0, model).sum() * 0.01
    b = visibility_grid(_room(200, 200, 0.05), 5.0, 5.0, 1.0, model).sum() * 0.0025
    assert abs(a - b) / b < 0.03


def test_points_agree_with_grid_at_cell_centres_and_batch_agrees():
    free = np.zeros((70, 70), bool)
    free[1:-1, 1:-1] = True
    free[30:34, 20:50] = False
    occ = OccupancyMap.from_free_mask(free, 0.1)
    model = MarkerModel()
    pose = (3.05, 1.05, math.pi / 2)
    grid = visibility_grid(occ, *pose, model)
    rr, cc = np.mgrid[0:70, 0:70]
    px, py = occ.cell_to_world(rr, cc)
    pts = visible_mask_for_points(occ, *pose, model, px, py)
    assert np.array_equal(pts, grid)
    ip, br, bc = visibility_batch(occ, np.array([pose, (1.05, 3.05, 0.0)]), model)
    r1, c1 = visibility_cells(occ, *pose, model)
    assert np.array_equal(br[ip[0] : ip[1]], r1) and np.array_equal(bc[ip[0] : ip[1]], c1)
    assert ip[2] - ip[1] > 0
