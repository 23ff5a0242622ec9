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
        wl = labels[problem.wp_cells]
        # only the edges leaving a waypoint's patch matter: keep those, then de-duplicate the
        # (patch, neighbour) pairs as one int64 code each (a 1-D sort, not np.unique(axis=0)
        # on rows, which was most of an optimizer's time on this scorer)
        at_wp = np.zeros(areas.size, bool)
        at_wp[wl] = True
        ok = problem.nbr >= 0
        nb = labels[np.where(ok, problem.nbr, 0)]
        a = np.broadcast_to(labels[:, None], nb.shape)
        edge = ok & (a != nb) & at_wp[a]
        codes = np.unique(a[edge].astype(np.int64) * areas.size + nb[edge])
        src, dst = np.divmod(codes, areas.size)
        # per waypoint patch: its area plus the areas of its distinct neighbours
        nb_area = np.bincount(src, weights=areas[dst], minlength=areas.size)
        total = int(areas[wl].sum() + nb_area[wl].sum())
        return float(total) * problem.cell_area_dm2


class MaxPatchScorer:
    name = "max-patch"

    def score(self, problem: PlacementProblem, indices: Sequence[int]) -> float:
        _, areas = label_patches(problem, indices)
        return float(areas.max() if areas.size else 0) * problem.cell_area_dm2
