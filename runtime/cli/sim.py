"""``robot-sim``: the simulated robot's tools, one subcommand per module.

Each module in :data:`SUBCOMMANDS` exposes ``register(subparsers)``, which adds its parser and
sets ``func`` (``func(args) -> int``).  A module that does not exist yet still gets a
placeholder subcommand, so ``robot-sim --help`` lists it; only running it reports the problem.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from codec.image_input import quiet_opencv
from plumbing.cli_parser import OneLineParser
from plumbing.errors import InputError

SUBCOMMANDS = [
    "runtime.cli.sim_create",
    "runtime.cli.sim_gyro",
    "runtime.cli.sim_drift",
    "runtime.cli.sim_render",
    "runtime.cli.sim_calibrate",
    "runtime.cli.sim_bench",
]

EPILOG = """examples:
  robot-sim create --placement cd.yaml --seed 3   # prints the Create's device path, serves it
  robot-sim gyro                                  # prints the gyro's device path, serves it
  robot-sim drift --seeds 5 --json                # dead-reckoning drift vs thesis Table E.1
  robot-sim render --placement cd.yaml --pose 6 2.5 0 -o frame.png
  robot-sim calibrate --json
  robot-sim bench --json
"""


def _missing(module: str, err: Exception):
    def run(args) -> int:
        print(
            f"robot-sim {args.command}: not available in this build "
            f"(module {module} could not be imported: {err})",
            file=sys.stderr,
        )
        return 2

    return run


def _name(module: str) -> str:
    return module.rsplit(".", 1)[1].removeprefix("sim_")


def build_parser(only: str | None = None) -> argparse.ArgumentParser:
    """The parser; with ``only``, import just that subcommand's module (fast start-up)."""
    p = OneLineParser(
        prog="robot-sim",
        description="The simulated iRobot Create 1 + ITG-3200 gyro + webcams of the thesis robot.",
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    sub = p.add_subparsers(dest="command", metavar="COMMAND")
    for module in SUBCOMMANDS:
        if only is not None and _name(module) != only:
            continue
        try:
            mod = importlib.import_module(module)
        except ImportError as err:
            if getattr(err, "name", None) != module:
                raise  # the module exists but is broken: show that, don't hide it
            q = sub.add_parser(_name(module), help=f"(not available: {module} is missing)")
            q.set_defaults(func=_missing(module, err), placeholder=True)
            continue
        mod.register(sub)
    return p


def main(argv: list[str] | None = None) -> int:
    quiet_opencv()  # our one-line errors only, no OpenCV log lines around them
    argv = list(sys.argv[1:] if argv is None else argv)
    names = {_name(m) for m in SUBCOMMANDS}
    only = argv[0] if argv and argv[0] in names else None
    parser = build_parser(only)
    args, extra = parser.parse_known_args(argv)
    if extra and not getattr(args, "placeholder", False):
        parser.error(f"unrecognized arguments: {' '.join(extra)}")
    if not getattr(args, "func", None):
        parser.print_help(sys.stderr)
        return 2
    try:
        return int(args.func(args) or 0)
    except InputError as err:
        print(str(err), file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
