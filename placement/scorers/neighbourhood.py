"""The alternative scorers of §6.2, both on set-labelled patches (dm², lower is better).

``adjacent``: per waypoint, the area of its patch plus the areas of all patches 4-adjacent to
it (so near-misses of the waypoint patch also count); summed over waypoints.

``max-patch``: the area of the largest patch of the whole free space (coverage: minimizing it
partitions the environment into small patches).  Waypoints do not enter.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from placement.patches import label_all
from placement.problem import PlacementProblem


def label_patches(problem: PlacementProblem, indices: Sequence[int]):
    """Every free cell's patch label ``(F,)`` and patch areas in cells ``(P,)``."""
    sig = problem.signatures(indices)
    mask = np.full(sig.shape[1], np.uint64(0xFFFFFFFFFFFFFFFF), np.uint64)
    return label_all(sig, mask, problem.nbr)


class AdjacentScorer:
    name = "adjacent"

    def score(self, problem: PlacementProblem, indices: Sequence[int]) -> float:
        labels, areas = label_patches(problem, indices)
        a = labels[:, None].repeat(4, axis=1)
        ok = problem.nbr >= 0
        b = np.where(ok, labels[np.where(ok, problem.nbr, 0)], -1)
        diff = ok & (a != b)
        pairs = np.unique(np.stack([a[diff], b[diff]], axis=1), axis=0)
        total = 0
        wl = labels[problem.wp_cells]
        for lw in wl:
            nb = pairs[pairs[:, 0] == lw, 1] if len(pairs) else np.zeros(0, np.int64)
            total += int(areas[lw] + areas[nb].sum())
        return float(total) * problem.cell_area_dm2


class MaxPatchScorer:
    name = "max-patch"

    def score(self, problem: PlacementProblem, indices: Sequence[int]) -> float:
        _, areas = label_patches(problem, indices)
        return float(areas.max() if areas.size else 0) * problem.cell_area_dm2
