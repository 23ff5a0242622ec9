"""Scorers: how good a selection of candidate poses is (lower is better), and their registry.

A scorer is any object with ``name: str`` and ``score(problem, indices) -> float`` (dm², or the
scorer's own unit; lower is better).  It may also offer ``evaluator(problem)`` returning an
:class:`Evaluator` for fast one-marker changes; optimizers use that when present and otherwise
wrap ``score`` in :class:`GenericEvaluator`.

Built-in scorers (:mod:`placement.scorers`):

``set`` (default)
    g' of eq. 3.15 with patches labelled by the *set* of markers that see them (§3.2's own
    definition).  Incremental.
``thesis-count``
    g' with patches labelled by the *number* of overlapping grids, as the thesis's
    implementation did (merges different sets with the same count).  See
    :func:`placement.scorers.count.compare_set_vs_count` for where the two differ.
``adjacent``
    §6.2: per waypoint, its patch plus all patches adjacent to it.
``max-patch``
    §6.2: the area of the largest patch anywhere (coverage).

Plugins: a distribution can register more scorers through the entry-point group
``rctag_robot.scorers``; each entry point names a factory ``f(**opts) -> Scorer``.  The
registry (:class:`plumbing.registry.Registry`, the one mechanism of every extension point)
loads them by name on first use, so ``placement`` never imports the package that provides them
(e.g. a simulation scorer living in ``runtime``); one that fails to load is named in one
warning line, and asking for it gives one error line that says why.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

from plumbing.registry import Registry

if TYPE_CHECKING:
    from placement.problem import PlacementProblem

ENTRY_POINT_GROUP = "rctag_robot.scorers"
DEFAULT_SCORER = "set"


@runtime_checkable
class Scorer(Protocol):
    name: str

    def score(self, problem: PlacementProblem, indices: Sequence[int]) -> float: ...


class Evaluator(Protocol):
    """Fast evaluation of "a base selection plus one more candidate"."""

    def full(self, indices: Sequence[int]) -> float: ...

    def make_base(self, indices: Sequence[int]) -> Any: ...

    def add_to(self, base: Any, j: int) -> float: ...


class GenericEvaluator:
    """An :class:`Evaluator` for scorers that only have ``score``."""

    def __init__(self, scorer: Scorer, problem: PlacementProblem) -> None:
        self.scorer = scorer
        self.problem = problem

    def full(self, indices: Sequence[int]) -> float:
        return float(self.scorer.score(self.problem, list(indices)))

    def make_base(self, indices: Sequence[int]) -> list[int]:
        return [int(i) for i in indices]

    def add_to(self, base: list[int], j: int) -> float:
        return float(self.scorer.score(self.problem, [*base, int(j)]))


def evaluator_for(scorer: Scorer, problem: PlacementProblem) -> Evaluator:
    make = getattr(scorer, "evaluator", None)
    return make(problem) if callable(make) else GenericEvaluator(scorer, problem)


# The built-ins, then the plug-ins of the entry-point group (plumbing.registry).
SCORERS: Registry[Callable[..., Scorer]] = Registry(
    ENTRY_POINT_GROUP,
    "scorer",
    {
        "set": "placement.scorers.set_scorer:SetScorer",
        "thesis-count": "placement.scorers.count:ThesisCountScorer",
        "adjacent": "placement.scorers.neighbourhood:AdjacentScorer",
        "max-patch": "placement.scorers.neighbourhood:MaxPatchScorer",
    },
)


def register_scorer(name: str, factory: Callable[..., Scorer]) -> None:
    """Register ``factory(**opts) -> Scorer`` under ``name`` in this process (replaces an
    existing one); a distribution declares an entry point instead."""
    SCORERS.register(name, factory)


def available_scorers() -> list[str]:
    """Names of all registered scorers (built-ins and plugins), sorted.  One that failed to load
    is not among them (its warning line named it; :func:`get_scorer` says why)."""
    return sorted(SCORERS.names())


def get_scorer(name: str | Scorer = DEFAULT_SCORER, **opts: Any) -> Scorer:
    """The scorer registered as ``name`` (a Scorer instance passes through).

    Raises :class:`InputError` naming the known scorers for an unknown name, or the reason for
    a plug-in that failed to load.
    """
    if not isinstance(name, str):
        return name
    return SCORERS.get(name, field="scorer")(**opts)


def score(problem: PlacementProblem, indices: Sequence[int], scorer: str = DEFAULT_SCORER) -> float:
    """Convenience: ``get_scorer(scorer).score(problem, indices)``."""
    return float(get_scorer(scorer).score(problem, indices))


__all__ = [
    "DEFAULT_SCORER",
    "ENTRY_POINT_GROUP",
    "Evaluator",
    "GenericEvaluator",
    "SCORERS",
    "Scorer",
    "available_scorers",
    "evaluator_for",
    "get_scorer",
    "register_scorer",
    "score",
]
