"""Choose a scorer's model on placements and seeds the experiment does not use.

    python -m runtime.compare.scorer_calibration [--report DIR] [--seeds 3000-3019]
                                                 [--engine fast] [--jobs 2] [--json] [-o F]

The two-site experiment correlates each cheap scorer with the robot's mean waypoint error on
its own placements and seeds (``docs/experiment/two-sites``).  Choosing a scorer's statistic or
sensor model by that ρ would tune it to the benchmark.  This command builds a *calibration
set* instead:

* for every site of the report, copies of some of its placements (``BASES``) with ``m`` of
  their markers moved to other candidates of the site (m in ``SWAPS``, ``COPIES`` copies
  each, each copy its own random draw), and ``RANDOM`` placements of k random candidates;
  the candidates are the site's problem at the report's 5 % sampling, restricted to those the
  route can see, and k is the base's.  None of them is a placement of the report;
* runs every one on ``--seeds`` (default 3000..3019: no run of the experiment, its scorers or
  its held-out tests used them) with the default filter on the fast engine (``--engine
  robot-run`` for the full simulator);
* scores every one with each of ``CANDIDATES``: the ``ekf`` model's four statistics with the
  thesis's sector visibility and with the measured detection table, and the report's other
  cheap scorers;

and prints each candidate's Spearman ρ (and Pearson r) with the mean waypoint error across all
the calibration placements and within each site, with the two-level bootstrap CIs of the
report.  The candidate list and the rule to pick one (the highest ρ across all placements) are
fixed here, before any run; the benchmark is then scored with the one picked.

The placements are written to ``<output folder>/placements/<site>/`` when ``--write DIR`` is
given, so a run can be repeated on the same files.
"""

from __future__ import annotations

import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from plumbing.cli_parser import OneLineParser
from plumbing.errors import InputError
from runtime.compare.json_command import add_run_options, run_json_command, say, shown_path
from runtime.compare.options import ENGINES
from runtime.compare.seed_list import parse_seeds

DEFAULT_REPORT = Path(__file__).resolve().parents[2] / "docs" / "experiment" / "two-sites"
BASES = ("uniform", "cd-set", "cd-ekf-measured")  # one per family: UP, g', the ekf scorer
SWAPS = (2, 5)
COPIES = 2
RANDOM = 2
GENERATION_SEED = 3000
# The candidate models, fixed before any calibration run: (label, scorer name, options).
CANDIDATES: tuple[tuple[str, str, dict], ...] = (
    ("ekf", "ekf", {}),
    ("ekf-max", "ekf", {"statistic": "max"}),
    ("ekf-waypoints", "ekf", {"statistic": "waypoints"}),
    ("ekf-fail", "ekf", {"statistic": "fail"}),
    ("ekf-measured", "ekf", {"visibility": "measured"}),
    ("ekf-measured-max", "ekf", {"visibility": "measured", "statistic": "max"}),
    ("ekf-measured-waypoints", "ekf", {"visibility": "measured", "statistic": "waypoints"}),
    ("ekf-measured-fail", "ekf", {"visibility": "measured", "statistic": "fail"}),
    ("set", "set", {}),
    ("thesis-count", "thesis-count", {}),
    ("adjacent", "adjacent", {}),
    ("max-patch", "max-patch", {}),
)


def _visible_candidates(site) -> np.ndarray:
    """The site's candidate poses at the report's 5 % sampling that some route cell sees."""
    from placement.problem import PlacementProblem

    prob = PlacementProblem.from_site(site, sample_fraction=0.05, seed=0)
    seen = np.diff(prob.vis_indptr) > 0
    return prob.candidates[seen]


def calibration_placements(report_dir: Path, seed: int = GENERATION_SEED) -> list[tuple]:
    """``(site name, label, Placement)`` of the calibration set (module doc), in a fixed
    order; ``seed`` draws the moves."""
    from placement.optimized_placement import assign_tag_ids
    from placement.placement_file import Marker, Placement, check_markers, load_placement

    out = []
    rng = np.random.default_rng(seed)
    folder = report_dir / "placements"
    if not folder.is_dir():
        raise InputError(str(folder), "no placements folder (is this a two-site report?)", "report")
    sites = sorted(p.name for p in folder.iterdir() if p.is_dir())
    if not sites:
        raise InputError(str(folder), "no site folders with placements", "report")
    for site_name in sites:
        bases = []
        for label in BASES:
            path = report_dir / "placements" / site_name / f"{label}.yaml"
            if not path.is_file():
                raise InputError(str(path), "a calibration base placement is missing", "placement")
            bases.append((label, load_placement(path)))
        site = bases[0][1].site
        cands = _visible_candidates(site)
        k = len(bases[0][1].markers)
        if len(cands) < 2 * k:
            raise InputError(str(site.path), f"only {len(cands)} visible candidates", "map")

        ids = assign_tag_ids(k)  # the IDs an optimized placement gets (all issuable)

        def placement(poses, provenance, _site=site, _ids=ids):
            markers = [Marker(i, float(x), float(y), float(t)) for i, (x, y, t) in
                       zip(_ids, poses)]  # fmt: skip
            return Placement(_site, markers, provenance)

        for label, base in bases:
            own = base.poses()
            for m in SWAPS:
                for c in range(COPIES):
                    poses = own.copy()
                    slots = rng.choice(len(poses), size=min(m, len(poses)), replace=False)
                    taken = {(round(x, 3), round(y, 3)) for x, y, _ in poses}
                    free = [i for i, (x, y, _) in enumerate(cands)
                            if (round(x, 3), round(y, 3)) not in taken]  # fmt: skip
                    new = rng.choice(free, size=len(slots), replace=False)
                    poses[slots] = cands[new]
                    prov = {"base": label, "moved": int(len(slots)), "copy": c, "seed": seed}
                    out.append((site_name, f"{label}~{m}.{c}", placement(poses, prov)))
        for c in range(RANDOM):
            pick = rng.choice(len(cands), size=k, replace=False)
            prov = {"base": "random", "k": k, "copy": c, "seed": seed}
            out.append((site_name, f"random.{c}", placement(cands[pick], prov)))
    for _, label, pl in out:  # what a placement file must hold (IDs, walls) holds here too
        check_markers(pl.site, pl.markers, label)
    return out


def candidate_scores(placement) -> dict[str, float]:
    """Every candidate model's score of ``placement`` (lower is better for all of them)."""
    from placement.candidates import grid_poses
    from placement.problem import PlacementProblem
    from placement.scoring import get_scorer

    poses = placement.poses()
    prob = PlacementProblem.from_site(placement.site, candidates=grid_poses(placement.site, poses))
    idx = list(range(len(poses)))
    return {lab: float(get_scorer(name, **opts).score(prob, idx)) for lab, name, opts in CANDIDATES}


def _job(args: tuple) -> tuple[str, list[dict]]:
    from runtime.simscore.agreement import run_engine

    key, placement, seeds, engine = args
    return key, run_engine(engine, placement, seeds)


def calibrate(report_dir: Path, seeds: list[int], engine: str = "fast", jobs: int = 2,
              write: Path | None = None, say=None) -> dict:  # fmt: skip
    """Build, run and score the calibration set; the correlations (module doc)."""
    from runtime.compare.stats import run_mean_error
    from runtime.compare.study_stats import correlation_with_ci

    if engine not in ENGINES:
        raise InputError("<arg>", f"--engine must be one of {', '.join(ENGINES)}", "engine")
    sets = calibration_placements(report_dir)
    if write is not None:
        for site_name, label, pl in sets:
            if pl.site.path is None:
                raise InputError(str(write), "the site has no file to refer to", "site")
            target = write / "placements" / site_name / f"{label}.yaml"
            try:
                pl.save(target)
            except OSError as err:
                msg = f"cannot write ({err.strerror or err})"
                raise InputError(str(target), msg, "write") from err
    scores = {}
    for i, (site_name, label, pl) in enumerate(sets, 1):
        scores[f"{site_name}/{label}"] = candidate_scores(pl)
        if say:
            say(f"calibration: scored {i}/{len(sets)}")
    work = [(f"{s}/{lab}", pl, seeds, engine) for s, lab, pl in sets]
    rows: dict[str, list[dict]] = {}
    ex = ProcessPoolExecutor(max_workers=max(1, jobs))
    try:
        for i, (key, rs) in enumerate(ex.map(_job, work), 1):
            rows[key] = rs
            if say:
                say(f"calibration: ran {i}/{len(work)} placements ({key})")
    finally:  # a failed placement cancels the ones not started
        ex.shutdown(cancel_futures=True)
    outcomes = {"mean_waypoint_error_m": run_mean_error}
    corr = correlation_with_ci(scores, rows, seeds, outcomes=outcomes)
    per_site = {}
    for site_name in sorted({s for s, _, _ in sets}):
        sub = {k: r for k, r in rows.items() if k.startswith(site_name + "/")}
        per_site[site_name] = correlation_with_ci(
            {k: scores[k] for k in sub}, sub, seeds, outcomes=outcomes
        )
    placements = {}
    for key, rs in rows.items():
        errs = [e for e in map(run_mean_error, rs) if e is not None]
        placements[key] = {
            "mean_waypoint_error_m": float(np.mean(errs)) if errs else None,
            "completed": sum(1 for r in rs if r["ok"]),
            "runs": len(rs),
            "scores": scores[key],
        }
    return {
        "report": shown_path(report_dir),
        "engine": engine,
        "filter": "range-bearing (the default)",
        "seeds": seeds,
        "generation_seed": GENERATION_SEED,
        "bases": list(BASES),
        "swaps": list(SWAPS),
        "copies": COPIES,
        "random": RANDOM,
        "placements": placements,
        "correlations": corr,
        "correlations_per_site": per_site,
        "picked": pick(corr),
        "rule": "the highest Spearman rho with mean waypoint error across all placements",
    }


def pick(corr: dict) -> str:
    """The rule: the candidate with the highest Spearman ρ with the mean waypoint error (the
    first of ``CANDIDATES`` on a tie; an undefined ρ never wins)."""
    return max((lab for lab, _, _ in CANDIDATES), key=lambda lab: _rho(corr, lab))


def _rho(corr: dict, label: str) -> float:
    v = corr.get(label, {}).get("mean_waypoint_error_m", {}).get("spearman")
    return float(v) if v is not None and v == v else -2.0


def format_report(out: dict) -> str:
    lines = [
        f"calibration set: {len(out['placements'])} placements, seeds "
        f"{out['seeds'][0]}..{out['seeds'][-1]}, engine {out['engine']}",
        f"  {'candidate':<24}{'rho [95 % CI]':>24}{'r':>8}"
        + "".join(f"{'within ' + s:>14}" for s in out["correlations_per_site"]),
    ]
    for lab, _, _ in CANDIDATES:
        c = out["correlations"].get(lab, {}).get("mean_waypoint_error_m", {})
        lo, hi = (c.get("spearman_ci") or [None, None])[:2]
        ci = f"[{lo:+.2f}, {hi:+.2f}]" if lo is not None and hi is not None else ""
        cells = "".join(
            f"{_fmt(ps.get(lab, {}).get('mean_waypoint_error_m', {}).get('spearman')):>14}"
            for ps in out["correlations_per_site"].values()
        )
        lines.append(
            f"  {lab:<24}{_fmt(c.get('spearman')):>8} {ci:>15}{_fmt(c.get('pearson')):>8}{cells}"
        )
    lines.append(f"picked: {out['picked']} ({out['rule']})")
    return "\n".join(lines)


def _fmt(v) -> str:
    return "n/a" if v is None or v != v else f"{v:+.2f}"


def main(argv: list[str] | None = None) -> int:
    ap = OneLineParser(
        prog="python -m runtime.compare.scorer_calibration",
        description="Correlate candidate scorer models with the robot's waypoint error on "
        "perturbed copies of a two-site report's placements and fresh seeds, to pick a model "
        "without tuning it to the report.",
        epilog="example: python -m runtime.compare.scorer_calibration --seeds 3000-3019 "
        "--json -o docs/experiment/two-sites/calibration/calibration.json",
    )
    ap.add_argument("--report", default=str(DEFAULT_REPORT), help="a two-site report folder")
    ap.add_argument("--write", help="also save the calibration placements under this folder")
    add_run_options(ap, seeds="3000-3019", engine="fast", seeds_note=", used by no other run")
    args = ap.parse_args(argv)
    return run_json_command(
        args,
        lambda: calibrate(
            Path(args.report),
            parse_seeds(args.seeds),
            args.engine,
            args.jobs,
            Path(args.write) if args.write else None,
            say=say,
        ),
        format_report,
    )


if __name__ == "__main__":
    sys.exit(main())
