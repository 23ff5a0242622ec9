"""Speed figures for ``robot-place bench`` (issue §9), ours against baselines in the same run.

:func:`run_bench` measures, on this machine, now:

1. **greedy on generated maps of the thesis's size** — GH with each map's suggested k
   (:func:`placement.hallway.suggested_k`, Table 4.1's sizes) on hallway maps ``map_ids``
   (default 0..9), the median over maps of each map's median wall time (CPU time too, as the
   machine may be shared), against the thesis's median GH time over the same map IDs
   (Table 4.2);
2. **one score evaluation** — on the map with the most markers and its GH placement: the
   thesis-faithful evaluation (count grid, ``scipy.ndimage.label`` once per distinct overlap
   count) against ours (the ``set`` scorer's waypoint flood fill), and against our incremental
   one-marker swap evaluation; medians of many calls and the ratios;
3. **aces** — GH with k=30 on the bundled ``placement/data/maps/aces.yaml`` with a deterministic
   60-waypoint corridor route (:func:`placement.routes.corridor_route`), 5 % candidate
   sampling: on the thesis's decimetre grid (resampled, ``aces``) and at the map's own 5 cm
   (``aces_native``, 4× the cells).

Alongside (not timed): per map, lazy greedy's score and the first pick where it departs from
plain greedy (g' is not submodular), and the waypoints where thesis-count labelling gives a
different f' than set labelling for the GH placement.

The goals (issue §9): (1) ≤ 0.35 s, (2) ratio ≥ 30, (3) ≤ 10 s.  Timings are wall-clock and
depend on the machine's load; every figure carries its goal so a reader can judge.
The returned dict is JSON-serializable; :func:`format_bench` renders it as text.
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable
from pathlib import Path

from placement.bundled_maps import bundled_map

THESIS_GH_MEAN_S = 35.6
# Table 4.2, GH seconds per map ID (the thesis's maps, not ours: same seeds, other generator)
THESIS_GH_S = {
    0: 162.12, 1: 139.41, 2: 40.34, 3: 2.83, 4: 3.80, 5: 38.94, 6: 8.50, 7: 93.33, 8: 8.29,
    9: 5.47, 10: 16.79, 11: 1.34, 12: 23.57, 13: 79.10, 14: 3.84, 15: 11.25, 16: 7.20,
    17: 75.24, 18: 82.30, 19: 1.39, 20: 29.11, 21: 42.12, 22: 0.21, 23: 54.07, 24: 24.90,
    25: 15.79, 26: 59.64, 27: 9.72, 28: 24.96, 29: 2.20,
}  # fmt: skip
ACES = bundled_map("aces")


def _median_time(fn: Callable[[], object], repeats: int, clock=time.perf_counter) -> float:
    times = []
    for _ in range(repeats):
        t = clock()
        fn()
        times.append(clock() - t)
    return statistics.median(times)


def run_bench(
    json: bool = False,
    map_ids: tuple[int, ...] = tuple(range(10)),
    repeats: int = 3,
    eval_repeats: int = 30,
    aces_path: str | Path | None = ACES,
    aces_native: bool = True,
    progress: Callable[[str], None] | None = None,
) -> dict:
    """Run the benchmark; returns ``{"greedy": ..., "evaluation": ..., "aces": ...}``.

    ``json`` is accepted for the CLI's convenience; the result is always JSON-serializable.
    """
    from placement.hallway import generate_site, suggested_k
    from placement.optimizers import optimize
    from placement.optimizers.gh import compare_lazy
    from placement.problem import PlacementProblem
    from placement.scorers.count import compare_set_vs_count, thesis_count_scipy
    from placement.scorers.set_scorer import SetEvaluator
    from placement.scoring import get_scorer

    say = progress or (lambda _msg: None)
    out: dict = {}
    per_map = []
    for mid in map_ids:
        site = generate_site(mid)
        prob = PlacementProblem.from_site(site, 0.15, seed=mid)
        k = min(suggested_k(site), prob.n_candidates)
        optimize(prob, "gh", k)  # warm-up (numba compilation, caches)
        say(f"greedy on hallway map {mid} (k={k}, N={prob.n_candidates})")
        res = optimize(prob, "gh", k)
        wall = _median_time(lambda prob=prob, k=k: optimize(prob, "gh", k), repeats)
        cpu = _median_time(lambda prob=prob, k=k: optimize(prob, "gh", k), 1, time.process_time)
        per_map.append(
            {
                "map_id": mid,
                "grid": list(prob.occ.shape),
                "free_cells": prob.n_cells,
                "waypoints": prob.n_waypoints,
                "candidates": prob.n_candidates,
                "k": k,
                "evaluations": res.evaluations,
                "score_dm2": res.score,
                "wall_s": wall,
                "cpu_s": cpu,
                "thesis_s": THESIS_GH_S.get(mid),
            }
        )
        # not speed: where the lazy greedy and the thesis-count labelling depart from ours
        lz = compare_lazy(prob, k)
        diff = compare_set_vs_count(prob, res.indices)
        per_map[-1].update(
            {
                "lazy_score_dm2": lz["lazy_score"],
                "lazy_first_difference": lz["first_difference"],
                "count_differs_at_waypoints": [d["waypoint"] for d in diff],
                "thesis_count_score_dm2": get_scorer("thesis-count").score(prob, res.indices),
            }
        )
    med = statistics.median(m["wall_s"] for m in per_map)
    thesis_med = statistics.median(THESIS_GH_S[m["map_id"]] for m in per_map)
    out["greedy"] = {
        "maps": per_map,
        "median_s": med,
        "median_cpu_s": statistics.median(m["cpu_s"] for m in per_map),
        "mean_k": statistics.mean(m["k"] for m in per_map),
        "goal_s": 0.35,
        "thesis_median_s": thesis_med,
        "thesis_mean_s": THESIS_GH_MEAN_S,
        "speedup_vs_thesis": thesis_med / med,
    }
    # the evaluation comparison uses the largest of these maps (most markers)
    big = max(per_map, key=lambda m: m["k"])
    site = generate_site(big["map_id"])
    prob = PlacementProblem.from_site(site, 0.15, seed=big["map_id"])
    res = optimize(prob, "gh", big["k"])

    say("one evaluation: thesis-faithful scipy labelling vs ours")
    sel = list(res.indices)
    ev = SetEvaluator(prob)
    base = ev.make_base(sel[1:])
    assert abs(ev.add_to(base, sel[0]) - ev.full(sel)) < 1e-6
    t_scipy = _median_time(lambda: thesis_count_scipy(prob, sel), eval_repeats)
    t_full = _median_time(lambda: ev.full(sel), eval_repeats * 10)
    others = [j for j in range(prob.n_candidates) if j not in set(sel)]
    it = iter(others * (1 + eval_repeats * 20 // max(1, len(others))))
    t_swap = _median_time(lambda: ev.add_to(base, next(it)), eval_repeats * 20)
    out["evaluation"] = {
        "k": len(sel),
        "thesis_scipy_ms": t_scipy * 1e3,
        "ours_full_ms": t_full * 1e3,
        "ours_swap_ms": t_swap * 1e3,
        "ratio_full": t_scipy / t_full,
        "ratio_swap": t_scipy / t_swap,
        "goal_ratio": 30.0,
    }

    if aces_path is not None:
        from placement.occupancy import OccupancyMap
        from placement.problem import resample_map
        from placement.routes import corridor_route

        native = OccupancyMap.load(aces_path)
        variants = [("aces", 0.1)] + ([("aces_native", None)] if aces_native else [])
        for key, cell in variants:
            say(f"{key}: GH k=30 with a 60-waypoint corridor route")
            t0 = time.perf_counter()
            occ = resample_map(native, cell) if cell else native
            route = corridor_route(occ, 60)
            aprob = PlacementProblem.from_map(occ, route, sample_fraction=0.05, seed=0)
            setup = time.perf_counter() - t0
            c0 = time.process_time()
            ares = optimize(aprob, "gh", min(30, aprob.n_candidates))
            out[key] = {
                "grid": list(aprob.occ.shape),
                "resolution_m": aprob.occ.resolution,
                "free_cells": aprob.n_cells,
                "waypoints": aprob.n_waypoints,
                "candidates": aprob.n_candidates,
                "k": len(ares.indices),
                "evaluations": ares.evaluations,
                "score_dm2": ares.score,
                "setup_s": setup,
                "gh_s": ares.seconds,
                "gh_cpu_s": time.process_time() - c0,
                "goal_s": 10.0,
            }
    return out


def format_bench(res: dict) -> str:
    """Human-readable lines of a :func:`run_bench` result."""
    lines = []
    g = res.get("greedy")
    if g:
        for m in g["maps"]:
            lines.append(
                f"  GH map {m['map_id']:3d}: {m['grid'][0]}x{m['grid'][1]} cells, "
                f"N={m['candidates']:4d}, k={m['k']:2d}: {m['wall_s']:.3f} s wall, "
                f"{m['cpu_s']:.3f} s cpu (thesis {m['thesis_s']} s)"
            )
        for m in g["maps"]:
            if "lazy_score_dm2" in m:
                fd = m["lazy_first_difference"]
                lines.append(
                    f"  map {m['map_id']:3d}: GH {m['score_dm2']:.0f} dm2, lazy greedy "
                    f"{m['lazy_score_dm2']:.0f} dm2 ("
                    + ("same picks" if fd is None else f"differs from pick {fd + 1}")
                    + f"); thesis-count {m['thesis_count_score_dm2']:.0f} dm2, differs from "
                    f"set at {len(m['count_differs_at_waypoints'])}/{m['waypoints']} waypoints"
                )
        lines.append(
            f"greedy, median over {len(g['maps'])} maps (mean k {g['mean_k']:.1f}): "
            f"{g['median_s']:.3f} s wall, {g['median_cpu_s']:.3f} s cpu (goal <= "
            f"{g['goal_s']} s); thesis median {g['thesis_median_s']:.1f} s -> "
            f"{g['speedup_vs_thesis']:.0f}x faster"
        )
    e = res.get("evaluation")
    if e:
        lines.append(
            f"one evaluation (k={e['k']}): thesis-faithful scipy {e['thesis_scipy_ms']:.3f} ms, "
            f"ours full {e['ours_full_ms']:.3f} ms ({e['ratio_full']:.0f}x), ours one-marker "
            f"swap {e['ours_swap_ms']:.4f} ms ({e['ratio_swap']:.0f}x) (goal >= "
            f"{e['goal_ratio']:.0f}x)"
        )
    for key in ("aces", "aces_native"):
        a = res.get(key)
        if a:
            lines.append(
                f"{key} ({a['grid'][0]}x{a['grid'][1]} @ {a['resolution_m']} m, "
                f"{a['free_cells']} free cells, {a['waypoints']} waypoints, N={a['candidates']}, "
                f"k={a['k']}): GH {a['gh_s']:.2f} s wall, {a['gh_cpu_s']:.2f} s cpu (goal <= "
                f"{a['goal_s']} s; setup {a['setup_s']:.2f} s)"
            )
    return "\n".join(lines)


__all__ = ["format_bench", "run_bench"]
