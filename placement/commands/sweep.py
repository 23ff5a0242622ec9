"""``robot-place sweep``: the thesis's simulation study (Tables 4.1 and 4.2), resumable."""

from __future__ import annotations

from pathlib import Path

from placement.commands._common import add_subparser

EPILOG = """Runs UP and GH once and HC, SA, CD --runs times on each generated map, writes
scores.md/.csv (Table 4.1), seconds.md/.csv (Table 4.2), sweep.png and summary.json to the
output folder, and says whether the thesis's finding GH ~ HC ~ CD < SA << UP (UP ~ 3x GH,
SA ~ 1.6x GH) holds.  Every finished run is stored in OUTPUT/results/; rerunning the same
command skips them, so an interrupted sweep resumes where it stopped.

examples:
  robot-place sweep -o sweep/                          # the full study: maps 0-29, 30 runs
  robot-place sweep --maps 0-4 --runs 3 -o quick/      # a quick look
  robot-place sweep --maps 0-29 --dask tcp://scheduler:8786 -o sweep/
"""


MAX_RUNS = 1000  # the thesis used 30
MAX_WORKERS = 256  # local processes; more only thrash (and 1e5 spawns hang the machine)


def parse_maps(spec: str) -> tuple[int, ...]:
    """``0-29``, ``3``, ``0,4,7-9`` -> sorted unique map IDs."""
    from plumbing.errors import InputError

    out: set[int] = set()
    try:
        for part in spec.split(","):
            part = part.strip()
            if "-" in part:
                a, b = part.split("-", 1)
                lo, hi = int(a), int(b)
                if hi < lo or hi - lo > 100_000:
                    raise ValueError
                out.update(range(lo, hi + 1))
            else:
                out.add(int(part))
    except ValueError:
        raise InputError(
            "<arg>", f"expected IDs like 0-29 or 0,3,5, got {spec!r}", "--maps"
        ) from None
    if not out or min(out) < 0:
        raise InputError("<arg>", f"map IDs must be >= 0, got {spec!r}", "--maps")
    return tuple(sorted(out))


def register(subparsers) -> None:
    p = add_subparser(subparsers, "sweep", "run the thesis's simulation study (§4.3)", EPILOG)
    p.add_argument("--maps", default="0-29", help="map IDs, e.g. 0-29 or 0,3,5 (default 0-29)")
    p.add_argument("--runs", type=int, default=30, help="runs of HC/SA/CD per map (default 30)")
    p.add_argument("--algorithms", default="up,hc,sa,cd,gh", help="comma list (default all)")
    p.add_argument("--sample", type=float, default=0.15, help="candidate fraction (default 0.15)")
    p.add_argument("--scorer", default="set", help="scorer name (default set)")
    p.add_argument("-k", type=int, default=None, help="same k on every map (default: per map)")
    p.add_argument("-o", "--output", type=Path, default=Path("sweep"), help="output folder")
    p.add_argument("--workers", type=int, default=None, help="local processes (0 = in-process)")
    p.add_argument("--dask", metavar="ADDRESS", default=None, help="run on this Dask scheduler")
    p.add_argument(
        "--dask-timeout", type=float, default=10.0, help="seconds to reach the scheduler"
    )
    p.add_argument("--quiet", "-q", action="store_true", help="no progress on stderr")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(func=run)


def run(args) -> int:
    from placement.commands import _common as c
    from placement.executors import make_executor
    from placement.sweep import SweepConfig, finding_lines, run_sweep, summarize, write_reports
    from plumbing.errors import InputError
    from plumbing.progress import ProgressLine

    maps = parse_maps(args.maps)
    algs = tuple(a.strip() for a in args.algorithms.split(",") if a.strip())
    for a in algs:
        c.check_algorithm(a)
    if not algs or len(set(algs)) != len(algs):
        raise InputError(
            "<arg>", f"need distinct algorithms, got {args.algorithms!r}", "--algorithms"
        )
    if args.runs <= 0:
        raise InputError("<arg>", f"must be at least 1, got {args.runs}", "--runs")
    if args.runs > MAX_RUNS:  # the task list is built up front: 1e9 runs never started
        raise InputError("<arg>", f"at most {MAX_RUNS} runs per map, got {args.runs}", "--runs")
    if args.workers is not None and args.workers > MAX_WORKERS:
        raise InputError("<arg>", f"at most {MAX_WORKERS}, got {args.workers}", "--workers")
    if not (0 < args.dask_timeout <= 3600):  # also refuses NaN
        raise InputError("<arg>", f"must be 0..3600 s, got {args.dask_timeout}", "--dask-timeout")
    if args.k is not None and args.k <= 0:
        c.check_k(args.k, 0)
    scorer = c.check_scorer(args.scorer)[0]
    config = SweepConfig(
        maps=maps,
        runs=args.runs,
        algorithms=algs,
        sample_fraction=c.check_fraction(args.sample),
        scorer=scorer,
        k_override=args.k,
    )
    bar = ProgressLine("sweep", enabled=not args.quiet)
    with make_executor(args.workers, args.dask, args.dask_timeout) as ex:
        result = run_sweep(config, args.output, ex, progress=bar)
    bar.close()
    summary = summarize(result.results, algs)
    extra = {
        "config": {
            "maps": list(maps),
            "runs": args.runs,
            "algorithms": list(algs),
            "sample_fraction": config.sample_fraction,
            "scorer": scorer,
            "k": args.k,
        },
        "ran": result.ran,
        "skipped": result.skipped,
        "failures": result.failures,
        "wall_seconds": round(result.seconds, 3),
        "executor": f"dask {args.dask}" if args.dask else f"processes ({args.workers})",
    }
    files = write_reports(args.output, summary, extra)
    if args.json:
        c.print_json(dict(summary, **extra))
    else:
        print(f"{result.ran} runs done, {result.skipped} reused from {args.output}/results")
        print((args.output / "scores.md").read_text(), end="")
        for line in finding_lines(summary):
            print(line)
        print("wrote " + ", ".join(str(f) for f in files))
    if result.failures:
        import sys

        for f in result.failures[:5]:
            print(f"failed: {f}", file=sys.stderr)
        return 1
    return 0
