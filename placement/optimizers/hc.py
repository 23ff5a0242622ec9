"""HC: random-restart first-choice hill climbing (thesis §4.1.1, Algorithm 3).

Each iteration swaps one random slot ``r`` for a random candidate ``y`` not in the placement
and keeps the swap when the score is strictly lower.  After more than
``restart_fraction · m`` iterations without a change (m = k(N−k), the budget; the thesis uses
10%) it restarts from a fresh random placement, which costs one evaluation and one iteration
as in the pseudocode.

Slips fixed: ``>`` comparisons (lines 19 and 23) → ``<`` (we minimize); line 11 "Pick N random
poses" → k.  We also keep a restart placement as the global best if it happens to beat it
(the pseudocode only updates the best on an improving swap).
"""

from __future__ import annotations

from placement.optimizers import Job, RunResult, budget, random_other, random_selection


def run(job: Job, restart_fraction: float = 0.10) -> RunResult:
    n, k = job.n, job.k
    m = budget(k, n)
    rng = job.rng()
    r = job.counter(m + 1)
    cur = random_selection(rng, n, k)
    u_c = r.swap_begin(cur)
    best, u_g = list(cur), u_c
    no_change = 0
    restarts = 0
    limit = restart_fraction * m
    for _ in range(m):
        if no_change > limit:
            no_change = 0
            restarts += 1
            cur = random_selection(rng, n, k)
            u_c = r.swap_begin(cur)
            if u_c < u_g:
                best, u_g = list(cur), u_c
            continue
        slot = int(rng.integers(k))
        y = random_other(rng, n, set(cur))
        u_i = r.swap_try(slot, y)
        r.swap_commit(u_i < u_c, slot, y)
        if u_i < u_c:
            no_change = 0
            cur[slot] = y
            u_c = u_i
            if u_c < u_g:
                best, u_g = list(cur), u_c
        else:
            no_change += 1
    r.done()
    return best, {"restart_fraction": restart_fraction, "restarts": restarts}, r
