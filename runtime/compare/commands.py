"""``robot-place compare`` and ``robot-place experiment``, registered from ``runtime`` through
the entry-point group ``rctag_robot.place_commands`` (``placement`` never imports ``runtime``).

CLI only: each command parses its arguments into typed options
(:mod:`runtime.compare.options`), calls the library
(:func:`runtime.compare.comparison.compare`, :func:`runtime.compare.experiment.run_experiment`)
and prints what it returns."""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from pathlib import Path

from runtime.compare.options import ENGINES, CompareOptions, ExperimentOptions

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
    p.add_argument("--engine", choices=ENGINES, default="robot-run")
    p.add_argument("--seed", type=int, default=0, help="first run seed (--simulate)")
    p.add_argument("--waypoints", type=int, default=None, help="the first N waypoints only")
    p.add_argument(
        "--allow-mixed-sites",
        action="store_true",
        help="compare placements made for different sites (refused otherwise)",
    )
    _common_args(p)
    p.set_defaults(func=run_compare)


def _options(cls, args: argparse.Namespace):
    """``cls`` (a dataclass of options) filled from the parsed arguments of the same names."""
    return cls(**{f.name: getattr(args, f.name) for f in dataclasses.fields(cls)})


def _print_json(rep: dict) -> None:
    from plumbing.json_default import json_default

    print(json.dumps(rep, indent=1, default=json_default))


def run_compare(args) -> int:
    from runtime.compare.comparison import compare

    result = compare(_options(CompareOptions, args), _progress(not args.quiet))
    rep, groups, sites = result.report, result.groups, result.sites
    if args.json:
        _print_json(rep)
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

--design [two-sites|FILE] runs a declared experiment instead: sites (k fixed per site),
placements built by the optimizers, filters, engines, paired seeds, a held-out test of the best
cheap scorer's placement against uniform (runtime/compare/two_sites.yaml: ECS and a site made
from the bundled ACES map; robot-run and fast; range-bearing and thesis filters).  It prints
the plan (runs per engine, how many are cached, estimated hours), then builds the placements
into -o, makes every missing run (each cached in -o/runs/ as soon as it finishes, with the code
and settings fingerprint: a rerun skips finished runs; runs from other code are refused unless
--rerun-stale), and writes report.md, report.json and scorers.png, also from a partial cache.

examples:
  robot-place experiment -o docs/experiment                       # fast engine (default)
  robot-place experiment --design --dry-run -o exp/               # the plan only
  robot-place experiment --design --phase main --jobs 2 -o exp/   # main runs (resumable)
  robot-place experiment --design --phase held-out --jobs 2 -o exp/
  robot-place experiment --design --report-only -o exp/           # report from the cache
  robot-place experiment --design --engines fast --seeds 2 --waypoints 3 -o /tmp/x  # smoke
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
    p.add_argument("--engine", choices=sorted(ENGINES), default="fast")
    p.add_argument("--opt-runs", type=int, default=8, help="sim-scorer runs while optimizing")
    p.add_argument(
        "--opt-evals", type=int, default=24, help="sim-score evaluations of the hill climb (0: off)"
    )
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--waypoints", type=int, default=None, help="the first N waypoints only")
    d = p.add_argument_group("declared experiment (--design)")
    d.add_argument("--design", nargs="?", const="two-sites", default=None, metavar="FILE",
                   help="run a declared experiment (default design: two-sites)")
    d.add_argument("--engines", nargs="+", choices=ENGINES, help="override the design's engines")
    d.add_argument("--seeds", type=int, help="override the design's paired seeds per placement")
    d.add_argument("--held-out-seeds", type=int, help="override the held-out seeds")
    d.add_argument("--phase", choices=("main", "held-out", "all"), default="all")
    d.add_argument("--dry-run", action="store_true", help="print the plan only")
    d.add_argument("--report-only", action="store_true", help="the report from the cache only")
    d.add_argument("--rerun-stale", action="store_true",
                   help="make cached runs from other code or settings again")
    d.add_argument("--keep-recordings", action="store_true", help="keep robot-run's recordings")
    d.add_argument("--held-out-placement", metavar="NAME",
                   help="the held-out candidate (default: chosen from the main runs)")
    d.add_argument("--nice", type=int, default=0, help="niceness of the robot-run processes")
    _common_args(p)
    p.set_defaults(func=run_experiment_cmd)


def run_experiment_cmd(args) -> int:
    if args.design is not None:
        return _run_study(args)
    from runtime.compare.experiment import run_experiment

    rep = run_experiment(_options(ExperimentOptions, args), _progress(not args.quiet))
    if args.json:
        _print_json(rep)
    else:
        print(rep["summary_text"])
    return 0


def _study_command(args) -> str:
    """The command line of a declared experiment, rebuilt from its parsed options (what the
    report names; the same runs whatever order the flags came in)."""
    import shlex

    cmd = ["robot-place", "experiment", "--design", str(args.design)]
    if args.engines:
        cmd += ["--engines", *args.engines]
    for flag, v in (("--seeds", args.seeds), ("--held-out-seeds", args.held_out_seeds),
                    ("--waypoints", args.waypoints), ("--held-out-placement",
                    args.held_out_placement)):  # fmt: skip
        if v is not None:
            cmd += [flag, str(v)]
    if args.phase != "all":
        cmd += ["--phase", args.phase]
    for flag, on in (("--report-only", args.report_only), ("--rerun-stale", args.rerun_stale)):
        if on:
            cmd.append(flag)
    cmd += ["--jobs", str(args.jobs), "-o", str(args.output)]
    return shlex.join(cmd)


# The classic experiment's options and their defaults: with --design they would be ignored.
_CLASSIC = {"runs": 5, "goal_runs": 20, "engine": "fast", "opt_runs": 8, "opt_evals": 24,
            "seed": 0, "sim_runs": 10, "workers": None}  # fmt: skip


def _run_study(args) -> int:
    from plumbing.errors import InputError

    for name, default in _CLASSIC.items():
        if getattr(args, name) != default:
            flag = "--" + name.replace("_", "-")
            why = "not an option of --design (the design file declares the runs; --engines, "
            raise InputError("<arg>", why + "--seeds, --held-out-seeds override it)", flag)
    from runtime.compare.options import StudyOptions
    from runtime.compare.study import run_study

    opts = StudyOptions(
        design=args.design,
        output=args.output,
        engines=args.engines,
        seeds=args.seeds,
        held_out_seeds=args.held_out_seeds,
        jobs=args.jobs,
        waypoints=args.waypoints,
        phase=args.phase,
        dry_run=args.dry_run,
        report_only=args.report_only,
        rerun_stale=args.rerun_stale,
        keep_recordings=args.keep_recordings,
        held_out_placement=args.held_out_placement,
        nice=args.nice,
        command=_study_command(args),
    )
    say = _progress(not args.quiet)
    rep = run_study(opts, say if not opts.dry_run else (lambda m: None))
    if args.json and not opts.dry_run:
        _print_json({k: v for k, v in rep.items() if k != "summary_text"})
    else:
        print(rep["summary_text"])
    return 1 if rep.get("errors") else 0
