"""``robot-place bench``: the speed goals of issue §9, ours vs the thesis-faithful baseline."""

from __future__ import annotations

from placement.commands._common import add_subparser

EPILOG = """Prints medians side by side (ours vs baseline in the same run) and their ratios.

examples:
  robot-place bench
  robot-place bench --json > bench.json
"""


def register(subparsers) -> None:
    p = add_subparser(subparsers, "bench", "benchmark the scorer and the optimizers", EPILOG)
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=run)


def run(args) -> int:
    from placement.bench import run_bench

    run_bench(json=args.json)
    return 0
