"""Every scorer's value for a placement (lower is better for all of them).

The patch scorers (``set`` = the thesis's g', ``thesis-count``, ``adjacent``, ``max-patch``)
score the placement's own markers: the candidates of the :class:`PlacementProblem` are the
markers' poses (snapped to their cells as ``robot-place`` does), all selected.  A placement
with no markers is scored as the empty selection.  ``sim`` is the simulation scorer
(:mod:`runtime.simscore`) with the given number of runs; it is skipped when ``sim_runs`` is 0.
"""

from __future__ import annotations

import math

import numpy as np

CHEAP_SCORERS = ("set", "thesis-count", "adjacent", "max-patch")


def patch_scores(placement, scorers=CHEAP_SCORERS) -> dict[str, float]:
    from placement.candidates import grid_poses
    from placement.problem import PlacementProblem
    from placement.scoring import get_scorer

    site = placement.site
    poses = np.array([(m.x, m.y, m.theta) for m in placement.markers], float).reshape(-1, 3)
    idx = list(range(len(poses)))
    if len(poses) == 0:  # the problem needs one candidate; select none of them
        poses = np.array([[site.start[0], site.start[1], 0.0]])
    prob = PlacementProblem.from_site(site, candidates=grid_poses(site, poses))
    return {s: float(get_scorer(s).score(prob, idx)) for s in scorers}


def sim_score(placement, runs: int, seed: int = 0, workers: int | None = None, scorer=None):
    """(score, summary) of the simulation scorer; reuses ``scorer`` when given."""
    from runtime.simscore import SimScorer

    own = scorer is None
    sc = scorer or SimScorer(runs=runs, seed=seed, workers=workers)
    try:
        _, summary = sc.evaluate_markers(placement.site, placement.markers, runs=runs, seed=seed)
    finally:
        if own:
            sc.close()
    v = summary["score"]
    return (float(v) if math.isfinite(v) else float("inf")), summary
