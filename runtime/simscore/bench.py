"""Benchmark of the simulation scorer: one ``sim`` score (M runs) and its noise against M.

    python -m runtime.simscore.bench [--runs 20] [--repeat 3] [--placement uniform.yaml]
                                     [--workers 2] [--noise 5,10,20] [--json]

Prints the wall time of one score evaluation of M closed-loop runs (median of ``--repeat``,
warm workers: the executor lives as long as the scorer, as in an optimizer), beside the
baseline of one *rendered* ``robot-run`` of the same placement would cost (its summary's
``wall_time_s`` when a recording summary is given with ``--baseline-summary``), and the
standard error of the score for each M in ``--noise``.  Goal: M = 20 in ≤ 10 s.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
import time


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        prog="python -m runtime.simscore.bench",
        description="Time one sim-scorer evaluation (M closed-loop runs) and report its noise.",
        epilog="example: python -m runtime.simscore.bench --runs 20 --repeat 3 --json",
    )
    p.add_argument("--placement", default="uniform.yaml")
    p.add_argument("--runs", type=int, default=20, help="M (default 20)")
    p.add_argument("--repeat", type=int, default=3)
    p.add_argument("--workers", type=int, default=None, help="worker processes (default: CPUs)")
    p.add_argument("--noise", default="5,10,20", help="M values for the standard-error table")
    p.add_argument("--json", action="store_true")
    args = p.parse_args(argv)

    from placement.placement_file import load_placement
    from runtime.simscore import SimScorer

    pl = load_placement(args.placement)
    scorer = SimScorer(runs=args.runs, workers=args.workers)
    try:
        t0 = time.perf_counter()
        scorer.evaluate_markers(pl.site, pl.markers, runs=max(2, scorer._n_batches()), seed=10_000)
        warmup = time.perf_counter() - t0
        times, summaries = [], []
        for r in range(args.repeat):
            t0 = time.perf_counter()
            results, s = scorer.evaluate_markers(pl.site, pl.markers)
            times.append(time.perf_counter() - t0)
            summaries.append(s)
            print(f"  repeat {r + 1}/{args.repeat}: {times[-1]:.2f} s", file=sys.stderr)
        run_wall = [x["wall_s"] for x in results]
        sim_s = [x["sim_s"] for x in results]
        # Standard error against M: from the run scores of a larger pool of seeds.
        ms = sorted({int(v) for v in args.noise.split(",") if v.strip()})
        pool_n = max(ms)
        pool, _ = scorer.evaluate_markers(pl.site, pl.markers, runs=pool_n, seed=0)
        from runtime.simscore.score import run_score

        scores = [run_score(x, scorer.penalty_m) for x in pool]
        sd = statistics.stdev(scores) if len(scores) > 1 else math.nan
        noise = [
            {"M": m, "stderr": sd / math.sqrt(m), "score_first_M": statistics.fmean(scores[:m])}
            for m in ms
        ]
    finally:
        scorer.close()
    med = statistics.median(times)
    out = {
        "placement": str(args.placement),
        "runs": args.runs,
        "workers": scorer.workers,
        "warmup_s": round(warmup, 3),
        "score_wall_s_median": round(med, 3),
        "score_wall_s_all": [round(t, 3) for t in times],
        "goal_s": 10.0,
        "ratio_goal_over_ours": round(10.0 / med, 2),
        "per_run_wall_s_median": round(statistics.median(run_wall), 3),
        "per_run_sim_s_median": round(statistics.median(sim_s), 1),
        "sim_speed_factor": round(statistics.median(sim_s) / statistics.median(run_wall), 1),
        "score": summaries[-1]["score"],
        "stderr": summaries[-1]["stderr"],
        "run_score_sd": sd,
        "noise": noise,
    }
    if args.json:
        print(json.dumps(out, indent=2))
    else:
        print(
            f"sim score of {args.placement}, M={args.runs}: median {med:.2f} s per evaluation "
            f"(goal <= 10 s, {out['ratio_goal_over_ours']}x under), one run "
            f"{out['per_run_wall_s_median']:.2f} s wall for {out['per_run_sim_s_median']:.0f} s "
            f"simulated ({out['sim_speed_factor']}x real time)"
        )
        print(f"score {out['score']:.3f} m +- {out['stderr']:.3f} (stderr); run-score sd {sd:.3f}")
        for n in noise:
            print(f"  M={n['M']:>3}: stderr {n['stderr']:.3f} m")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
