"""The five placement optimizers of thesis §4.1 (Algorithms 3–6 and uniform placement).

Entry point :func:`optimize`.  Every optimizer **minimizes** the scorer (lower is better) and
is seeded and reproducible: the same problem, ``k``, ``seed`` and parameters give the same
result.  The budget is the thesis's ``k(N−k)`` evaluations (``N`` candidates) for HC, SA and
CD; GH needs ``Σ_{t<k}(N−t)``; UP needs ``ceil(N/k)``.

Thesis slips common to Algorithms 3–6 (implemented as intended, not as printed):

* the pseudocode accepts a neighbour when ``u_i > u_c`` and keeps the global best when
  ``u_c > u_g``, while the text minimizes the score — we accept strictly lower scores;
* "Pick N random poses" (Alg. 3 line 11) must be k;
* see each module for the algorithm-specific ones.

Evaluations go through the scorer's incremental evaluator when it has one (the ``set`` scorer
does): GH and CD prepare a *base* selection once and evaluate "base plus one candidate"
cheaply (batched in one numba call per round); HC and SA evaluate one-marker swaps of the
current placement by re-flooding only the waypoint patches the moved marker touches.
"""

from __future__ import annotations

import inspect
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from placement.algorithms import ALGORITHMS, ENTRY_POINT_GROUP, OPTIMIZERS, algorithms
from placement.problem import PlacementProblem
from placement.scoring import DEFAULT_SCORER, Scorer, evaluator_for, get_scorer
from plumbing.errors import InputError

Progress = Callable[[int, int], None]
# What every algorithm's ``run(job, **params)`` returns: the chosen candidate indices, its
# parameters and statistics, and the Run that counted them.
RunResult = tuple[list[int], dict[str, Any], "Run"]


@dataclass
class OptimizeResult:
    """What an optimizer found.  ``indices`` are candidate indices (sorted); ``score`` in the
    scorer's unit (dm² for the built-ins); ``seconds`` wall time of the search; ``params`` the
    algorithm's parameters with defaults filled in (enough to rerun it); ``stats`` what the
    run reports about itself (restarts, accepted worse moves, best shift, ...)."""

    indices: list[int]
    score: float
    evaluations: int
    seconds: float
    algorithm: str
    params: dict = field(default_factory=dict)
    seed: int = 0
    scorer: str = DEFAULT_SCORER
    stats: dict = field(default_factory=dict)

    def poses(self, problem: PlacementProblem) -> np.ndarray:
        return problem.candidates[self.indices]


class Run:
    """Evaluation bookkeeping shared by the optimizers (counts, progress, slot-base cache)."""

    def __init__(
        self,
        problem: PlacementProblem,
        scorer: Scorer,
        budget: int,
        progress,
    ):
        self.problem = problem
        # Any: the optional fast paths (add_many, swap_*) are looked up on it by name
        self.ev: Any = evaluator_for(scorer, problem)
        self.evaluations = 0
        self.budget = max(1, int(budget))
        self.progress = progress
        self._tick = max(1, self.budget // 200)
        self._cur: list[int] = []
        self._native = False

    def _count(self) -> None:
        self.evaluations += 1
        if self.progress is not None and self.evaluations % self._tick == 0:
            self.progress(min(self.evaluations, self.budget), self.budget)

    def full(self, sel) -> float:
        self._count()
        return self.ev.full([int(i) for i in sel])

    def base(self, sel) -> Any:
        return self.ev.make_base([int(i) for i in sel])

    def add(self, base, j: int) -> float:
        self._count()
        return self.ev.add_to(base, int(j))

    def add_many(self, base, js) -> np.ndarray:
        """Scores of base ∪ {j} for every j (batched when the evaluator can)."""
        js = [int(j) for j in js]
        many = getattr(self.ev, "add_many", None)
        if many is None:
            return np.array([self.add(base, j) for j in js], dtype=np.float64)
        out = many(base, js)
        for _ in js:
            self._count()
        return out

    # One-marker swaps of a current placement (HC, SA).  With the ``set`` scorer only the
    # waypoint patches that the moved marker's old or new grid touches are re-flooded.
    def swap_begin(self, current: list[int]) -> float:
        """Make ``current`` the placement to swap from; evaluates it (one evaluation)."""
        self._count()
        self._cur = [int(i) for i in current]
        begin = getattr(self.ev, "swap_begin", None)
        self._native = callable(begin)
        if callable(begin):
            return float(begin(self._cur))
        return self.ev.full(self._cur)

    def swap_try(self, slot: int, j: int) -> float:
        self._count()
        if self._native:
            return float(self.ev.swap_try(slot, int(j)))
        trial = list(self._cur)
        trial[slot] = int(j)
        return self.ev.full(trial)

    def swap_commit(self, accept: bool, slot: int, j: int) -> None:
        if self._native:
            self.ev.swap_commit(accept)
        if accept:
            self._cur[slot] = int(j)

    def done(self) -> None:
        if self.progress is not None:
            self.progress(self.budget, self.budget)


@dataclass(frozen=True)
class Job:
    """What every optimizer is asked (its ``run(job, **params)``): choose ``k`` of the
    problem's candidates, minimizing ``scorer``, seeded by ``seed``; ``progress(done, total)``
    is called now and then through the :class:`Run` that :meth:`counter` makes."""

    problem: PlacementProblem
    k: int
    seed: int
    scorer: Scorer
    progress: Progress | None = None

    @property
    def n(self) -> int:
        """The number of candidate poses."""
        return self.problem.n_candidates

    def rng(self) -> np.random.Generator:
        return np.random.default_rng(self.seed)

    def counter(self, budget: int) -> Run:
        """The evaluation bookkeeping of this job, for a run of about ``budget`` evaluations."""
        return Run(self.problem, self.scorer, budget, self.progress)


def random_selection(rng: np.random.Generator, n: int, k: int) -> list[int]:
    """``k`` distinct uniform random indices in 0..n-1 (a random start placement)."""
    return [int(i) for i in rng.choice(n, k, replace=False)]


def random_other(rng: np.random.Generator, n: int, taken: set[int]) -> int:
    """A uniform random index in 0..n-1 not in ``taken`` (rejection; len(taken) < n)."""
    while True:
        y = int(rng.integers(n))
        if y not in taken:
            return y


def budget(k: int, n: int) -> int:
    """The thesis's evaluation budget k(N−k)."""
    return k * (n - k)


def optimize(
    problem: PlacementProblem,
    algorithm: str,
    k: int,
    seed: int = 0,
    scorer: str | Scorer = DEFAULT_SCORER,
    progress: Progress | None = None,
    **params: Any,
) -> OptimizeResult:
    """Choose ``k`` of the problem's candidates with ``algorithm`` (up|hc|sa|cd|gh or a
    plug-in of :data:`placement.algorithms.OPTIMIZERS`).

    ``progress(done, total)`` is called now and then with evaluation counts.  ``params`` go to
    the algorithm (see its module).  Raises :class:`InputError` for an unknown algorithm or
    scorer, or ``k`` outside 1..N.
    """
    fn = OPTIMIZERS.get(algorithm, field="algorithm")
    n = problem.n_candidates
    if isinstance(k, bool) or not isinstance(k, int | np.integer):
        raise InputError("<arg>", f"k must be an integer, got {k!r}", "k")
    k = int(k)
    if k <= 0:
        raise InputError("<arg>", f"k must be at least 1, got {k}", "k")
    if k > n:
        raise InputError("<arg>", f"k = {k} is more than the {n} candidate poses", "k")
    accepted = list(inspect.signature(fn).parameters)[1:]  # after the job
    for key in params:
        if key not in accepted:
            raise InputError(
                "<arg>",
                f"{algorithm} has no parameter {key!r} (accepted: {', '.join(accepted) or 'none'})",
                "params",
            )
    sc = get_scorer(scorer)
    t0 = time.perf_counter()
    sel, info, run = fn(Job(problem, k, int(seed), sc, progress), **params)
    seconds = time.perf_counter() - t0
    used = {key: v for key, v in info.items() if key in accepted}
    stats = {key: v for key, v in info.items() if key not in accepted}
    sel = sorted(int(i) for i in sel)
    final = float(run.ev.full(sel))  # exact re-evaluation of the returned placement
    return OptimizeResult(
        indices=sel,
        score=final,
        evaluations=run.evaluations,
        seconds=seconds,
        algorithm=algorithm,
        params=used,
        seed=int(seed),
        scorer=getattr(sc, "name", str(scorer)),
        stats=stats,
    )


def exhaustive(
    problem: PlacementProblem, k: int, scorer: str | Scorer = DEFAULT_SCORER
) -> tuple[list[int], float]:
    """Brute force over all C(N, k) selections (tiny problems only). Returns (indices, score)."""
    from itertools import combinations

    n = problem.n_candidates
    if math.comb(n, k) > 2_000_000:
        raise ValueError(f"C({n}, {k}) is too many for exhaustive search")
    ev = evaluator_for(get_scorer(scorer), problem)
    best: list[int] = []
    best_s = math.inf
    for comb in combinations(range(n), k):
        s = ev.full(list(comb))
        if s < best_s:
            best, best_s = list(comb), s
    return best, best_s


__all__ = [
    "ALGORITHMS",
    "ENTRY_POINT_GROUP",
    "OPTIMIZERS",
    "Job",
    "OptimizeResult",
    "Run",
    "algorithms",
    "budget",
    "exhaustive",
    "optimize",
]
