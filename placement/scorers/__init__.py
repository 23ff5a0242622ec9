"""Built-in scorers (named in :data:`placement.scoring.SCORERS`, the scorers' registry)."""

from placement.scorers.count import ThesisCountScorer, compare_set_vs_count, thesis_count_scipy
from placement.scorers.neighbourhood import AdjacentScorer, MaxPatchScorer
from placement.scorers.set_scorer import SetEvaluator, SetScorer, waypoint_areas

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
