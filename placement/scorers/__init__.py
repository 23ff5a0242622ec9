"""Built-in scorers; importing this package registers them (see :mod:`placement.scoring`)."""

from placement.scorers.count import ThesisCountScorer, compare_set_vs_count, thesis_count_scipy
from placement.scorers.neighbourhood import AdjacentScorer, MaxPatchScorer
from placement.scorers.set_scorer import SetEvaluator, SetScorer, waypoint_areas
from placement.scoring import register_scorer

register_scorer("set", SetScorer)
register_scorer("thesis-count", ThesisCountScorer)
register_scorer("adjacent", AdjacentScorer)
register_scorer("max-patch", MaxPatchScorer)

__all__ = [
    "AdjacentScorer",
    "MaxPatchScorer",
    "SetEvaluator",
    "SetScorer",
    "ThesisCountScorer",
    "compare_set_vs_count",
    "thesis_count_scipy",
    "waypoint_areas",
]
