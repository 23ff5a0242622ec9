"""Bump model: a bump says the robot touches a wall at its left or right front.

The Create's bumper is split at the front; a left (right) bump means contact near the bumper
point b = (x, y) + ρ·(cos(θ ± β), sin(θ ± β)), with ρ = ``robot_radius`` (0.17 m) and
β = ``bumper_angle_deg`` (35°; + for left, − for right). We weight each particle by how close
that point is to a wall:

    p(bump | s) = floor + (1 − floor) · exp(−d(b)² / (2 σ²))

where d(b) is the distance from b to the nearest non-free cell, read from a distance-transform
raster of the map (the distance from the cell centre to the nearest non-free cell centre, minus
half a cell, so roughly to the wall's surface; 0 inside walls and off the map). Both bumpers
pressed multiply both factors. ``floor`` keeps a wrong bump from annihilating every particle.
"""

from __future__ import annotations

import math

import numpy as np

from placement.occupancy import OccupancyMap
from placement.site import wall_distance

from .config import FilterConfig


class BumpModel:
    def __init__(self, occ: OccupancyMap, cfg: FilterConfig):
        self.dist = np.maximum(wall_distance(occ) - 0.5 * occ.resolution, 0.0)
        self.occ = occ
        self.rho = cfg.robot_radius
        self.beta = math.radians(cfg.bumper_angle_deg)
        self.inv2s2 = 1.0 / (2.0 * cfg.bump_sigma**2)
        self.floor = cfg.bump_floor

    def wall_distance_at(self, x, y) -> np.ndarray:
        row, col = self.occ.world_to_cell(np.asarray(x), np.asarray(y))
        row, col = np.atleast_1d(row), np.atleast_1d(col)
        ok = self.occ.in_bounds(row, col)
        d = np.zeros(row.shape)
        d[ok] = self.dist[row[ok], col[ok]]
        return d

    def likelihood(self, poses: np.ndarray, left: bool, right: bool) -> np.ndarray:
        lik = np.ones(len(poses))
        for pressed, sign in ((left, 1.0), (right, -1.0)):
            if not pressed:
                continue
            a = poses[:, 2] + sign * self.beta
            d = self.wall_distance_at(
                poses[:, 0] + self.rho * np.cos(a), poses[:, 1] + self.rho * np.sin(a)
            )
            lik *= self.floor + (1.0 - self.floor) * np.exp(-d * d * self.inv2s2)
        return lik
