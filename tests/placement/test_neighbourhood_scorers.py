"""The ``adjacent`` scorer against a plain reading of its definition (§6.2)."""

from __future__ import annotations

import numpy as np
import pytest

from placement.hallway import generate_site
from placement.problem import PlacementProblem
from placement.scorers.neighbourhood import AdjacentScorer, label_patches


def adjacent_by_definition(problem: PlacementProblem, indices) -> float:
    """Per waypoint: its patch's area plus the area of every distinct 4-adjacent patch."""
    labels, areas = label_patches(problem, indices)
    total = 0
    for cell in problem.wp_cells:
        lw = labels[cell]
        mine = np.flatnonzero(labels == lw)
        nbrs = problem.nbr[mine].ravel()
        nbrs = nbrs[nbrs >= 0]
        others = set(labels[nbrs].tolist()) - {int(lw)}
        total += int(areas[lw]) + sum(int(areas[o]) for o in others)
    return float(total) * problem.cell_area_dm2


@pytest.fixture(scope="module")
def hall():
    site = generate_site(8)
    prob = PlacementProblem.from_site(site, 0.15, seed=8)
    rng = np.random.default_rng(2)  # waypoints everywhere, some sharing a patch
    cells = rng.choice(prob.n_cells, 30, replace=False)
    x, y = prob.occ.cell_to_world(prob.frow[cells], prob.fcol[cells])
    wps = np.vstack([site.waypoints, np.column_stack([x, y]), np.column_stack([x, y])[:3]])
    return PlacementProblem.from_map(prob.occ, wps, candidates=prob.candidates)


def test_adjacent_equals_its_definition_on_random_placements(hall):
    rng = np.random.default_rng(5)
    scorer = AdjacentScorer()
    n_cand = len(hall.candidates)
    for k in (0, 1, 3, 8, 20):
        sel = sorted(rng.choice(n_cand, k, replace=False).tolist())
        assert scorer.score(hall, sel) == pytest.approx(adjacent_by_definition(hall, sel), abs=1e-9)
