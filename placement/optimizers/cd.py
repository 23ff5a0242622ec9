"""CD: coordinate descent (thesis §4.1.3, Algorithm 5).

From a random placement, for each slot ``i = 1..k`` in turn, every candidate not in the
placement is tried in slot ``i`` with the others fixed, and the slot keeps the best
(lowest-score) one — ``N−k`` evaluations per slot, ``k(N−k)`` per sweep.  ``sweeps`` (default
1, the thesis's budget) repeats the pass.

Slips fixed: ``>`` (lines 12, 15) → ``<``; lines 10–11 write the trial pose into ``C_c`` and
evaluate ``C_c`` but line 14 copies ``C_i`` back — the intent is a trial copy ``C_i`` of
``C_c`` with slot ``i`` replaced, kept only when better.  Scanning j in order and keeping a
running best equals the text's "find the minimum score" for that slot.
"""

from __future__ import annotations

import numpy as np

from placement.optimizers import Job, RunResult, budget, random_selection


def run(job: Job, sweeps: int = 1) -> RunResult:
    n, k = job.n, job.k
    rng = job.rng()
    r = job.counter(budget(k, n) * sweeps + 1)
    cur = random_selection(rng, n, k)
    u_c = r.full(cur)
    for _ in range(sweeps):
        for slot in range(k):
            others = cur[:slot] + cur[slot + 1 :]
            base = r.base(others)
            taken = set(cur)
            js = [j for j in range(n) if j not in taken]
            scores = r.add_many(base, js)
            best = int(np.argmin(scores)) if js else 0
            if js and scores[best] < u_c:  # strictly better only; first index on ties
                u_c = float(scores[best])
                cur[slot] = js[best]
    r.done()
    return cur, {"sweeps": sweeps}, r
