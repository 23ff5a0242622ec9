"""``robot-place``: the offline placement tool (sites, candidates, optimizers, scores, sweeps).

Each subcommand lives in its own module under :mod:`placement.commands` and exposes
``register(subparsers)``; this module only discovers them, so a later subcommand (``compare``,
``experiment``) is one new file.  Bad input of any kind ends in ONE line on stderr and exit 2.
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys
from collections.abc import Callable
from typing import Any

from codec.image_input import quiet_opencv
from placement import commands
from plumbing.cli_parser import OneLineParser
from plumbing.errors import InputError
from plumbing.registry import Registry, reason
from plumbing.registry import log as plugin_log

# Shown in this order in --help; any other module in placement.commands follows, sorted.
ORDER = ("generate", "candidates", "optimize", "score", "render", "sweep", "bench", "reuleaux")

EPILOG = """examples:
  robot-place generate --seed 7 -o site.yaml
  robot-place candidates site.yaml --sample 0.15
  robot-place optimize site.yaml --algorithm gh -k 19 -o gh.yaml
  robot-place score gh.yaml --scorer all
  robot-place render cd.yaml -o cd.png          # bundled ECS placements: cd, gh, uniform, none
  robot-place sweep --maps 0-29 --runs 30 -o sweep/
  robot-place bench --json
"""


def command_modules() -> list[str]:
    found = [m.name for m in pkgutil.iter_modules(commands.__path__) if not m.name.startswith("_")]
    known = [n for n in ORDER if n in found]
    return known + sorted(n for n in found if n not in ORDER)


def build_parser() -> argparse.ArgumentParser:
    parser = OneLineParser(
        prog="robot-place",
        description="Place RCTag markers on a site's walls so a robot can localize along its "
        "route (thesis ch. 3-4): candidates, patch scores, the UP/HC/SA/CD/GH optimizers, "
        "renders, the simulation sweep and the speed benchmark.",
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name in command_modules():
        importlib.import_module(f"placement.commands.{name}").register(sub)
    _register_plugins(sub)
    return parser


PLUGIN_GROUP = "rctag_robot.place_commands"
# Subcommands other packages provide (``compare``, ``experiment`` from ``runtime``): each entry
# point names a ``register(subparsers)``.  Loaded by name only, so ``placement`` never imports
# ``runtime``.
PLACE_COMMANDS: Registry[Callable[[Any], None]] = Registry(PLUGIN_GROUP, "robot-place command")


def _register_plugins(sub) -> None:
    """Add the plug-in subcommands.  One that fails to load (or to register) is named in one
    warning line and stays a subcommand that says why in one error line (exit 2), so the
    built-ins, ``--help`` and the other plug-ins keep working."""
    known = set(sub.choices)
    broken = PLACE_COMMANDS.broken()
    for name in PLACE_COMMANDS.names():
        if name in known:
            continue
        try:
            PLACE_COMMANDS.get(name)(sub)
        except Exception as err:  # its own bug: the registry's one warning line, then as broken
            broken[name] = reason(err)
            plugin_log.warning("%s: %s %r failed to register: %s", PLUGIN_GROUP,
                               PLACE_COMMANDS.kind, name, broken[name])  # fmt: skip
    for name, why in sorted(broken.items()):
        if name not in set(sub.choices):
            p = sub.add_parser(name, help=f"(unavailable: {why})", add_help=False)
            p.add_argument("rest", nargs=argparse.REMAINDER)
            p.set_defaults(func=_unavailable(name, why))


def _unavailable(name: str, why: str) -> Callable[[argparse.Namespace], int]:
    def run(args: argparse.Namespace) -> int:
        raise InputError("<arg>", f"{PLACE_COMMANDS.kind} {name!r} is unavailable: {why}", name)

    return run


def main(argv: list[str] | None = None) -> int:
    quiet_opencv()  # our one-line errors only, no OpenCV log lines around them
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as stop:  # --help, or a usage error already printed as one line
        return int(stop.code or 0) if not isinstance(stop.code, str) else 2
    try:
        return int(args.func(args) or 0)
    except InputError as err:
        print(str(err), file=sys.stderr)  # one line: InputError escapes control characters
        return 2
    except BrokenPipeError:  # `robot-place ... | head`: before OSError, it is one
        return 0
    except OSError as err:  # an output the checks could not foresee (disk full, read-only)
        where = err.filename or "<output>"
        print(InputError(where, f"cannot write: {err.strerror or err}"), file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("robot-place: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    raise SystemExit(main())
