"""Helpers shared by the ``robot-place`` subcommands: argument checks, output checks, JSON on
stdout, the site files of ``generate``.  CLI code only: no library module imports it."""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import tempfile
from pathlib import Path

from placement.algorithms import OPTIMIZERS
from plumbing.errors import InputError

# What ``--scorer all`` means: the built-in patch scorers and ``ekf`` (the default filter's
# expected position sigma), all fast (``ekf``: 0.01-0.02 ms on ECS).  Other plug-ins (e.g. the
# simulation scorer ``sim``, minutes per call) are used only when named.
BUILTIN_SCORERS = ("set", "thesis-count", "adjacent", "max-patch", "ekf")


def add_subparser(subparsers, name: str, help: str, epilog: str) -> argparse.ArgumentParser:
    return subparsers.add_parser(
        name,
        help=help,
        description=help,
        epilog=epilog,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )


# --- argument checks (InputError("<arg>", ...), so they print as one line) -----------------------
def check_fraction(value: float, flag: str = "--sample") -> float:
    if not (math.isfinite(value) and 0.0 < value <= 1.0):
        raise InputError("<arg>", f"must be a fraction in (0, 1], got {value!r}", flag)
    return float(value)


def check_k(k: int, n_candidates: int, source: str = "<arg>") -> int:
    if k <= 0:
        raise InputError(source, f"must be a positive number of markers, got {k}", "-k")
    if k > n_candidates:
        raise InputError(
            source, f"k={k} is more than the {n_candidates} candidate poses on this site", "-k"
        )
    return k


def check_algorithm(name: str) -> str:
    OPTIMIZERS.get(name, field="--algorithm")  # unknown, or a plug-in that failed to load
    return name


def check_scorer(name: str, allow_all: bool = False) -> list[str]:
    """A scorer name, or ``all`` when allowed; returns the list of names to use."""
    from placement.scoring import SCORERS, available_scorers

    names = list(available_scorers())
    if allow_all and name == "all":
        return [n for n in BUILTIN_SCORERS if n in names]
    if name in SCORERS.broken():  # a plug-in that failed to load: say why, not "unknown"
        raise InputError("<arg>", str(SCORERS.problem(name)), "--scorer")
    if name not in names:
        extra = ", all" if allow_all else ""
        raise InputError(
            "<arg>", f"unknown scorer {name!r} (choose from {', '.join(names)}{extra})", "--scorer"
        )
    return [name]


# --- output ---------------------------------------------------------------------------------------
def check_output_dir(path: Path, flag: str = "-o") -> Path:
    """An output file path whose folder exists and which is not a directory or device (checked
    before the work, so a long optimization never ends in a refused output)."""
    from plumbing.atomic import check_replaceable

    path = Path(path)
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.is_dir():
        raise InputError(path, f"output folder {parent} does not exist", flag)
    return check_replaceable(path, flag)


def print_json(obj) -> None:
    from plumbing.json_default import json_default

    json.dump(obj, sys.stdout, indent=2, default=json_default)
    sys.stdout.write("\n")


# --- sites, problems, placements ------------------------------------------------------------------
def save_site_atomic(site, path: Path):
    """Write a site YAML and its map files all-or-nothing; returns the site with its new path."""
    import dataclasses
    import shutil

    from plumbing.atomic import check_replaceable

    path = check_output_dir(Path(path))
    parent = path.parent if str(path.parent) else Path(".")
    for target in (path, parent / f"{path.stem}_map.yaml", parent / f"{path.stem}_map.pgm"):
        check_replaceable(target, "-o")  # never rename over a directory or a device node
    tmpdir = Path(tempfile.mkdtemp(prefix=f".{path.name}.", dir=parent))
    try:
        site.save(tmpdir / path.name)
        files = sorted(tmpdir.iterdir(), key=lambda p: p.name == path.name)  # site YAML last
        for f in files:
            os.replace(f, parent / f.name)
    finally:
        shutil.rmtree(tmpdir, ignore_errors=True)
    final = path.resolve()
    return dataclasses.replace(site, path=final, map_path=final.with_name(final.stem + "_map.yaml"))
