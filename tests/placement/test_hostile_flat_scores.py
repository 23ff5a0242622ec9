"""A flat (all-equal) objective: the optimizers' "strictly better" rules are pinned down.

The thesis pseudocode compares with ``>`` where the score is minimized; the code reads the
intent as "accept strictly lower scores only" (docstrings of hc.py and cd.py).  On ties the
mutation ``<`` -> ``<=`` changes nothing on ordinary maps, so these tests use a scorer that
returns the same value for every placement: HC must then stall and restart, CD must keep its
random start.  (Both mutations survived the rest of the suite.)
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from placement.occupancy import OccupancyMap
from placement.optimizers import optimize
from placement.problem import PlacementProblem
from placement.site import MarkerModel


class FlatScorer:
    name = "flat"

    def score(self, problem, indices) -> float:
        return 7.0


@pytest.fixture(scope="module")
def hall():
    free = np.zeros((12, 50), bool)
    free[2:10, 2:48] = True
    occ = OccupancyMap.from_free_mask(free, 0.1)
    wps = np.array([[0.5, 0.6], [2.5, 0.6], [4.5, 0.6]])
    prob = PlacementProblem.from_map(
        occ, wps, MarkerModel(alpha=math.radians(40), r=0.2, R=1.2), sample_fraction=0.2, seed=0
    )
    assert prob.n_candidates >= 8
    return prob


def _start(prob, k, seed):
    rng = np.random.default_rng(seed)
    return sorted(int(i) for i in rng.choice(prob.n_candidates, k, replace=False))


@pytest.mark.parametrize("seed", [0, 1])
def test_cd_keeps_its_start_when_nothing_is_strictly_better(hall, seed):
    res = optimize(hall, "cd", 3, seed=seed, scorer=FlatScorer())
    assert res.indices == _start(hall, 3, seed) and res.score == 7.0


def test_hc_on_a_plateau_stalls_and_restarts(hall):
    res = optimize(hall, "hc", 3, seed=0, scorer=FlatScorer())
    assert res.indices == _start(hall, 3, 0)  # a restart's equal score does not replace it
    assert res.stats["restarts"] >= 1  # equal swaps were refused, so no_change ran out
