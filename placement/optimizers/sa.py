"""SA: simulated annealing with the thesis's temperature (§4.1.2, Algorithm 4).

Temperature.  The thesis prints ``t_i = ½ exp(−2 ln 2i / m)``.  Read as ``ln(2i)`` it would stay
at ≈ ½ for the whole run (``(2i)^(−2/m) ≈ 1`` for large m), so we read it as
``t_i = ½ · exp(−2 · ln2 · i / m) = ½ · 4^(−i/m)``, falling from 0.5 at ``i = 0`` to 0.125 at
``i = m`` (after Akbarzadeh et al.).  ``t0`` and ``decay`` (default ``2 ln 2``) are parameters.

Acceptance, as in Algorithm 4: a strictly lower score is always accepted; otherwise (worse or
equal) the swap is accepted when a uniform ``x`` in [0, 1) is below ``t_i`` — regardless of how
much worse it is (no Metropolis factor).  This is why SA did poorly in the thesis, and the
sweep should reproduce that.  ``acceptance="metropolis"`` offers the textbook rule
``x < exp(−Δ / (t_i · scale))`` with ``scale`` = the initial score as an option.

Slips fixed: ``>`` comparisons (lines 13, 16) → ``<``; ``score_current ← u_i`` (lines 14, 23)
means ``score_i``; line 19 ``T ← T − t`` updates a variable that is never read (dropped).
"""

from __future__ import annotations

import math

from placement.optimizers import Job, RunResult, budget, random_other, random_selection


def temperature(i: int, m: int, t0: float = 0.5, decay: float = 2 * math.log(2)) -> float:
    """t_i = t0 · exp(−decay · i / m): 0.5 → 0.125 over the run with the defaults."""
    return t0 * math.exp(-decay * i / max(1, m))


def run(
    job: Job,
    t0: float = 0.5,
    decay: float = 2 * math.log(2),
    acceptance: str = "thesis",
) -> RunResult:
    if acceptance not in ("thesis", "metropolis"):
        raise ValueError("acceptance must be 'thesis' or 'metropolis'")
    n, k = job.n, job.k
    m = budget(k, n)
    rng = job.rng()
    r = job.counter(m + 1)
    cur = random_selection(rng, n, k)
    u_c = r.swap_begin(cur)
    scale = max(abs(u_c), 1e-9)
    best, u_g = list(cur), u_c
    accepted_worse = 0
    for i in range(1, m + 1):
        slot = int(rng.integers(k))
        y = random_other(rng, n, set(cur))
        u_i = r.swap_try(slot, y)
        if u_i < u_c:
            accept = True
        else:
            x = rng.random()
            t = temperature(i, m, t0, decay)
            thr = t if acceptance == "thesis" else math.exp(-(u_i - u_c) / (t * scale))
            accept = x < thr
            accepted_worse += int(accept)
        r.swap_commit(accept, slot, y)
        if accept:
            cur[slot] = y
            u_c = u_i
            if u_c < u_g:
                best, u_g = list(cur), u_c
    r.done()
    params = {"t0": t0, "decay": decay, "acceptance": acceptance, "accepted_worse": accepted_worse}
    return best, params, r
