"""Fixtures of the placement tests: the straight corridor and wall markers that the EKF scorer's
tests and the measured sighting model's tests share."""

from __future__ import annotations

import math

import numpy as np
import pytest

from placement.occupancy import OccupancyMap
from placement.problem import PlacementProblem
from placement.site import MarkerModel


def _corridor_problem(candidates: np.ndarray) -> PlacementProblem:
    """A straight 20 m x 2 m corridor (0.1 m cells) walked along its middle, x = 1 .. 9 m."""
    free = np.zeros((24, 204), bool)
    free[2:22, 2:202] = True  # walls around; y in [0.2, 2.2], x in [0.2, 20.2]
    occ = OccupancyMap.from_free_mask(free, 0.1)
    route = np.array([[1.05, 1.25], [5.05, 1.25], [9.05, 1.25]])
    return PlacementProblem.from_map(occ, route, MarkerModel(), candidates=candidates)


@pytest.fixture
def corridor_problem():
    """The corridor's :class:`PlacementProblem` for given candidate poses (a factory)."""
    return _corridor_problem


@pytest.fixture
def wall() -> np.ndarray:
    """Markers on the lower wall (y = 0.25, facing +y) every 2 m, and on the upper wall."""
    return np.array(
        [[x, 0.25, math.pi / 2] for x in np.arange(1.25, 12, 2.0)]
        + [[x, 2.15, -math.pi / 2] for x in np.arange(2.25, 12, 2.0)]
    )
