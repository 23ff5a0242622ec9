"""Helpers shared by the ``robot-place`` subcommands: argument checks, progress, atomic output."""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import tempfile
import time
from pathlib import Path

from plumbing.errors import InputError

ALGORITHMS = ("up", "hc", "sa", "cd", "gh")
# What ``--scorer all`` means: the built-in patch scorers, all fast.  Plug-in scorers (e.g. the
# simulation scorer ``sim``, minutes per call) are used only when named.
BUILTIN_SCORERS = ("set", "thesis-count", "adjacent", "max-patch")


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
    if name not in ALGORITHMS:
        raise InputError(
            "<arg>",
            f"unknown algorithm {name!r} (choose from {', '.join(ALGORITHMS)})",
            "--algorithm",
        )
    return name


def check_scorer(name: str, allow_all: bool = False) -> list[str]:
    """A scorer name, or ``all`` when allowed; returns the list of names to use."""
    from placement.scoring import available_scorers

    names = list(available_scorers())
    if allow_all and name == "all":
        return [n for n in BUILTIN_SCORERS if n in names]
    if name not in names:
        extra = ", all" if allow_all else ""
        raise InputError(
            "<arg>", f"unknown scorer {name!r} (choose from {', '.join(names)}{extra})", "--scorer"
        )
    return [name]


def parse_params(items: list[str] | None) -> dict:
    """``--param name=value`` pairs; values parsed as JSON when possible (numbers, bools)."""
    out: dict = {}
    for item in items or []:
        if "=" not in item:
            raise InputError("<arg>", f"expected NAME=VALUE, got {item!r}", "--param")
        k, v = item.split("=", 1)
        try:
            value = json.loads(v)
        except json.JSONDecodeError:
            value = v
        # json.loads takes NaN and Infinity, which no optimizer parameter means.
        if isinstance(value, float) and not math.isfinite(value):
            raise InputError("<arg>", f"{k.strip()} must be finite, got {v!r}", "--param")
        out[k.strip()] = value
    return out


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


def atomic_write_bytes(path: Path, data: bytes) -> Path:
    """Write to a temp file in the same folder, then rename: no half file on failure."""
    from plumbing.atomic import write_atomic

    return write_atomic(path, lambda tmp: tmp.write_bytes(data), suffix=".tmp")


def atomic_write_text(path: Path, text: str) -> Path:
    return atomic_write_bytes(path, text.encode("utf-8"))


def print_json(obj) -> None:
    json.dump(obj, sys.stdout, indent=2, default=_json_default)
    sys.stdout.write("\n")


def _json_default(o):
    import numpy as np

    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, Path):
        return str(o)
    raise TypeError(f"not JSON serializable: {type(o).__name__}")


class Progress:
    """A throttled progress line on stderr: ``label: 45% (864/1920) 1.2 s``.

    Call it as ``progress(done, total)``; extra positional/keyword arguments are ignored so it
    fits any optimizer's callback.  On a terminal it redraws one line; otherwise it prints a line
    at most every ``every`` seconds (and at the end), so logs stay short.  ``quiet_for`` keeps a
    phase silent for its first seconds: one that ends sooner (or fails on bad input, whose
    error must stay the only line) prints nothing.
    """

    def __init__(
        self, label: str, enabled: bool = True, every: float | None = None, quiet_for: float = 0.0
    ):
        self.label = label
        self.enabled = enabled
        self.quiet_for = float(quiet_for)
        self.shown = False
        self.tty = sys.stderr.isatty()
        self.every = every if every is not None else (0.2 if self.tty else 5.0)
        self.t0 = time.perf_counter()
        self.last = -1e9
        self.finished = False

    def __call__(self, done, total=None, *args, **kwargs) -> None:
        if not self.enabled:
            return
        now = time.perf_counter()
        end = total is not None and done >= total
        if end and self.finished:
            return
        if not self.shown and now - self.t0 < self.quiet_for:
            return
        self.shown = True
        if not end and now - self.last < self.every:
            return
        self.last = now
        if total:
            pct = 100.0 * done / total
            msg = f"{self.label}: {pct:5.1f}% ({done}/{total}) {now - self.t0:.1f} s"
        else:
            msg = f"{self.label}: {done} {now - self.t0:.1f} s"
        if self.tty:
            sys.stderr.write("\r" + msg + ("\n" if end else ""))
        else:
            sys.stderr.write(msg + "\n")
        sys.stderr.flush()
        self.finished = end

    def close(self) -> None:
        if self.enabled and self.tty and self.shown and not self.finished:
            sys.stderr.write("\n")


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


def make_problem(site, poses, progress: bool = False):
    """The :class:`PlacementProblem` of ``site`` with candidate poses ``(N, 3)``; ``progress``
    shows the visibility precompute on stderr."""
    import numpy as np

    from placement.problem import PlacementProblem

    bar = Progress(f"visibility of {len(poses)} candidates", enabled=progress)
    try:
        return PlacementProblem.from_site(
            site, candidates=np.asarray(poses, dtype=float).reshape(-1, 3), progress=bar
        )
    finally:
        bar.close()


PHASE_QUIET_S = 2.0  # the candidates phase says nothing unless it runs longer (big real maps)


def find_candidates(site, fraction, seed=None, progress: bool = False):
    """:func:`placement.candidates.candidate_poses` on the site's map, with its steps shown on
    stderr when ``progress`` (seconds on a large real map)."""
    from placement.candidates import candidate_poses

    rows, cols = site.map.shape
    bar = Progress(
        f"wall-edge candidates on {rows}x{cols} cells", enabled=progress, quiet_for=PHASE_QUIET_S
    )
    try:
        return candidate_poses(site.map, fraction, seed=seed, progress=bar)
    finally:
        bar.close()


def assign_tag_ids(k: int):
    """The first ``k`` issuable RCTag IDs (``codec.valid_ids()``, ascending).

    Every issuable code has the same minimum Hamming distance (6) to all other codes and
    rotations, so no choice among them is more robust; ascending IDs are the simplest.
    """
    import codec

    ids = codec.valid_ids()
    if k > len(ids):
        raise InputError("<arg>", f"only {len(ids)} valid RCTag IDs exist, asked for {k}", "-k")
    return [int(i) for i in ids[:k]]


def grid_poses(site, poses):
    """Marker poses with x, y snapped to the centre of their map cell (theta unchanged).

    The score lives on the grid (§3.2: markers are grid points), and the line-of-sight trace
    from a point exactly at a cell centre passes exactly through cell corners; a placement file
    stores x, y rounded to 0.1 mm, which moves them by ~1e-15 m and can flip those corner cases.
    :mod:`placement.visibility` now snaps every marker origin itself, so scoring needs no call
    to this any more; it stays for callers that want the snapped coordinates themselves
    (``runtime.compare.scores`` imports it).
    """
    import numpy as np

    p = np.array(poses, dtype=float).reshape(-1, 3)
    if len(p):
        r, c = site.map.world_to_cell(p[:, 0], p[:, 1])
        x, y = site.map.cell_to_world(r, c)
        p[:, 0], p[:, 1] = x, y
    return p
