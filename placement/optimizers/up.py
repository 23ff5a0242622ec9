"""UP: uniform placement with modulo shifts (thesis §4.1.5).

The candidates are in along-the-walls order (:mod:`placement.candidates`).  Placement ``s``
takes ``(floor(i·N/k) + s) mod N`` for ``i = 0..k-1``; the shifts ``s = 0..ceil(N/k)-1`` run
through all the intermediate spaces and the best-scoring shift is returned.  Deterministic:
the seed is unused.
"""

from __future__ import annotations

import math

import numpy as np

from placement.optimizers import Job, RunResult


def placements(n: int, k: int) -> list[list[int]]:
    base = np.floor(np.arange(k) * n / k).astype(np.int64)
    return [sorted(set(((base + s) % n).tolist())) for s in range(math.ceil(n / k))]


def run(job: Job) -> RunResult:
    shifts = placements(job.n, job.k)
    r = job.counter(len(shifts))
    best: list[int] = shifts[0]
    best_s, best_shift = math.inf, 0
    for s, sel in enumerate(shifts):
        u = r.full(sel)
        if u < best_s:
            best, best_s, best_shift = sel, u, s
    r.done()
    return best, {"shifts": len(shifts), "best_shift": best_shift}, r
