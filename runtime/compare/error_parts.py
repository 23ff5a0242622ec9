"""Where a waypoint's error comes from: the filter's error when the robot stops, and how far
from the waypoint the robot believed it stopped.

    python -m runtime.compare.error_parts [--report docs/experiment/two-sites]
                                          [--seeds 0-19] [--engine fast|robot-run]
                                          [--scorer NAME ...] [--filter NAME]
                                          [--from FILE] [--jobs 2]
                                          [--json] [-o FILE]

A waypoint's error (thesis Tables E.1-E.6) is the true distance between the robot and the
waypoint when the procedure accepts it (:mod:`runtime.navigation.procedure`).  It has two parts,
and ``error <= localization + arrival`` (the triangle inequality):

* ``localization``: |estimate − truth|, the filter's position error at that moment -- what the
  placement and the filter decide, and what the ``ekf`` scorer models;
* ``arrival``: |estimate − waypoint|, where the robot believed it stopped: the procedure drives
  the estimated distance on odometry and accepts the waypoint once the estimate is within
  ``fine_tolerance_m`` (0.02 m), after at most ``max_corrections`` legs once within
  ``reach_tolerance_m`` (0.20 m), or after ``max_legs`` legs toward it
  (:mod:`runtime.navigation.procedure`).  With markers this part is set by the motion
  controller and those tolerances, and varies little between placements: 0.02-0.03 m on the
  two-site report's placements with the procedure before the corrections (0.20 m, no
  correction legs), about 0.008 m with them; 0.09 m without markers.

For every placement of a two-site report folder (``placements/<site>/<label>.yaml``, those the
report scored and any added since) this runs the fast engine with the default filter
(``--filter thesis``: the thesis's, or any named filter config) on the given seeds (the
report's own main seeds by default: the same simulated worlds) and gives per placement the
mean of each part, and the Spearman and Pearson correlations of every scorer in the report's
``scores`` (and of each ``--scorer`` computed here) with each part, with the
report's bootstrap CIs (:func:`runtime.compare.study_stats.correlation_with_ci`).
``--engine robot-run`` runs the full simulator instead (rendered frames, the real detector);
both hand back the estimate and the truth at each arrival.  The scorers are also correlated
with the waypoints each run reached (``reached``).

The output keeps every run.  ``--from FILE`` takes the runs of such an output instead of making
them again (its engine and seeds; every placement of the folder must be in it), so a scorer
added later is correlated with the same runs in seconds:

    python -m runtime.compare.error_parts --from two-sites/calibration/benchmark.robot-run.json \
        --scorer ekf-measured-waypoints
"""

from __future__ import annotations

import json
import math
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
PARTS = ("error", "localization", "arrival")
DEFAULT_FILTER = "range-bearing"


def waypoint_parts(waypoint_xy: tuple[float, float], estimate, truth) -> dict[str, float]:
    """The three distances (m) of one accepted waypoint (module doc)."""
    wx, wy = waypoint_xy
    ex, ey = float(estimate[0]), float(estimate[1])
    tx, ty = float(truth[0]), float(truth[1])
    return {
        "error": math.hypot(tx - wx, ty - wy),
        "localization": math.hypot(ex - tx, ey - ty),
        "arrival": math.hypot(ex - wx, ey - wy),
    }


def run_parts(
    placement_path: str, seeds: list[int], engine: str = "fast", filter_name: str = DEFAULT_FILTER
) -> list[dict]:
    """Runs of one placement with a named filter config (``fast``: :func:`run_batch`, with the
    default filter the same runs as the report's; ``robot-run``: the full simulator): per run,
    its seed, whether it completed, and the parts of every waypoint it reached after the
    start."""
    from placement.placement_file import load_placement
    from runtime.simscore.agreement import run_engine

    pl = load_placement(placement_path)
    rows = []
    for r in run_engine(engine, pl, seeds, filter_name, poses=True):
        wps = [
            {
                "waypoint": w["waypoint"],
                "legs": w["legs"],
                **waypoint_parts(pl.site.waypoints[w["waypoint"]][:2], w["estimate"], w["truth"]),
            }
            for w in r["waypoints"]
            if w["waypoint"] > 0 and w["error_m"] is not None and w["estimate"] and w["truth"]
        ]
        rows.append({"seed": r["seed"], "ok": r["ok"], "reached": r["reached"], "waypoints": wps})
    return rows


def _part_metric(part: str):
    def metric(row: dict) -> float | None:
        v = [w[part] for w in row["waypoints"]]
        return float(np.mean(v)) if v else None

    return metric


MAX_RUNS_FILE_BYTES = 64 * 1024 * 1024
MAX_STORED_RUNS = 100_000


def load_runs(path: Path) -> dict:
    """The engine, seeds, filter and runs of an earlier output, checked field by field
    (one-line :class:`InputError` naming the field); the file is untrusted input and its size
    bounded."""
    from runtime.localization.config import NAMED_CONFIGS

    try:
        if path.stat().st_size > MAX_RUNS_FILE_BYTES:
            raise InputError(str(path), f"larger than {MAX_RUNS_FILE_BYTES} bytes", "file")
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError) as err:
        raise InputError(str(path), f"not a readable JSON file ({err})", "file") from err
    if not isinstance(data, dict):
        raise InputError(str(path), "not an error_parts output (no mapping)", "file")
    engine = data.get("engine")
    if engine not in ENGINES:
        raise InputError(str(path), f"engine must be one of {', '.join(ENGINES)}", "engine")
    seeds = data.get("seeds")
    if not (isinstance(seeds, list) and seeds and all(type(v) is int for v in seeds)):
        raise InputError(str(path), "seeds must be a non-empty list of integers", "seeds")
    runs = data.get("runs")
    if not isinstance(runs, dict):
        raise InputError(str(path), "no runs (made before outputs kept them?)", "runs")
    total = 0
    for key, rs in runs.items():
        field = f"runs.{key}"
        if not isinstance(rs, list):
            raise InputError(str(path), "not a list of runs", field)
        total += len(rs)
        if total > MAX_STORED_RUNS:
            raise InputError(str(path), f"more than {MAX_STORED_RUNS} runs", "runs")
        for i, r in enumerate(rs):
            _check_run(path, f"{field}.{i}", r)
    filt = data.get("filter", DEFAULT_FILTER)
    if filt == "range-bearing (the default)":  # outputs before the field held a plain name
        filt = DEFAULT_FILTER
    if filt not in NAMED_CONFIGS:
        raise InputError(str(path), f"filter must be one of {', '.join(NAMED_CONFIGS)}", "filter")
    return {"engine": engine, "seeds": seeds, "runs": runs, "filter": filt}


def _check_run(path: Path, field: str, r) -> None:
    if not isinstance(r, dict):
        raise InputError(str(path), "not a run (no mapping)", field)
    if type(r.get("seed")) is not int or type(r.get("ok")) is not bool:
        raise InputError(str(path), "a run needs an integer seed and a boolean ok", field)
    if type(r.get("reached")) is not int or r["reached"] < 0:
        raise InputError(str(path), "reached must be a non-negative integer", f"{field}.reached")
    wps = r.get("waypoints")
    if not isinstance(wps, list):
        raise InputError(str(path), "waypoints must be a list", f"{field}.waypoints")
    for j, w in enumerate(wps):
        f = f"{field}.waypoints.{j}"
        if not isinstance(w, dict):
            raise InputError(str(path), "not a waypoint (no mapping)", f)
        for part in PARTS:
            v = w.get(part)
            if type(v) not in (int, float) or not math.isfinite(v) or v < 0:
                raise InputError(str(path), "must be a finite distance >= 0", f"{f}.{part}")


def _job(args: tuple) -> tuple[str, str, list[dict]]:
    site_name, label, path, seeds, engine, filter_name = args
    return site_name, label, run_parts(path, seeds, engine, filter_name)


def analyse(
    report_dir: Path,
    seeds: list[int],
    jobs: int = 2,
    say=None,
    engine: str = "fast",
    extra_scorers: tuple[str, ...] = (),
    runs_from: Path | None = None,
    filter_name: str = DEFAULT_FILTER,
) -> dict:
    """Runs every placement of the report folder and correlates the scores (module doc);
    ``extra_scorers``: cheap scorers computed here for every placement; ``runs_from``: an
    earlier output whose runs (engine and seeds included) are used instead of running."""
    from placement.scoring import get_scorer
    from runtime.compare.study_stats import OUTCOMES, correlation_with_ci

    for name in extra_scorers:
        if name == "sim":
            raise InputError("<arg>", "the sim score is not recomputed here", "scorer")
        get_scorer(name)  # an unknown name fails here, in one line, before any run

    if engine not in ENGINES:
        raise InputError("<arg>", f"--engine must be one of {', '.join(ENGINES)}", "engine")
    from runtime.localization.config import NAMED_CONFIGS

    if filter_name not in NAMED_CONFIGS:
        names = ", ".join(NAMED_CONFIGS)
        raise InputError("<arg>", f"--filter must be one of {names}, not {filter_name!r}", "filter")
    stored = load_runs(runs_from) if runs_from is not None else None
    if stored is not None:
        engine, seeds, filter_name = stored["engine"], stored["seeds"], stored["filter"]
    report_file = report_dir / "report.json"
    try:
        report = json.loads(report_file.read_text())
        scores = report["scores"]
    except (OSError, ValueError, KeyError, TypeError) as err:
        raise InputError(str(report_file), f"no report with scores here ({err})", "scores") from err
    if not isinstance(scores, dict):
        raise InputError(str(report_file), "scores is not a mapping of sites", "scores")
    work = []
    for site_name, by_label in scores.items():
        if not isinstance(by_label, dict):
            raise InputError(str(report_file), f"scores of {site_name!r} is no mapping", "scores")
        for label, by_scorer in by_label.items():
            if not isinstance(by_scorer, dict):
                raise InputError(
                    str(report_file), f"scores of {label!r} is no mapping", f"scores.{site_name}"
                )
            path = report_dir / "placements" / str(site_name) / f"{label}.yaml"
            if not path.is_file():
                raise InputError(str(path), "the placement of this score is missing", "placement")
            work.append((str(site_name), str(label), str(path), seeds, engine, filter_name))
        # placements of the folder that the report did not score (added after it)
        for path in sorted((report_dir / "placements" / str(site_name)).glob("*.yaml")):
            if path.stem not in by_label:
                work.append((str(site_name), path.stem, str(path), seeds, engine, filter_name))
    # the scorers to compute here, on every placement (the report's scores were computed with
    # the code of its day; the sim score is not recomputed: it takes minutes per placement)
    flat_scores: dict[str, dict] = {}
    for site_name, label, path, *_ in work:
        have = dict(scores.get(site_name, {}).get(label, {}))
        if extra_scorers:
            from placement.placement_file import load_placement
            from runtime.compare.scores import patch_scores

            have.update(patch_scores(load_placement(path), tuple(extra_scorers)))
        flat_scores[f"{site_name}/{label}"] = have
    rows: dict[str, dict[str, list[dict]]] = {}
    if stored is not None:
        for site_name, label, *_ in work:
            key = f"{site_name}/{label}"
            if key not in stored["runs"]:
                raise InputError(str(runs_from), f"no runs of placement {key!r}", "runs")
            rows.setdefault(site_name, {})[label] = stored["runs"][key]
    else:
        ex = ProcessPoolExecutor(max_workers=max(1, jobs))
        try:
            for i, (site_name, label, r) in enumerate(ex.map(_job, work), 1):
                rows.setdefault(site_name, {})[label] = r
                if say:
                    say(f"error parts: {i}/{len(work)} placements ({site_name} {label})")
        finally:  # a failed placement cancels the ones not started
            ex.shutdown(cancel_futures=True)
    # the placements of all sites together, as the report correlates them
    flat_rows = {f"{s}/{lab}": r for s, by in rows.items() for lab, r in by.items()}
    outcomes = {p: _part_metric(p) for p in PARTS}
    outcomes["reached"] = OUTCOMES["reached"]
    per_placement = {}
    for key, rs in flat_rows.items():
        means = {}
        for p in PARTS:
            vals = [v for v in map(outcomes[p], rs) if v is not None]
            means[f"{p}_m"] = float(np.mean(vals)) if vals else None
        means["completed"] = sum(1 for r in rs if r["ok"])
        means["runs"] = len(rs)
        per_placement[key] = means
    corr = correlation_with_ci(flat_scores, flat_rows, seeds, outcomes=outcomes)
    per_site = {}
    for s, by in rows.items():
        sub_rows = {f"{s}/{lab}": r for lab, r in by.items()}
        sub_scores = {k: flat_scores[k] for k in sub_rows}
        per_site[s] = correlation_with_ci(sub_scores, sub_rows, seeds, outcomes=outcomes)
    return {
        "report": shown_path(report_file),
        "engine": engine,
        "runs_from": None if runs_from is None else shown_path(runs_from),
        "navigation": _navigation(),
        "scorers_computed": list(extra_scorers),
        "filter": filter_name,
        "seeds": seeds,
        "placements": per_placement,
        "correlations": corr,
        "correlations_per_site": per_site,
        # every run's parts, so that a scorer can be correlated later without the runs again
        "runs": flat_rows,
    }


def _navigation() -> dict:
    """The procedure's parameters the runs used (the robot file's ``navigation``)."""
    from runtime.robot_config import default_robot_config

    return default_robot_config().navigation.model_dump()


def format_report(out: dict) -> str:
    lines = [
        f"error parts, {out['engine']} engine, filter {out['filter']}, "
        f"{len(out['seeds'])} seeds per placement"
    ]
    lines.append(f"  {'placement':18}{'error':>8}{'local.':>8}{'arrival':>8}  completed")
    for key, m in out["placements"].items():
        vals = "".join(
            f"{m[f'{p}_m']:8.3f}" if m[f"{p}_m"] is not None else f"{'-':>8}" for p in PARTS
        )
        lines.append(f"  {key:18}{vals}  {m['completed']}/{m['runs']}")
    lines.append("Spearman rho of each scorer with each part, all placements [95 % CI]:")
    for scorer, by in sorted(out["correlations"].items()):
        cells = []
        for p in (*PARTS, "reached"):
            c = by.get(p, {})
            rho, ci = c.get("spearman"), c.get("spearman_ci")
            txt = "-" if rho is None else f"{rho:+.2f}"
            if ci:
                txt += f" [{ci[0]:+.2f}, {ci[1]:+.2f}]"
            cells.append(f"{p} {txt}")
        lines.append(f"  {scorer:13}" + "; ".join(cells))
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = OneLineParser(
        prog="python -m runtime.compare.error_parts",
        description="Split the waypoint error of a two-site report's placements into the "
        "filter's error at arrival and the arrival offset, and correlate the scorers with each.",
        epilog="example: python -m runtime.compare.error_parts --seeds 0-19 --json "
        "-o docs/experiment/two-sites/error_parts.json",
    )
    ap.add_argument("--report", default=str(DEFAULT_REPORT), help="a two-site report folder")
    add_run_options(
        ap, "0-19", "fast", seeds_note=", the report's", output_note=" (with every run)"
    )
    ap.add_argument(
        "--scorer",
        action="append",
        default=[],
        help="a cheap scorer to compute for every placement (repeatable), e.g. ekf-measured",
    )
    ap.add_argument(
        "--filter",
        default=DEFAULT_FILTER,
        help=f"the localization filter (default {DEFAULT_FILTER}; thesis: the thesis's)",
    )
    ap.add_argument(
        "--from",
        dest="runs_from",
        metavar="FILE",
        help="the runs of an earlier output (its engine and seeds) instead of new runs",
    )
    args = ap.parse_args(argv)
    return run_json_command(
        args,
        lambda: analyse(
            Path(args.report),
            parse_seeds(args.seeds),
            args.jobs,
            say=say,
            engine=args.engine,
            extra_scorers=tuple(args.scorer),
            runs_from=Path(args.runs_from) if args.runs_from else None,
            filter_name=args.filter,
        ),
        format_report,
    )


if __name__ == "__main__":
    sys.exit(main())
