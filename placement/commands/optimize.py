"""``robot-place optimize``: choose k marker poses with one of the thesis's optimizers (§4.1)."""

from __future__ import annotations

from pathlib import Path

from placement.algorithms import OPTIMIZERS
from placement.commands._common import add_subparser

EPILOG = """algorithms (thesis §4.1): up = uniform placement with modulo shifts, hc = first-choice
hill climbing with restarts, sa = simulated annealing, cd = coordinate descent, gh = greedy.
The budget is k(N-k) score evaluations (N = candidates).

examples:
  robot-place optimize site.yaml --algorithm gh -k 19 -o gh.yaml
  robot-place optimize placement/data/sites/ecs/site.yaml --algorithm cd -k 20 --sample 0.05 \\
      --runs 8 -o cd.yaml                         # best of 8 seeded CD runs
  robot-place optimize site.yaml --algorithm sa -k 10 --scorer max-patch --seed 3 -o sa.yaml
"""


def register(subparsers) -> None:
    p = add_subparser(subparsers, "optimize", "choose k marker poses on a site", EPILOG)
    p.add_argument("site", type=Path, help="site YAML")
    p.add_argument("--algorithm", "-a", required=True, metavar="|".join(OPTIMIZERS.declared()))
    p.add_argument("-k", type=int, required=True, help="number of markers")
    p.add_argument("--seed", type=int, default=0, help="seed of the (first) run (default 0)")
    p.add_argument("--runs", type=int, default=1, help="keep the best of this many seeded runs")
    p.add_argument("--sample", type=float, default=0.15, help="candidate fraction (default 0.15)")
    p.add_argument("--sample-seed", type=int, default=None, help="phase of the uniform sample")
    p.add_argument("--scorer", default="set", help="scorer name (default: set)")
    p.add_argument(
        "--param", action="append", metavar="NAME=VALUE", help="optimizer parameter (repeatable)"
    )
    p.add_argument("-o", "--output", type=Path, required=True, help="placement YAML to write")
    p.add_argument("--quiet", "-q", action="store_true", help="no progress on stderr")
    p.add_argument("--json", action="store_true", help="print a JSON summary")
    p.set_defaults(func=run)


def run(args) -> int:
    from placement.candidates import find_candidates
    from placement.commands import _common as c
    from placement.optimized_placement import optimize_to_placement
    from placement.problem import make_problem
    from plumbing.errors import InputError
    from plumbing.params import parse_params

    alg = c.check_algorithm(args.algorithm)
    scorer = c.check_scorer(args.scorer)[0]
    frac = c.check_fraction(args.sample)
    params = parse_params(args.param)
    c.check_output_dir(args.output)
    if args.k <= 0:
        c.check_k(args.k, 0)
    for flag, value in (("--seed", args.seed), ("--sample-seed", args.sample_seed)):
        if value is not None and value < 0:  # numpy seeds are non-negative
            raise InputError("<arg>", f"must be >= 0, got {value}", flag)
    if args.runs <= 0:
        raise InputError("<arg>", f"must be at least 1, got {args.runs}", "--runs")

    from placement.site import load_site

    site = load_site(args.site)
    # the phases before the optimizer (long on a big real map) show progress too
    poses = find_candidates(site, frac, seed=args.sample_seed, progress=not args.quiet)
    c.check_k(args.k, len(poses), str(args.site))
    problem = make_problem(site, poses, progress=not args.quiet)
    placement, summary = optimize_to_placement(
        problem,
        site,
        poses,
        alg,
        args.k,
        args.seed,
        args.runs,
        scorer,
        params,
        frac,
        args.sample_seed,
        progress=not args.quiet,
    )
    placement.save(args.output)
    summary["output"] = str(args.output)
    if args.json:
        c.print_json(summary)
    else:
        print(
            f"wrote {args.output}: {alg.upper()} k={args.k} on {site.name} ({len(poses)} "
            f"candidates), {scorer} score {summary['score']:.6g}, {summary['seconds']:.2f} s"
            + (f", best of {args.runs} runs (seed {summary['seed']})" if args.runs > 1 else "")
        )
    return 0
