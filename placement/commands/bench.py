"""``robot-place bench``: the speed goals of issue §9, ours vs the thesis-faithful baseline."""

from __future__ import annotations

from placement.commands._common import add_subparser

EPILOG = """Prints medians side by side (ours vs baseline in the same run) and their ratios:
greedy on a generated map of the thesis's size, one score evaluation against the
thesis-faithful one (label per distinct overlap count), and GH k=30 on aces.yaml.

examples:
  robot-place bench
  robot-place bench --json > bench.json
  robot-place bench --ekf --json          # only the EKF scorer: evaluation and swap, ms
"""


def register(subparsers) -> None:
    p = add_subparser(subparsers, "bench", "benchmark the scorer and the optimizers", EPILOG)
    p.add_argument("--json", action="store_true", help="print JSON")
    p.add_argument("--quiet", "-q", action="store_true", help="no progress on stderr")
    p.add_argument(
        "--ekf",
        action="store_true",
        help="only the EKF scorer on the ECS site: one evaluation, one swap vs a recompute",
    )
    p.set_defaults(func=run)


def run(args) -> int:
    import sys

    from placement import bench
    from placement.commands._common import print_json

    def say(msg: str) -> None:
        if not args.quiet:
            print(f"bench: {msg}", file=sys.stderr, flush=True)

    if args.ekf:
        from placement import ekf_bench

        result = ekf_bench.run_ekf_bench(progress=say)
        if args.json:
            print_json(result)
        else:
            print(ekf_bench.format_ekf_bench(result))
        return 0
    result = bench.run_bench(json=args.json, progress=say)
    if args.json:
        print_json(result)
    else:
        fmt = getattr(bench, "format_bench", None)
        print(fmt(result) if fmt else result)
    return 0
