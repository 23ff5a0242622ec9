"""Initial particle sets: Gaussian around the start pose, or uniform over free space."""

from __future__ import annotations

import math

import numpy as np

from placement.occupancy import OccupancyMap


class FreeSpaceSampler:
    """Uniform poses over the free cells (uniform inside each cell, θ uniform)."""

    def __init__(self, occ: OccupancyMap):
        self.occ = occ
        rows, cols = np.nonzero(occ.free)
        if rows.size == 0:
            raise ValueError("the map has no free cell to sample from")
        self.rows, self.cols = rows, cols

    def sample(self, n: int, rng: np.random.Generator) -> np.ndarray:
        k = rng.integers(0, self.rows.size, n)
        res = self.occ.resolution
        out = np.empty((n, 3))
        out[:, 0] = self.occ.origin[0] + (self.cols[k] + rng.random(n)) * res
        out[:, 1] = self.occ.origin[1] + (self.rows[k] + rng.random(n)) * res
        out[:, 2] = rng.uniform(-math.pi, math.pi, n)
        return out


def gaussian_poses(pose, cov, n: int, rng: np.random.Generator) -> np.ndarray:
    out = rng.multivariate_normal(np.asarray(pose, float), cov, size=n, method="eigh")
    out[:, 2] = (out[:, 2] + math.pi) % (2 * math.pi) - math.pi
    return out
