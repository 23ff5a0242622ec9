"""``thesis-count``: patches labelled by the NUMBER of overlapping visibility grids.

The thesis (§3.2) labels "each unique overlap" count with a black-and-white labelling
algorithm, so two adjacent regions seen by different marker sets of the same size merge into
one patch.  That is not the patch definition it states (same *set*), but it is what produced
Tables 4.1–4.2, so it is kept for reproduction.

* :class:`ThesisCountScorer` — numba flood from each waypoint over equal counts (fast).
* :func:`thesis_count_scipy` — the thesis-faithful evaluation: for every distinct count, label
  ``count == v`` over the whole grid with ``scipy.ndimage.label`` (4-connectivity) and look up
  the waypoint's label.  It is the baseline of ``robot-place bench``.
* :func:`compare_set_vs_count` — which waypoints get a different f' under the two labellings.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy import ndimage as ndi

from placement.patches import flood_waypoints, full_mask
from placement.problem import PlacementProblem


def count_waypoint_cells(problem: PlacementProblem, indices: Sequence[int]) -> np.ndarray:
    """f'(w) per waypoint in cells, patches = connected equal-count regions."""
    counts = problem.overlap_counts(indices).astype(np.uint64).reshape(-1, 1)
    cell_patch = np.full(problem.n_cells, -1, np.int32)
    stack = np.empty(max(1, problem.n_cells), np.int32)
    areas, wp_patch, _ = flood_waypoints(
        counts, full_mask(1), problem.nbr, problem.wp_cells, cell_patch, stack
    )
    return areas[wp_patch]


def thesis_count_scipy(problem: PlacementProblem, indices: Sequence[int]) -> float:
    """The thesis-faithful g' (dm²): ``scipy.ndimage.label`` once per distinct overlap count."""
    counts = problem.overlap_counts(indices)
    grid = np.full(problem.occ.shape, -1, np.int64)
    grid[problem.frow, problem.fcol] = counts
    wr, wc = problem.frow[problem.wp_cells], problem.fcol[problem.wp_cells]
    total = 0
    for v in np.unique(counts):
        lab, _ = ndi.label(grid == v)
        sizes = np.bincount(lab.ravel())
        here = grid[wr, wc] == v
        total += int(sizes[lab[wr[here], wc[here]]].sum())
    return float(total) * problem.cell_area_dm2


class ThesisCountScorer:
    name = "thesis-count"

    def score(self, problem: PlacementProblem, indices: Sequence[int]) -> float:
        return float(count_waypoint_cells(problem, indices).sum()) * problem.cell_area_dm2


def compare_set_vs_count(problem: PlacementProblem, indices: Sequence[int]) -> list[dict]:
    """Waypoints whose f' differs between ``set`` and ``thesis-count`` labelling.

    Returns one dict per differing waypoint: ``waypoint`` (index), ``x``, ``y`` (m),
    ``set_dm2``, ``count_dm2``.  The count patch always contains the set patch, so
    ``count_dm2 >= set_dm2``.
    """
    from placement.scorers.set_scorer import waypoint_areas

    s = waypoint_areas(problem, indices)
    c = count_waypoint_cells(problem, indices).astype(np.float64) * problem.cell_area_dm2
    out = []
    for i in np.flatnonzero(~np.isclose(s, c)):
        x, y = problem.waypoints[i]
        out.append(
            {
                "waypoint": int(i),
                "x": float(x),
                "y": float(y),
                "set_dm2": float(s[i]),
                "count_dm2": float(c[i]),
            }
        )
    return out
