"""What the analysis commands (``error_parts``, ``paired_test``) share: their run options
(:func:`add_run_options`) and their ending (:func:`run_json_command`: refuse a bad ``-o``
before any run, do the work, print the table or the JSON, then write the JSON).

Hours of runs must not end in a traceback because the output path was a directory, and a report
must be printed before an unwritable file is reported.  Bad input is one line and exit 2.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable
from pathlib import Path

from plumbing.errors import InputError

MAX_JOBS = 64


def add_run_options(
    ap, seeds: str, engine: str, seeds_note: str = "", output_note: str = ""
) -> None:
    """``--seeds``, ``--engine``, ``--jobs``, ``--json`` and ``-o``, with these defaults."""
    other = "fast" if engine == "robot-run" else "robot-run"
    ap.add_argument("--seeds", default=seeds, help=f"run seeds (default {seeds}{seeds_note})")
    ap.add_argument("--engine", default=engine, help=f"{engine} (default) or {other}")
    ap.add_argument("--jobs", type=int, default=2, help="worker processes (default 2)")
    ap.add_argument("--json", action="store_true", help="print JSON instead of the table")
    ap.add_argument("-o", "--output", help=f"also write the JSON{output_note} here")


def shown_path(path: str | Path) -> str:
    """The path as an output names it: relative to the working folder when inside it (a
    committed output must not name the machine it was made on)."""
    try:
        return str(Path(path).resolve().relative_to(Path.cwd().resolve()))
    except ValueError:
        return str(path)


def say(message: str) -> None:
    """A progress line of a long analysis, on stderr (stdout carries the table or JSON)."""
    print(message, file=sys.stderr)


def run_json_command(
    args: argparse.Namespace, work: Callable[[], dict], report: Callable[[dict], str]
) -> int:
    """``work()`` (after checking ``args.output`` and ``args.jobs``, the options of
    :func:`add_run_options`), its report or JSON (``args.json``) printed, and its JSON written
    atomically to ``args.output``; the exit status."""
    from plumbing.atomic import atomic_write_text, check_replaceable

    output, as_json, jobs = args.output, args.json, args.jobs

    try:
        if output:  # before hours of runs, not after them
            check_replaceable(output)
        if not 1 <= jobs <= MAX_JOBS:
            raise InputError("<arg>", f"--jobs must be 1..{MAX_JOBS}, got {jobs}", "jobs")
        out = work()
    except InputError as err:
        print(str(err), file=sys.stderr)
        return 2
    text = json.dumps(out, indent=1)
    print(text if as_json else report(out))
    if output:
        try:
            atomic_write_text(output, text + "\n")
        except OSError as err:
            print(f"{output}: output: cannot write ({err.strerror or err})", file=sys.stderr)
            return 2
    return 0
