"""GH: the greedy heuristic (thesis §4.1.4, Algorithm 6).

Start from the empty placement; k times, add the candidate whose addition gives the lowest
score (ties: the lowest candidate index).  Deterministic: the seed is unused.

Slips fixed: ``>`` (line 13) → ``<``; Alg. 6 line 11 writes ``C_c^i ← S^j`` (replace) where
the text adds (``C_c ∪ {S^j}``); line 7 ``C_c ← C_g`` resets the trial per round.

``lazy=True`` runs the lazy ("accelerated") greedy: stale gains ``g(C) − g(C ∪ {j})`` sit in a
max-heap and only the top is refreshed.  That is exact only for submodular functions, and g' is
not (two markers that each split a band in half gain little alone but a lot together: the gain
of one *grows* once the other is there), so lazy greedy is a heuristic here;
:func:`compare_lazy` reports where it departs from plain greedy.
"""

from __future__ import annotations

import heapq

import numpy as np

from placement.optimizers import Job, Run, RunResult


def run(job: Job, lazy: bool = False, reuse: bool = True) -> RunResult:
    n, k = job.n, job.k
    r = job.counter(sum(n - t for t in range(k)))
    sel = _lazy(r, n, k) if lazy else _plain(r, n, k, reuse)
    r.done()
    return sel, {"lazy": lazy, "reuse": reuse}, r


def _plain(r: Run, n: int, k: int, reuse: bool = True) -> list[int]:
    """Plain greedy.  With ``reuse`` (and an evaluator that offers ``touch_keys``) a
    candidate whose grid touches exactly the same waypoint patches as in the previous round
    keeps its score change from then — exact, since adding a marker only changes the patches
    its grid touches — and is not re-evaluated (``evaluations`` counts real evaluations)."""
    cur: list[int] = []
    can_reuse = reuse and hasattr(r.ev, "touch_keys")
    cache: dict[int, tuple[float, frozenset]] = {}
    for _ in range(k):
        base = r.base(cur)
        taken = set(cur)
        js = [j for j in range(n) if j not in taken]
        if not can_reuse:
            scores = r.add_many(base, js)
        else:
            g_base = r.ev.base_score(base)
            touched = r.ev.touch_keys(base, js)
            fresh = [t for t, j in enumerate(js) if j not in cache or cache[j][1] != touched[t]]
            scores = np.empty(len(js))
            for t, j in enumerate(js):
                if j in cache and cache[j][1] == touched[t]:
                    scores[t] = g_base + cache[j][0]
            if fresh:
                got = r.add_many(base, [js[t] for t in fresh])
                for t, u in zip(fresh, got):
                    scores[t] = u
                    cache[js[t]] = (float(u) - g_base, touched[t])
        cur.append(js[int(np.argmin(scores))])  # argmin: first (lowest index) on ties
    return cur


def _lazy(r: Run, n: int, k: int) -> list[int]:
    cur: list[int] = []
    base = r.base(cur)
    g0 = r.ev.full(cur)
    heap = [(-(g0 - r.add(base, j)), j, 0) for j in range(n)]
    heapq.heapify(heap)
    g_cur = g0
    for rnd in range(k):
        while True:
            neg_gain, j, stamp = heapq.heappop(heap)
            if stamp == rnd:
                cur.append(j)
                g_cur = g_cur + neg_gain
                break
            gain = g_cur - r.add(base, j)
            heapq.heappush(heap, (-gain, j, rnd))
        base = r.base(cur)
    return cur


def compare_lazy(problem, k: int, scorer="set") -> dict:
    """Plain vs lazy greedy on one problem: picks in order, scores, evaluations, and the first
    round where the picks differ (None if they agree)."""
    from placement.scoring import get_scorer

    sc = get_scorer(scorer)
    r1 = Run(problem, sc, 1, None)
    plain = _plain(r1, problem.n_candidates, k)
    r2 = Run(problem, sc, 1, None)
    lazy = _lazy(r2, problem.n_candidates, k)
    first = next((i for i, (a, b) in enumerate(zip(plain, lazy)) if a != b), None)
    return {
        "plain": plain,
        "lazy": lazy,
        "plain_score": r1.ev.full(plain),
        "lazy_score": r2.ev.full(lazy),
        "plain_evaluations": r1.evaluations,
        "lazy_evaluations": r2.evaluations,
        "first_difference": first,
    }
