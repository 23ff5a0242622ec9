"""Candidate poses: inner edges, outward normals, uniform sampling, real (noisy) maps."""

from __future__ import annotations

import math

import numpy as np
import pytest

from placement.bundled_maps import bundled_maps
from placement.candidates import candidate_poses, edge_poses, inner_edges
from placement.occupancy import FREE, OCCUPIED, UNKNOWN, OccupancyMap
from placement.optimizers import optimize
from placement.problem import PlacementProblem, resample_map
from placement.routes import corridor_route
from placement.site import wall_distance
from plumbing.errors import InputError

MAPS = bundled_maps()


def _room():
    free = np.zeros((40, 60), bool)
    free[2:-2, 2:-2] = True
    return OccupancyMap.from_free_mask(free, 0.1)


def test_inner_edges_are_the_thesis_erosion_difference():
    free = np.zeros((10, 12), bool)
    free[2:8, 2:10] = True
    g = inner_edges(free)
    ring = free.copy()
    ring[3:7, 3:9] = False
    assert np.array_equal(g, ring)


def test_room_candidates_sit_on_the_edge_and_face_inward():
    occ = _room()
    poses = edge_poses(occ)
    r, c = occ.world_to_cell(poses[:, 0], poses[:, 1])
    edge = inner_edges(occ.free)
    assert edge[r, c].all()
    # the four walls: facing +y on the bottom edge, -y top, +x left, -x right
    bottom = (r == 2) & (c > 4) & (c < 55)
    assert np.allclose(poses[bottom, 2], math.pi / 2, atol=1e-6)
    top = (r == 37) & (c > 4) & (c < 55)
    assert np.allclose(poses[top, 2], -math.pi / 2, atol=1e-6)
    left = (c == 2) & (r > 4) & (r < 35)
    assert np.allclose(poses[left, 2], 0.0, atol=1e-6)
    # contour order: consecutive candidates are neighbours along the wall
    steps = np.hypot(np.diff(r), np.diff(c))
    assert np.median(steps) <= 1.5


def test_uniform_sampling_fraction_spacing_and_seed():
    occ = _room()
    allp = edge_poses(occ)
    s = candidate_poses(occ, 0.15, seed=3)
    assert len(s) == round(0.15 * len(allp))
    assert np.array_equal(s, candidate_poses(occ, 0.15, seed=3))
    assert not np.array_equal(s, candidate_poses(occ, 0.15, seed=4))
    idx = [int(np.flatnonzero((allp == p).all(axis=1))[0]) for p in s]
    gaps = np.diff(idx)
    assert gaps.min() >= 6 and gaps.max() <= 7  # every 1/0.15 = 6.67th along the walls
    with pytest.raises(InputError):
        candidate_poses(occ, 0.0)
    with pytest.raises(InputError):
        candidate_poses(occ, 1.5)


def test_specks_streaks_and_frontiers_give_no_candidates():
    state = np.full((60, 80), OCCUPIED, np.uint8)
    state[5:55, 5:45] = FREE  # a room
    state[5:55, 45:75] = UNKNOWN  # unexplored beyond an open side
    state[30, 20] = OCCUPIED  # a speck in the room
    state[29:31, 45:70] = FREE  # a 2-cell laser streak into the unknown
    occ = OccupancyMap(state, 0.05, (0.0, 0.0))
    poses = edge_poses(occ)
    r, c = occ.world_to_cell(poses[:, 0], poses[:, 1])
    near_speck = np.hypot(r - 30, c - 20) < 4
    assert not near_speck.any()
    # neither the frontier (away from the two real walls it meets) nor the streak
    assert not ((c >= 44) & (r > 8) & (r < 51)).any()
    assert len(poses) > 50


@pytest.mark.parametrize("path", MAPS, ids=[p.stem for p in MAPS])
def test_every_shared_map_candidates_on_walls_and_small_gh(path):
    occ = OccupancyMap.load(path)
    poses = candidate_poses(occ, 0.02, seed=0)
    assert len(poses) >= 20
    dist = wall_distance(occ)
    r, c = occ.world_to_cell(poses[:, 0], poses[:, 1])
    assert occ.free[r, c].all()
    assert (dist[r, c] <= 0.25 + occ.resolution).all()
    # the occupied cells really make a wall near each candidate (not a speck)
    ahead = occ.is_free_xy(
        poses[:, 0] + (2 * occ.resolution + 0.05) * np.cos(poses[:, 2]),
        poses[:, 1] + (2 * occ.resolution + 0.05) * np.sin(poses[:, 2]),
    )
    assert ahead.all()
    coarse = resample_map(occ, 0.1)
    route = corridor_route(coarse, 8)
    prob = PlacementProblem.from_map(coarse, route, sample_fraction=0.01, seed=0)
    res = optimize(prob, "gh", 3)
    assert len(res.indices) == 3
    assert res.score < optimize(prob, "gh", 1).score
