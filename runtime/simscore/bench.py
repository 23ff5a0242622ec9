"""Benchmark of the simulation scorer: one ``sim`` score (M runs) and its noise against M.

    python -m runtime.simscore.bench [--runs 20] [--repeat 3] [--placement uniform.yaml]
                                     [--workers 2] [--noise 5,10,20] [--json]

Prints the wall time of one score evaluation of M closed-loop runs (median of ``--repeat``,
warm workers: the executor lives as long as the scorer, as in an optimizer), beside the
baseline of one *rendered* ``robot-run`` of the same placement would cost (its summary's
``wall_time_s`` when a recording summary is given with ``--baseline-summary``), and the
standard error of the score for each M in ``--noise``.  Goal: M = 20 in ≤ 10 s.

    python -m runtime.simscore.bench --engines [--placements cd.yaml uniform.yaml]
                                     [--seeds 100,101] [--filter range-bearing] [--json]

runs both engines (``robot-run``'s full simulator and the fast engine) on the same seeds and
placements, in this process, and prints per placement and engine the runs completed, the
waypoints reached, the mean waypoint error, the median wall time per run, the differences
fast − robot-run with their standard errors, and the per-run ratios of the median wall and
CPU times (goal: the fast engine ≥ 20× faster).  robot-run's CPU counts its threads (the
renderer, the detector) and its ended child processes (the recorder).  It also prints the
filter's part of a fast run and the ratio that part caps: robot-run's CPU over the fast
run's filter seconds, the most a fast engine running the same filter could reach
(:func:`runtime.simscore.agreement.speed_figures`).  The default seeds were never used to
tune either engine.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
import time
from pathlib import Path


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
    p.add_argument("--engines", action="store_true", help="compare robot-run and the fast engine")
    p.add_argument("--placements", nargs="+", default=["cd.yaml", "uniform.yaml"])
    p.add_argument("--seeds", default="100,101", help="--engines: run seeds (0,1,5 or 0-19)")
    p.add_argument("--filter", default="range-bearing", help="--engines: the filter of both")
    p.add_argument("--waypoints", type=int, default=None, help="--engines: first N waypoints")
    args = p.parse_args(argv)
    from plumbing.errors import InputError

    try:
        if args.engines:
            # every input is read before the first run, so a bad one costs no runs
            from runtime.compare.seed_list import parse_seeds
            from runtime.localization.config import load_filter_config

            args.seeds = parse_seeds(args.seeds)
            load_filter_config(args.filter)
            return engines_main(args)
        from placement.placement_file import load_placement

        args.noise = _noise_list(args.noise)
        for name, v, hi in (("--runs", args.runs, 1000), ("--repeat", args.repeat, 100)):
            if not 1 <= v <= hi:
                raise InputError("<arg>", f"must be in 1..{hi}, got {v}", name)
        pl = load_placement(args.placement)
    except InputError as err:  # a user's bad file or argument: one line, no traceback
        print(str(err), file=sys.stderr)
        return 2
    return _scorer_main(args, pl)


def _noise_list(text: str) -> list[int]:
    """``--noise``: the M values (1..1000) of the standard-error table, sorted."""
    from plumbing.errors import InputError

    try:
        ms = sorted({int(v) for v in text.split(",") if v.strip()})
    except ValueError:
        ms = []
    if not ms or not all(1 <= m <= 1000 for m in ms):
        raise InputError(
            "<arg>", f"wants M values in 1..1000 like 5,10,20, got {text!r}", "--noise"
        )
    return ms


def _scorer_main(args: argparse.Namespace, pl) -> int:
    """The sim scorer's timing and noise (the default mode)."""
    from runtime.simscore import SimScorer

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
        ms = args.noise  # parsed by main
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


def engines_main(args: argparse.Namespace) -> int:
    """``--engines``: both engines on the same placements and seeds, figures and ratio
    (``args.seeds``: the parsed list)."""
    from placement.placement_file import load_placement
    from runtime.simscore import agreement

    seeds = args.seeds  # parsed by main
    placements = [(name, load_placement(name)) for name in args.placements]  # all, before a run
    out: dict = {"seeds": seeds, "filter": args.filter, "placements": {}, "goal_ratio": 20.0}
    every: dict[str, list[dict]] = {e: [] for e in agreement.ENGINES}
    for name, pl in placements:
        rows = {}
        for engine in agreement.ENGINES:
            print(f"  {name}: {engine} x {len(seeds)} ...", file=sys.stderr, flush=True)
            rows[engine] = agreement.run_engine(
                engine, pl, seeds, args.filter, route_limit=args.waypoints
            )
            every[engine] += rows[engine]
        out["placements"][name] = {
            "engines": {e: agreement.summarize(r) for e, r in rows.items()},
            "fast_minus_robot_run": agreement.compare(rows["fast"], rows["robot-run"]),
            "runs": {e: [{k: r[k] for k in ("seed", "ok", "reached", "sim_s", "wall_s", "cpu_s")}
                         for r in rs] for e, rs in rows.items()},
        }  # fmt: skip
    sp = agreement.speed_figures(every["robot-run"], every["fast"])
    med = {e: sp[e]["wall_s"] for e in agreement.ENGINES}
    cpu = {e: sp[e]["cpu_s"] for e in agreement.ENGINES}
    out["wall_s_median"] = med
    out["cpu_s_median"] = cpu
    out["speed_ratio"] = sp["ratio_wall"]
    # CPU per run: what a run costs when the machine is busy with many (an experiment, an
    # optimizer's evaluations); robot-run's own threads run in parallel, so its wall is less
    out["speed_ratio_cpu"] = sp["ratio_cpu"]
    # the filter's part of a fast run, and the ratio it caps (speed_figures)
    out["fast_filter_s_median"] = sp["fast"]["filter_s"]
    out["fast_filter_share"] = sp["fast_filter_share"]
    out["speed_ratio_cpu_ceiling"] = sp["ratio_cpu_ceiling"]
    if args.json:
        print(json.dumps(out, indent=2))
        return 0
    print(f"engines on {', '.join(args.placements)}; seeds {seeds}; filter {args.filter}")
    head = f"  {'placement':<14}{'engine':<11}{'completed':>10}{'reached':>9}{'err m':>8}"
    print(head + f"{'wall s':>9}")
    for path, r in out["placements"].items():
        name = Path(path).stem[:13]
        for e, sm in r["engines"].items():
            print(
                f"  {name:<14}{e:<11}{sm['completed']:>6}/{sm['runs']:<3}"
                f"{sm['reached_mean']:>9.2f}{sm['mean_waypoint_error_m']:>8.3f}"
                f"{sm['wall_s_median']:>9.1f}"
            )
        c = r["fast_minus_robot_run"]
        print(
            f"  {name:<14}fast-robot  reached {c['reached_diff']:+.2f}"
            f" +- {c['reached_diff_se']:.2f}"
            f", error {c['error_diff_m']:+.3f} +- {c['error_diff_se_m']:.3f} m"
        )
    print(
        f"per-run wall time: robot-run {med['robot-run']:.1f} s, fast {med['fast']:.2f} s: "
        f"fast is {out['speed_ratio']:.1f}x faster (goal >= 20x)"
    )
    print(
        f"per-run CPU time: robot-run {cpu['robot-run']:.1f} s, fast {cpu['fast']:.2f} s: "
        f"{out['speed_ratio_cpu']:.1f}x"
    )
    print(
        f"the filter in a fast run: {out['fast_filter_s_median']:.2f} s "
        f"({100 * out['fast_filter_share']:.0f} % of its CPU); robot-run's CPU over it, the "
        f"most a fast engine running this filter could reach: "
        f"{out['speed_ratio_cpu_ceiling']:.1f}x"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
