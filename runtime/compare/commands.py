"""``robot-place compare`` and ``robot-place experiment``, registered from ``runtime`` through
the entry-point group ``rctag_robot.place_commands`` (``placement`` never imports ``runtime``)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from plumbing.errors import InputError

BUNDLED = ("none", "uniform", "cd", "gh")

COMPARE_EPILOG = """examples:
  robot-place compare runs/*/ -o report/    # run bags of robot-run --out runs, by placement
  robot-place compare --simulate 5 --placements none.yaml uniform.yaml cd.yaml -o report/
  robot-place compare --simulate 20 --engine fast --placements uniform.yaml cd.yaml --json

--simulate N runs N simulated robot-runs per placement (the full simulator: rendered cameras,
the real detector, serial protocols), --jobs at a time, seeds 0..N-1 for every placement (the
same simulated worlds), recordings kept in REPORT_DIR/recordings/ (a rerun skips finished
ones).  --engine fast uses the simulation scorer's closed-loop simulator instead (fast sensor
model, no rendering), ~50x cheaper.  Output: report.md, reached.png (fig. 5.6), errors.png
(fig. 5.5), report.json.
"""


def _progress(enabled: bool):
    def p(msg):
        if enabled:
            print(msg, file=sys.stderr, flush=True)

    return p


def _load_placements(paths: list[str]) -> dict[str, object]:
    from placement.placement_file import load_placement

    out = {}
    for p in paths:
        pl = load_placement(p)
        lab = Path(p).stem
        k, base = 2, lab
        while lab in out:
            lab, k = f"{base}-{k}", k + 1
        out[lab] = pl
    return out


def _label_for(pl, known: dict[str, object]) -> str:
    from runtime.compare.outcomes import marker_key

    key = marker_key(pl.markers)
    for lab, other in known.items():
        if marker_key(other.markers) == key:
            return lab
    prov = getattr(pl, "provenance", {}) or {}
    return f"{prov.get('algorithm', 'placement')}-{key[:6]}"


def _common_args(p) -> None:
    p.add_argument("-o", "--output", type=Path, default=Path("compare-report"), help="report dir")
    p.add_argument("--sim-runs", type=int, default=10, help="runs of the sim scorer (0: skip)")
    p.add_argument("--workers", type=int, default=None, help="processes for the fast simulator")
    p.add_argument("--jobs", type=int, default=2, help="robot-run processes at a time")
    p.add_argument("--json", action="store_true", help="print the report JSON on stdout")
    p.add_argument("--quiet", "-q", action="store_true")


def register_compare(subparsers) -> None:
    p = subparsers.add_parser(
        "compare",
        help="compare placements by how the robot did (recordings or simulated runs)",
        description="Group runs by placement and report every scorer's value, waypoints "
        "reached, errors, bumps per leg, failures, figs. 5.5/5.6 and scorer-outcome correlation.",
        epilog=COMPARE_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument(
        "recordings", nargs="*", type=Path, help="robot-run recordings (bag folders or .mcap)"
    )
    p.add_argument(
        "--force",
        action="store_true",
        help="use placements from attachments whose CRC fails (default: refuse)",
    )
    p.add_argument("--simulate", type=int, metavar="N", help="make N runs per placement")
    p.add_argument("--placements", nargs="+", metavar="P", help="placement files or names")
    p.add_argument("--engine", choices=("robot-run", "fast"), default="robot-run")
    p.add_argument("--seed", type=int, default=0, help="first run seed (--simulate)")
    p.add_argument("--waypoints", type=int, default=None, help="the first N waypoints only")
    p.add_argument(
        "--allow-mixed-sites",
        action="store_true",
        help="compare placements made for different sites (refused otherwise)",
    )
    _common_args(p)
    p.set_defaults(func=run_compare)


def _read_run(path, force: bool):
    """One recording's run row; what its file lost to damage is said on stderr, always."""
    from runtime.compare import outcomes

    row, pl = outcomes.from_recording(path, force=force)
    if row.get("integrity"):
        print(row["integrity"], file=sys.stderr, flush=True)
    return row, pl


def collect_runs(args, placements: dict, progress) -> dict[str, list[dict]]:
    """Groups of run rows per placement label (recordings, or --simulate)."""
    from runtime.compare import outcomes

    groups: dict[str, list[dict]] = {}
    if args.simulate is not None:
        if args.engine == "fast":
            for lab, pl in placements.items():
                progress(f"simulating {args.simulate} fast runs of {lab} ...")
                rows, _ = outcomes.fast_runs(
                    pl.site,
                    pl.markers,
                    args.simulate,
                    args.seed,
                    args.workers,
                    route_limit=args.waypoints,
                )
                groups[lab] = rows
            return groups
        rec_dir = args.output / "recordings"
        extra = ["--waypoints", str(args.waypoints)] if args.waypoints else []
        paths = [(lab, str(pl.path)) for lab, pl in placements.items()]

        def tick(done, total):
            progress(f"robot-run {done}/{total}")

        recs = outcomes.simulate_robot_runs(
            paths, args.simulate, rec_dir, args.jobs, args.seed, extra, tick
        )
        for lab, path in sorted(recs):
            row, _ = _read_run(path, False)
            row["placement"] = lab
            groups.setdefault(lab, []).append(row)
    else:
        for path in args.recordings:
            row, pl = _read_run(path, getattr(args, "force", False))
            lab = _label_for(pl, placements)
            if lab not in placements:
                placements[lab] = pl
            row["placement"] = lab
            groups.setdefault(lab, []).append(row)
    for rows in groups.values():
        rows.sort(key=lambda r: r["seed"])
    return groups


def site_key(site) -> str:
    """A site's identity: its name, map cells and route (two sites named alike can differ)."""
    import hashlib

    import numpy as np

    h = hashlib.sha1(str(site.name).encode())
    h.update(np.ascontiguousarray(site.map.state).tobytes())
    h.update(np.asarray(site.waypoints, dtype=float).round(3).tobytes())
    return f"{site.name} ({h.hexdigest()[:8]})"


def check_same_site(placements: dict, allow_mixed: bool) -> dict[str, str]:
    """Each placement's site; one line of error when they differ and mixing is not allowed:
    scores and outcomes on different floors do not compare."""
    sites = {lab: site_key(pl.site) for lab, pl in placements.items()}
    if len(set(sites.values())) > 1 and not allow_mixed:
        listing = ", ".join(f"{lab}: {key}" for lab, key in sites.items())
        raise InputError(
            "<arg>",
            f"placements from different sites ({listing}); pass --allow-mixed-sites to compare "
            "them anyway",
            "compare",
        )
    return sites


def run_compare(args) -> int:
    from runtime.compare.report import compute, write_report

    if args.simulate is None and not args.recordings:
        raise InputError("<arg>", "give recordings, or --simulate N", "compare")
    if args.simulate is not None and args.recordings:
        raise InputError("<arg>", "recordings and --simulate exclude each other", "--simulate")
    if args.simulate is not None and not 1 <= args.simulate <= 1000:
        raise InputError("<arg>", f"must be in 1..1000, got {args.simulate}", "--simulate")
    if args.sim_runs < 0:
        raise InputError("<arg>", "must be >= 0", "--sim-runs")
    if args.output.exists() and not args.output.is_dir():
        raise InputError(str(args.output), "not a directory", "--output")
    progress = _progress(not args.quiet)
    names = args.placements or ([f"{b}.yaml" for b in BUNDLED[:3]] if args.simulate else [])
    placements = _load_placements(names)
    if args.simulate is None:
        # label recordings by the bundled placements they match, then by --placements
        known = _load_placements([f"{b}.yaml" for b in BUNDLED])
        placements = {**known, **placements}
    if args.simulate is not None:
        check_same_site(placements, args.allow_mixed_sites)  # before any run is made
    groups = collect_runs(args, placements, progress)
    placements = {lab: placements[lab] for lab in groups}
    sites = check_same_site(placements, args.allow_mixed_sites)
    rep = compute(
        groups,
        placements,
        args.sim_runs,
        workers=args.workers,
        progress=progress,
        route_limit=args.waypoints,
    )
    rep = write_report(rep, args.output)
    if args.json:
        from runtime.compare.report import _json_default

        print(json.dumps(rep, indent=1, default=_json_default))
    else:
        print(
            f"wrote {rep['files']['markdown']} ({len(groups)} placements, "
            f"{sum(len(v) for v in groups.values())} runs)"
        )
        for lab, o in rep["outcomes"].items():
            print(
                f"  {lab:<14} site {sites[lab]}  runs {o['runs']:>3}  completed "
                f"{o['completed']:>3}  reached {o['reached_mean']:.2f}  mean error "
                + (f"{o['mean_waypoint_error_m']:.3f} m" if o["mean_waypoint_error_m"] else "-")
            )
    return 0


EXPERIMENT_EPILOG = """The thesis experiment (§5.4, Tables E.1-E.6, figs. 5.5-5.6) in simulation:
  1. none, uniform and cd on the ECS site, --runs runs each (thesis: 5), thesis protocol;
  2. a placement optimized with --scorer sim (UP's modulo shifts ranked by the sim scorer) and
     one optimized with the best cheap scorer (GH), the same number of runs;
  3. the goal test: the project's placement vs uniform over --goal-runs runs each (paired
     seeds), with bootstrap 95% CIs of the differences in mean waypoint error and completed runs.

examples:
  robot-place experiment -o docs/experiment                       # fast engine (default)
  robot-place experiment --runs 5 --goal-runs 20 --engine robot-run -o exp/   # full simulator
  robot-place experiment --runs 2 --goal-runs 3 --sim-runs 2 -o /tmp/exp      # smoke test
"""


def register_experiment(subparsers) -> None:
    p = subparsers.add_parser(
        "experiment",
        help="the thesis's placement experiment reproduced in simulation, plus our placements",
        description="Run none / uniform / cd and two optimized placements under the thesis "
        "protocol and write the comparison report (Markdown + PNG + JSON).",
        epilog=EXPERIMENT_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--runs", type=int, default=5, help="runs per placement (thesis: 5)")
    p.add_argument("--goal-runs", type=int, default=20, help="runs for the goal test (>= 20)")
    p.add_argument("--engine", choices=("fast", "robot-run"), default="fast")
    p.add_argument("--opt-runs", type=int, default=8, help="sim-scorer runs while optimizing")
    p.add_argument(
        "--opt-evals", type=int, default=24, help="sim-score evaluations of the hill climb (0: off)"
    )
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--waypoints", type=int, default=None, help=argparse.SUPPRESS)
    _common_args(p)
    p.set_defaults(func=run_experiment_cmd)


def run_experiment_cmd(args) -> int:
    from runtime.compare.experiment import run_experiment

    for flag, v, lo in (
        ("--runs", args.runs, 1),
        ("--goal-runs", args.goal_runs, 2),
        ("--opt-runs", args.opt_runs, 1),
        ("--sim-runs", args.sim_runs, 0),
        ("--opt-evals", args.opt_evals, 0),
    ):
        if v < lo:
            raise InputError("<arg>", f"must be at least {lo}, got {v}", flag)
    rep = run_experiment(args, _progress(not args.quiet))
    if args.json:
        from runtime.compare.report import _json_default

        print(json.dumps(rep, indent=1, default=_json_default))
    else:
        print(rep["summary_text"])
    return 0
