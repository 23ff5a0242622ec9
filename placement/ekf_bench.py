"""Speed of the EKF scorers (:mod:`placement.scorers.ekf`) on the ECS site, ``robot-place bench
--ekf``.

On the bundled ECS site with 5 % candidate sampling (as its bundled placements) and a seeded
random selection of k = 20 markers, it measures, in the same run, for each scorer of
:data:`SCORERS` (the sector form ``ekf``, and ``ekf-measured-waypoints``, the one the two-site
experiment picked and optimizes with):

* **full**: one evaluation from scratch (sum the selection's information per stop, propagate);
  the goal is ≤ 5 ms;
* **swap**: one incremental one-marker swap as HC and SA use it (subtract the old marker's
  rows, add the new one's, propagate; then undo), against a full recompute of the same swapped
  selection — the baseline;
* **add**: one "base plus candidate j" evaluation inside a batched ``add_many`` (GH and CD);
* the one-off precompute of the tables.

Medians of many calls, the ratio full / swap, and every swap checked equal to its recompute.
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable

import numpy as np

GOAL_MS = 5.0
SCORERS = ("ekf", "ekf-measured-waypoints")


def _median_ms(fn: Callable[[], object], repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times) * 1e3


def run_ekf_bench(
    k: int = 20,
    sample: float = 0.05,
    repeats: int = 400,
    seed: int = 0,
    progress: Callable[[str], None] | None = None,
    scorers: tuple[str, ...] = SCORERS,
) -> dict:
    """Run the benchmark; returns a JSON-serializable dict (see the module docstring), with
    one entry per scorer under ``scorers``."""
    from placement.candidates import candidate_poses
    from placement.ecs import BUNDLED_DIR
    from placement.problem import PlacementProblem
    from placement.scoring import get_scorer
    from placement.site import load_site

    say = progress or (lambda _msg: None)
    site = load_site(BUNDLED_DIR / "site.yaml")
    say(f"ECS site: candidates at {sample:.0%}, visibility grids")
    poses = candidate_poses(site.map, sample)
    prob = PlacementProblem.from_site(site, candidates=poses)
    out: dict = {
        "site": site.name,
        "candidates": prob.n_candidates,
        "k": k,
        "goal_full_ms": GOAL_MS,
        "repeats": repeats,
        "scorers": {},
    }
    for name in scorers:
        say(f"{name}: full evaluation and one-marker swaps, {repeats} calls each")
        out["scorers"][name] = _bench_one(get_scorer(name), prob, k, repeats, seed)
    return out


def _bench_one(scorer, prob, k: int, repeats: int, seed: int) -> dict:
    """One scorer's figures on ``prob`` (the same selection and moves for every scorer)."""
    t0 = time.perf_counter()
    ev = scorer.evaluator(prob)
    setup_ms = (time.perf_counter() - t0) * 1e3
    rng = np.random.default_rng(seed)
    n = prob.n_candidates
    sel = [int(i) for i in rng.choice(n, k, replace=False)]
    ev.full(sel)  # warm-up: numba compilation
    ev.swap_begin(sel)
    ev.swap_try(0, next(j for j in range(n) if j not in sel))
    ev.swap_commit(False)
    base = ev.make_base(sel[1:])
    ev.add_many(base, [0, 1])

    full_ms = _median_ms(lambda: ev.full(sel), repeats)
    others = [j for j in range(n) if j not in set(sel)]
    moves = [(int(rng.integers(k)), int(rng.choice(others))) for _ in range(repeats)]
    ev.swap_begin(sel)
    worst = 0.0
    for slot, j in moves[:50]:  # the incremental score is the recomputed one
        trial = list(sel)
        trial[slot] = j
        worst = max(worst, abs(ev.swap_try(slot, j) - ev.full(trial)))
        ev.swap_commit(False)
    it = iter(moves)

    def swap() -> None:
        slot, j = next(it)
        ev.swap_try(slot, j)
        ev.swap_commit(False)

    swap_ms = _median_ms(swap, repeats)
    it2 = iter(moves)

    def recompute() -> None:
        slot, j = next(it2)
        trial = list(sel)
        trial[slot] = j
        ev.full(trial)

    recompute_ms = _median_ms(recompute, repeats)
    batch = np.asarray(others, dtype=np.int64)
    add_ms = _median_ms(lambda: ev.add_many(base, batch), max(5, repeats // 40)) / len(batch)
    return {
        "stops": ev.t.stops.n,
        "info_rows": int(ev.t.ptr[-1]),
        "setup_ms": setup_ms,
        "full_ms": full_ms,
        "swap_ms": swap_ms,
        "swap_recompute_ms": recompute_ms,
        "ratio_recompute_over_swap": recompute_ms / swap_ms,
        "add_one_ms": add_ms,
        "swap_max_abs_diff": worst,
        "meets_goal": full_ms <= GOAL_MS,
    }


def format_ekf_bench(r: dict) -> str:
    lines = [f"EKF scorers on {r['site']} (N={r['candidates']} candidates, k={r['k']}):"]
    for name, x in r["scorers"].items():
        lines += [
            f"{name} ({x['stops']} stops; tables {x['setup_ms']:.1f} ms once):",
            f"  one full evaluation     {x['full_ms']:.4f} ms median "
            f"(goal <= {r['goal_full_ms']} ms: {'met' if x['meets_goal'] else 'missed'})",
            f"  one swap, incremental   {x['swap_ms']:.4f} ms median",
            f"  one swap, recomputed    {x['swap_recompute_ms']:.4f} ms median "
            f"-> incremental {x['ratio_recompute_over_swap']:.1f}x faster "
            f"(max |difference| {x['swap_max_abs_diff']:.2e} m)",
            f"  base + one candidate    {x['add_one_ms']:.4f} ms (batched, GH/CD)",
        ]
    return "\n".join(lines)


__all__ = ["SCORERS", "format_ekf_bench", "run_ekf_bench"]
