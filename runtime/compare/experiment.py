"""The thesis's placement experiment (§5.4) reproduced in simulation, and the goal test.

Steps (``robot-place experiment``):

1. the thesis's placements on the ECS site — ``none``, ``uniform``, ``cd`` — ``--runs`` runs
   each (thesis: 5) under the thesis protocol (the waypoint procedure of ``robot-run``);
2. two placements of our own, ``k`` = 20 markers like the bundled ones, on the same 5 %
   candidate sample:

   * ``up-sim``: UP's modulo shifts ranked by the simulation scorer (``--scorer sim``, M =
     ``--opt-runs`` runs per evaluation on seeds 2000..) — the sim scorer is too expensive for
     the k(N−k) budgets of HC/SA/CD, UP's ⌈N/k⌉ shifts it can afford;
   * ``gh-<best cheap scorer>``: greedy with the cheap scorer whose ranking of
     none/uniform/cd/gh agrees best with the sim scorer's (Spearman), an inexpensive proxy;

   each run ``--runs`` times;
3. the goal test: the best of ours (lowest sim score on held-out seeds 1000..) against uniform,
   ``--goal-runs`` runs each on fresh seeds (1000..), paired, with bootstrap 95 % CIs of the
   differences in mean waypoint error and in the completed-run rate;
4. the report (Markdown + PNG + JSON): the tables and figures of ``compare``, the ordering the
   thesis found and whether the simulation reproduces it, the coverage evidence for why, and
   the goal test.

``--engine fast`` (default) runs the closed-loop fast simulator of the sim scorer;
``--engine robot-run`` the full simulator (rendered cameras, real detector, ptys), ~50x slower.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable
from pathlib import Path

import numpy as np

from runtime.compare.options import ExperimentOptions
from runtime.compare.report import compute, write_report
from runtime.compare.runs import simulated_runs
from runtime.compare.scores import CHEAP_SCORERS, patch_scores
from runtime.compare.stats import aggregate, paired_ci, run_mean_error
from runtime.simscore.score import run_score

K = 20
SAMPLE = 0.05
OPT_SEED = 2000
GOAL_SEED = 5000  # fresh: the sim scores in the report use 1000.., optimization 2000..


def route_coverage(placement, step_m: float = 0.25) -> dict:
    """How much of the route sees a marker (the thing g' ignores), by the fast sensor model:
    ``mean`` P(at least one marker read) from poses every ``step_m`` along the route (heading
    along each leg, both snapshots of an observation), and ``longest_gap_m``, the longest
    stretch of route where that probability stays below 0.5."""
    from runtime.robot_config import default_robot_config
    from runtime.simscore.sensor import FastSensor

    site = placement.site
    if not placement.markers:
        wp = np.asarray(site.waypoints, float)
        total = float(np.sum(np.hypot(*np.diff(wp, axis=0).T)))
        return {"mean": 0.0, "longest_gap_m": total}
    rig = default_robot_config().rig()
    s = FastSensor(site, placement.markers, rig)
    wp = np.asarray(site.waypoints, float)
    ps, per_pose = [], []
    for a, b in zip(wp[:-1], wp[1:]):
        d = float(np.hypot(*(b - a)))
        th = math.atan2(b[1] - a[1], b[0] - a[0])
        for t in np.arange(0.0, d, step_m):
            x, y = a + (b - a) * (t / d)
            both = []
            for dth in (0.0, math.radians(36.0)):  # the two snapshots of an observation
                p = s.probability((x, y, th + dth))
                both.append(1.0 - float(np.prod(1.0 - p)))
            ps.extend(both)
            per_pose.append(1.0 - (1.0 - both[0]) * (1.0 - both[1]))
    gap = best = 0.0
    for q in per_pose:
        gap = gap + step_m if q < 0.5 else 0.0
        best = max(best, gap)
    return {"mean": float(np.mean(ps)) if ps else 0.0, "longest_gap_m": best}


def _runs(opts: ExperimentOptions, placements: dict, seed0: int, n: int, progress) -> dict:
    return simulated_runs(opts.simulation(n, seed0), placements, opts.output, progress)


def sim_hill_climb(problem, start: list[int], scorer, evals: int, seed: int = 0):
    """First-choice hill climbing on the sim score (HC's move: one marker to a random other
    candidate), ``evals`` evaluations, every one on the same seeds (common random numbers), a
    swap kept only when it lowers the score.  HC's k(N−k) budget is out of reach for a
    score costing M closed-loop runs; this spends a fixed, small budget from a good start."""
    rng = np.random.default_rng(seed)
    cur = list(start)
    cur_s = scorer.score(problem, cur)
    accepted = 0
    n = problem.n_candidates
    for _ in range(evals):
        slot = int(rng.integers(len(cur)))
        free = [j for j in range(n) if j not in set(cur)]
        trial = list(cur)
        trial[slot] = int(rng.choice(free))
        v = scorer.score(problem, trial)
        if v < cur_s:
            cur, cur_s = trial, v
            accepted += 1
    return sorted(cur), cur_s, accepted


def _placement_from(problem, site, poses, idx, score, evals, accepted, opt_runs):
    from placement.optimized_placement import assign_tag_ids
    from placement.placement_file import Marker, Placement, check_markers

    ids = assign_tag_ids(len(idx))
    markers = [
        Marker(t, float(poses[i, 0]), float(poses[i, 1]), float(poses[i, 2]))
        for t, i in zip(ids, idx)
    ]
    check_markers(site, markers, "<hc-sim>")
    prov = {
        "algorithm": "hc-sim",
        "params": {"start": "up-sim", "evaluations": evals, "accepted": accepted},
        "seed": 0,
        "sample_fraction": SAMPLE,
        "sample_seed": None,
        "score": float(score),
        "scorer": f"sim (M={opt_runs}, seeds {OPT_SEED}..)",
        "k": len(idx),
        "candidates": len(poses),
        "candidate_indices": [int(i) for i in idx],
    }
    return Placement(site, markers, prov)


def optimize_placements(
    site,
    out_dir: Path,
    opt_runs: int,
    progress,
    workers=None,
    route_limit=None,
    evals: int = 0,
) -> dict:
    """``up-sim`` and ``gh-<scorer>`` placements (saved under ``out_dir/placements``)."""
    from placement.candidates import candidate_poses
    from placement.optimized_placement import optimize_to_placement
    from placement.placement_file import load_placement
    from placement.problem import make_problem
    from runtime.simscore import ENV_ROUTE, ENV_RUNS, ENV_SEED, ENV_WORKERS

    pdir = out_dir / "placements"
    pdir.mkdir(parents=True, exist_ok=True)
    poses = candidate_poses(site.map, SAMPLE, seed=None)
    problem = make_problem(site, poses)
    out = {}
    # which cheap scorer ranks the thesis placements like the sim scorer does?
    from scipy.stats import spearmanr

    from runtime.compare.scores import sim_score

    ref = {n: load_placement(f"{n}.yaml") for n in ("none", "uniform", "cd", "gh")}
    progress("ranking the cheap scorers against the sim scorer ...")
    cheap = {n: patch_scores(p) for n, p in ref.items()}
    from runtime.simscore import SimScorer

    sc = SimScorer(runs=opt_runs, seed=OPT_SEED, workers=workers, route_limit=route_limit)
    try:
        sims = {n: sim_score(p, opt_runs, OPT_SEED, scorer=sc)[0] for n, p in ref.items()}
    finally:
        sc.close()
    agree = {}
    for s in CHEAP_SCORERS:
        rho = spearmanr([cheap[n][s] for n in ref], [sims[n] for n in ref]).statistic
        agree[s] = -1.0 if rho is None or not math.isfinite(rho) else float(rho)
    best = max(CHEAP_SCORERS, key=lambda s: (agree[s], -CHEAP_SCORERS.index(s)))
    progress(f"best cheap scorer: {best} (Spearman with sim {agree[best]:+.2f}); GH k={K} ...")
    pl, summ = optimize_to_placement(
        problem, site, poses, "gh", K, 0, 1, best, {}, SAMPLE, None, progress=False
    )
    path = pdir / f"gh-{best}.yaml"
    pl.save(path)
    out[f"gh-{best}"] = load_placement(path)
    progress(f"UP k={K} ranked by the sim scorer (M={opt_runs}) ...")
    old = {k: os.environ.get(k) for k in (ENV_RUNS, ENV_SEED, ENV_ROUTE, ENV_WORKERS)}
    if workers is not None:
        os.environ[ENV_WORKERS] = str(workers)
    os.environ[ENV_RUNS], os.environ[ENV_SEED] = str(opt_runs), str(OPT_SEED)
    if route_limit is not None:
        os.environ[ENV_ROUTE] = str(route_limit)
    try:
        pl, summ2 = optimize_to_placement(
            problem, site, poses, "up", K, 0, 1, "sim", {}, SAMPLE, None, progress=False
        )
    finally:
        for k, v in old.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
    path = pdir / "up-sim.yaml"
    pl.save(path)
    out["up-sim"] = load_placement(path)
    if evals > 0:
        progress(f"hill climbing with the sim scorer from up-sim ({evals} evaluations) ...")
        start = [int(i) for i in summ2["candidate_indices"]]
        sc = SimScorer(runs=opt_runs, seed=OPT_SEED, workers=workers, route_limit=route_limit)
        try:
            hc_idx, hc_s, accepted = sim_hill_climb(problem, start, sc, evals, seed=0)
        finally:
            sc.close()
        pl = _placement_from(problem, site, poses, hc_idx, hc_s, evals, accepted, opt_runs)
        path = pdir / "hc-sim.yaml"
        pl.save(path)
        out["hc-sim"] = load_placement(path)
        hc_info = {"hc_sim_score": hc_s, "hc_accepted_swaps": accepted, "hc_evals": evals}
    else:
        hc_info = {}
    return {
        **hc_info,
        "placements": out,
        "cheap_vs_sim_spearman": agree,
        "best_cheap": best,
        "sim_scores_of_thesis_placements": sims,
        "up_sim_score": summ2["score"],
        "gh_score": summ["score"],
    }


def _ci_text(name: str, ci: dict, unit: str) -> str:
    if ci.get("diff") is None:
        return f"- {name}: not enough runs"
    verdict = "excludes a tie" if ci["excludes_zero"] else "does NOT exclude a tie"
    return (
        f"- {name}: {ci['diff']:+.3f}{unit} (95 % CI [{ci['low']:+.3f}, {ci['high']:+.3f}], "
        f"{'paired' if ci['paired'] else 'unpaired'}, n = {ci['n']}) — {verdict}"
    )


def run_experiment(opts: ExperimentOptions, progress: Callable[[str], None]) -> dict:
    """Steps 1-4 of the module doc; returns the report's JSON, with ``summary_text`` (what
    the command prints)."""
    from placement.placement_file import load_placement

    opts.check()
    out_dir = Path(opts.output)
    out_dir.mkdir(parents=True, exist_ok=True)
    thesis = {n: load_placement(f"{n}.yaml") for n in ("none", "uniform", "cd")}
    site = thesis["uniform"].site
    progress(f"step 1: none, uniform, cd x {opts.runs} runs ({opts.engine}) ...")
    groups = _runs(opts, thesis, opts.seed, opts.runs, progress)
    progress("step 2: optimizing ...")
    opt = optimize_placements(
        site,
        out_dir,
        opts.opt_runs,
        progress,
        opts.workers,
        opts.waypoints,
        opts.opt_evals,
    )
    ours = opt["placements"]
    groups.update(_runs(opts, ours, opts.seed, opts.runs, progress))
    placements = {**thesis, **ours}
    rep = compute(
        groups,
        placements,
        opts.sim_runs,
        workers=opts.workers,
        progress=progress,
        route_limit=opts.waypoints,
    )
    out = rep["outcomes"]

    # -- the thesis's ordering ------------------------------------------------------------
    def better(a, b):  # a better than b: more waypoints reached, ties by lower penalized score
        oa, ob = out[a], out[b]
        return (oa["reached_mean"], -oa["penalized_score_m"]) > (
            ob["reached_mean"],
            -ob["penalized_score_m"],
        )

    ci_u_cd = paired_ci(groups["uniform"], groups["cd"], lambda r: run_score(r))
    ci_cd_none = paired_ci(groups["cd"], groups["none"], lambda r: run_score(r))
    u_over_cd = better("uniform", "cd")
    cd_not_over_none = not better("cd", "none")
    cover = {lab: route_coverage(pl) for lab, pl in placements.items()}

    # -- the goal test ---------------------------------------------------------------------
    # The candidate: the lowest sim score on the report's held-out seeds (1000..), independent
    # of the optimization's (2000..) and the goal test's (5000..); the 5-run outcomes are too
    # noisy to choose by.  Without sim scores, the lowest 5-run penalized score.
    if all("sim" in rep["scores"][lab] for lab in ours):
        cand = min(ours, key=lambda lab: rep["scores"][lab]["sim"])
    else:
        cand = min(ours, key=lambda lab: out[lab]["penalized_score_m"])
    progress(f"step 3: goal test, {cand} vs uniform x {opts.goal_runs} runs (fresh seeds) ...")
    goal_groups = _runs(
        opts,
        {cand: ours[cand], "uniform": thesis["uniform"]},
        GOAL_SEED + opts.seed,
        opts.goal_runs,
        progress,
    )
    a, b = goal_groups[cand], goal_groups["uniform"]
    ci_err = paired_ci(a, b, lambda r: run_score(r))
    ci_err_reached = paired_ci(a, b, run_mean_error)
    ci_done = paired_ci(a, b, lambda r: float(r["ok"]))
    ci_reached = paired_ci(a, b, lambda r: float(r["reached"]))
    ga, gb = aggregate(a), aggregate(b)
    goal_met = bool(
        ci_err.get("excludes_zero")
        and ci_err["diff"] < 0
        and ci_done.get("excludes_zero")
        and ci_done["diff"] > 0
    )
    goal = {
        "candidate": cand,
        "runs": opts.goal_runs,
        "seeds": [GOAL_SEED + opts.seed, GOAL_SEED + opts.seed + opts.goal_runs - 1],
        "candidate_outcome": {
            k: ga[k]
            for k in ("completed", "reached_mean", "mean_waypoint_error_m", "penalized_score_m")
        },
        "uniform_outcome": {
            k: gb[k]
            for k in ("completed", "reached_mean", "mean_waypoint_error_m", "penalized_score_m")
        },
        "ci_penalized_error": ci_err,
        "ci_mean_error_reached": ci_err_reached,
        "ci_completed_rate": ci_done,
        "ci_reached": ci_reached,
        "met": goal_met,
    }

    # -- text ------------------------------------------------------------------------------
    def o(lab):
        x = out[lab]
        return (
            f"{x['reached_mean']:.2f} waypoints reached, {x['completed']}/{x['runs']} completed, "
            f"mean error {x['mean_waypoint_error_m'] or float('nan'):.3f} m"
        )

    lines = [
        "## The thesis's ordering",
        "",
        "The thesis (§5.4, fig. 5.6) found uniform better than cd, and cd no better than none.",
        f"In this simulation ({opts.runs} runs each, engine `{opts.engine}`): none: {o('none')}; "
        f"uniform: {o('uniform')}; cd: {o('cd')}.",
        "",
        f"- uniform better than cd: **{'yes' if u_over_cd else 'no'}**",
        f"- cd no better than none: **{'yes' if cd_not_over_none else 'no'}**",
        "- the simulation "
        + ("reproduces" if (u_over_cd and cd_not_over_none) else "does not fully reproduce")
        + " the thesis's ordering (ranked by mean waypoints reached, ties by penalized score).",
        _ci_text("penalized mean waypoint error, uniform − cd", ci_u_cd, " m"),
        _ci_text("penalized mean waypoint error, cd − none", ci_cd_none, " m"),
        f"- with {opts.runs} runs per placement these differences are within the run-to-run "
        "noise when the CIs include 0: the ordering is then a tendency, as the thesis's own "
        "five runs were.",
        "",
        "Why: g' rewards small patches *at the waypoints*; it says nothing about the legs "
        "between them, where the robot drives on odometry and drifts.  The fraction of "
        "observation poses along the route that read at least one marker (fast sensor model, "
        "both snapshots of an observation, every 0.25 m):",
        "",
        "| placement | g' (dm²) | route coverage | longest stretch with P(read) < 0.5 |",
        "|---|---:|---:|---:|",
    ]
    for lab in placements:
        c = cover[lab]
        lines.append(
            f"| {lab} | {rep['scores'][lab]['set']:.4g} | {c['mean']:.2f} | "
            f"{c['longest_gap_m']:.2f} m |"
        )
    marked = [lab for lab in placements if lab != "none"]
    if marked and all(out[lab]["completed"] == out[lab]["runs"] for lab in marked):
        # the text below is about failing runs; say what happened instead when none failed
        lo = min(cover[lab]["mean"] for lab in marked)
        hi = max(cover[lab]["mean"] for lab in marked)
        errs = [out[lab]["mean_waypoint_error_m"] or 0.0 for lab in marked]
        why = (
            "Every placement with markers completed every run: wherever the robot reads a "
            f"marker on the route ({lo:.0%}–{hi:.0%} of the observation poses, above) the "
            "filter's fix holds until the next one, and the placements' mean waypoint errors "
            f"lie within {100 * (max(errs) - min(errs)):.1f} cm of each other; only `none`, on "
            "odometry alone, fails.  g' is lowest for cd "
            "and says nothing about the legs between waypoints, and with this filter those "
            "legs no longer decide a run."
        )
    else:
        why = (
            "g' is lowest for cd and says nothing about the route between waypoints; what "
            "decides a run in this simulation is whether the robot gets through the narrow "
            "corners and doors without ten bumps or an estimate drifting 4 m off (the failure "
            "column above): that needs markers read on the legs before those places, which "
            "the coverage figures measure and g' does not.  Where coverage and gaps are "
            "similar (uniform vs cd here), the outcome differences are small and noisy."
        )
    lines += [
        "",
        why,
        "",
        "## Our placements",
        "",
        f"- `gh-{opt['best_cheap']}`: greedy with the cheap scorer that ranks none/uniform/cd/gh "
        f"most like the sim scorer (Spearman: "
        + ", ".join(f"{s} {v:+.2f}" for s, v in opt["cheap_vs_sim_spearman"].items())
        + ").",
        f"- `up-sim`: UP's shifts ranked by `--scorer sim` (M = {opts.opt_runs}, seeds "
        f"{OPT_SEED}..); sim score {opt['up_sim_score']:.3f} m.",
        *(
            [
                f"- `hc-sim`: first-choice hill climbing on the sim score from `up-sim`, "
                f"{opt['hc_evals']} evaluations (M = {opts.opt_runs}, the same seeds), "
                f"{opt['hc_accepted_swaps']} swaps kept; sim score {opt['hc_sim_score']:.3f} m."
            ]
            if "hc_evals" in opt
            else []
        ),
        "",
        f"## Goal test: {cand} vs uniform, {opts.goal_runs} runs each (seeds "
        f"{goal['seeds'][0]}..{goal['seeds'][1]}, the same worlds for both)",
        "",
        f"- {cand}: {ga['completed']}/{ga['runs']} completed, {ga['reached_mean']:.2f} waypoints "
        f"reached, mean error {ga['mean_waypoint_error_m'] or float('nan'):.3f} m, penalized "
        f"{ga['penalized_score_m']:.3f} m",
        f"- uniform: {gb['completed']}/{gb['runs']} completed, {gb['reached_mean']:.2f} waypoints "
        f"reached, mean error {gb['mean_waypoint_error_m'] or float('nan'):.3f} m, penalized "
        f"{gb['penalized_score_m']:.3f} m",
        _ci_text("penalized mean waypoint error, ours − uniform", ci_err, " m"),
        _ci_text("mean error over reached waypoints, ours − uniform", ci_err_reached, " m"),
        _ci_text("completed-run rate, ours − uniform", ci_done, ""),
        _ci_text("waypoints reached, ours − uniform", ci_reached, ""),
        "",
        f"**Goal {'met' if goal_met else 'NOT met'}**: "
        + (
            "our placement beats uniform in mean waypoint error and completed runs, both CIs "
            "excluding a tie."
            if goal_met
            else "at least one of the two differences is not significantly in our favour "
            "(see the CIs above); reported as measured."
        ),
    ]
    from runtime.compare.fingerprint import commit
    from runtime.localization.config import DEFAULT_FILTER

    head = commit()  # +dirty when the packages have uncommitted changes
    rep["intro"] = (
        f"Simulated reproduction of the thesis experiment on the ECS site; engine "
        f"`{opts.engine}`, filter `{DEFAULT_FILTER}` (robot-run's default, both engines), "
        f"{opts.runs} runs per placement, seeds {opts.seed}.."
        f"{opts.seed + opts.runs - 1} (the same simulated worlds for every placement).  "
        f"Command: `robot-place experiment --runs {opts.runs} --goal-runs {opts.goal_runs} "
        f"--engine {opts.engine} --opt-runs {opts.opt_runs} --sim-runs {opts.sim_runs}`"
        + (f", code at commit {head}" if head != "unknown" else "")
        + ".  The runs are deterministic for a given code version (seeded); changes to the "
        "filter, the navigator or the simulator shift the individual runs."
    )
    rep["extra_md"] = "\n".join(lines)
    rep["experiment"] = {
        "ordering_cis": {"uniform_minus_cd": ci_u_cd, "cd_minus_none": ci_cd_none},
        "thesis_ordering": {
            "uniform_better_than_cd": u_over_cd,
            "cd_no_better_than_none": cd_not_over_none,
        },
        "route_coverage": cover,
        "optimization": {k: v for k, v in opt.items() if k != "placements"},
        "goal": goal,
        "goal_runs": goal_groups,
    }
    from runtime.compare import plots

    n_wp = max(r["n_waypoints"] for rows in goal_groups.values() for r in rows)
    plots.reached_boxplot(goal_groups, out_dir / "goal_reached.png", n_wp)
    plots.error_lines(goal_groups, out_dir / "goal_errors.png", n_wp)
    rep["extra_md"] += "\n\n![goal test: waypoints reached](goal_reached.png)\n\n" + (
        "![goal test: error by waypoint](goal_errors.png)"
    )
    rep = write_report(rep, out_dir, "Thesis experiment in simulation (§5.4) and the goal test")
    rep["summary_text"] = (
        f"wrote {rep['files']['markdown']}\n"
        f"thesis ordering reproduced: uniform > cd {u_over_cd}, cd <= none {cd_not_over_none}\n"
        f"goal ({cand} vs uniform, {opts.goal_runs} runs): {'met' if goal_met else 'not met'}; "
        f"penalized error diff {ci_err.get('diff')}, "
        f"CI [{ci_err.get('low')}, {ci_err.get('high')}]; "
        f"completed diff {ci_done.get('diff')}, CI [{ci_done.get('low')}, {ci_done.get('high')}]"
    )
    return rep
