"""The fingerprint of the code and configuration that made a cached run row.

A run row is only comparable with rows made by the same robot: the same navigator, filter,
simulator, detector and detection model, and the same behaviour-relevant settings.  Two parts:

* ``code``: a SHA-256 over the contents of every file of the four packages (``codec``,
  ``placement``, ``runtime``, ``plumbing``: sources and the data they load: fitted detection
  tables, bundled maps and sites), except the files that only build placements or *report* on
  runs (:data:`REPORT_ONLY`: this package's statistics, plots and report, and the
  ``robot-place`` command modules); Python sources count by their syntax tree without
  docstrings.  A commit that changes only docs, tests, comments or the report keeps the code
  fingerprint, so a cache survives it; any change to what a run does (committed or not) gives
  a new one.
* ``config``: a SHA-256 of the run's settings (engine, the resolved filter configuration, the
  site's identity, the route limit, the simulator and robot defaults).

``commit`` (``git rev-parse --short HEAD``, with ``+dirty`` when the packages have uncommitted
changes) is recorded beside them, to name the code in a report; it is not compared, as the
code hash says more precisely whether the runs can mix.
"""

from __future__ import annotations

import functools
import hashlib
import json
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = ("codec", "placement", "runtime", "plumbing")
# Files that read run rows but never make them: changing them does not change a run.
REPORT_ONLY = (
    "runtime/compare/commands.py",
    "runtime/compare/comparison.py",
    "runtime/compare/experiment.py",
    "runtime/compare/fingerprint.py",
    "runtime/compare/options.py",
    "runtime/compare/plots.py",
    "runtime/compare/report.py",
    "runtime/compare/scores.py",
    "runtime/compare/stats.py",
    "runtime/compare/study.py",
    "runtime/compare/study_design.py",
    "runtime/compare/study_placements.py",
    "runtime/compare/study_report.py",
    "runtime/compare/study_stats.py",
    "runtime/compare/study_summary.py",
    "runtime/compare/run_cache.py",
    "runtime/compare/error_parts.py",
    "runtime/compare/paired_test.py",
    "runtime/compare/seed_list.py",
    "runtime/compare/two_sites.yaml",
    "runtime/simscore/route_reads.py",
    "runtime/compare/cache_check.py",
    "placement/commands/",
)
SUFFIXES = (".py", ".yaml", ".yml", ".json", ".npz", ".npy", ".pgm", ".png", ".csv", ".ino")


def _report_only(rel: str) -> bool:
    return any(rel == p or (p.endswith("/") and rel.startswith(p)) for p in REPORT_ONLY)


@functools.lru_cache(maxsize=1)
def code_hash() -> str:
    """SHA-256 (first 16 hex digits) of the behaviour-relevant package files (module doc)."""
    h = hashlib.sha256()
    for pkg in PACKAGES:
        for path in sorted((ROOT / pkg).rglob("*")):
            rel = path.relative_to(ROOT).as_posix()
            if (
                not path.is_file()
                or path.suffix not in SUFFIXES
                or "__pycache__" in rel
                or _report_only(rel)
            ):
                continue
            h.update(rel.encode() + b"\0")
            h.update(hashlib.sha256(_behaviour_bytes(path)).digest())
    return h.hexdigest()[:16]


def _behaviour_bytes(path: Path) -> bytes:
    """A file's bytes; for Python source its syntax tree without docstrings (comments are not
    in the tree), so a reworded comment or docstring keeps the fingerprint."""
    data = path.read_bytes()
    if path.suffix != ".py":
        return data
    import ast

    try:
        tree = ast.parse(data)
    except (SyntaxError, ValueError):
        return data
    for node in ast.walk(tree):
        body = getattr(node, "body", None)
        if (
            isinstance(body, list)
            and body
            and isinstance(body[0], ast.Expr)
            and isinstance(body[0].value, ast.Constant)
            and isinstance(body[0].value.value, str)
        ):
            node.body = body[1:] or [ast.Pass()]
    return ast.dump(tree).encode()


@functools.lru_cache(maxsize=1)
def commit() -> str:
    """The short commit of the working tree (``+dirty`` with uncommitted package changes), or
    ``unknown`` outside a git checkout."""
    try:
        head = subprocess.run(
            ["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"],
            capture_output=True,
            text=True,
            check=False,
            timeout=10,
        ).stdout.strip()
        if not head:
            return "unknown"
        dirty = subprocess.run(
            ["git", "-C", str(ROOT), "status", "--porcelain", "--", *PACKAGES],
            capture_output=True,
            text=True,
            check=False,
            timeout=10,
        ).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return head + ("+dirty" if dirty else "")


def config_hash(settings: dict) -> str:
    """SHA-256 (first 16 hex digits) of ``settings`` as canonical JSON."""
    text = json.dumps(settings, sort_keys=True, default=str, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def run_settings(engine: str, filter_name: str, site_id: str, waypoints: int | None) -> dict:
    """The behaviour-relevant settings of one run (what :func:`config_hash` hashes): the
    resolved filter configuration, the simulator's and robot's defaults, the site and the
    route limit, the engine (and the fast engine's physics step)."""
    from runtime.localization.config import load_filter_config
    from runtime.robot_config import default_robot_config
    from runtime.sim.config import SimConfig

    filt = load_filter_config(filter_name).model_dump(mode="json")
    out = {
        "engine": engine,
        "filter": filter_name,
        "filter_config": filt,
        "site": site_id,
        "waypoints": waypoints,
        "sim_config": _plain(SimConfig()),
        "robot": _plain(default_robot_config()),
    }
    if engine == "fast":
        from runtime.simscore.closed_loop import DEFAULT_PHYSICS_DT

        out["physics_dt"] = DEFAULT_PHYSICS_DT
    return out


def _plain(obj) -> object:
    """A config object as JSON-able data (pydantic models, dataclasses, else its repr)."""
    import dataclasses

    if hasattr(obj, "model_dump"):
        return obj.model_dump(mode="json")
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return json.loads(json.dumps(dataclasses.asdict(obj), default=str))
    return repr(obj)


def fingerprint(settings: dict) -> dict:
    """``{"code", "config", "commit"}`` of a run made now with ``settings``."""
    return {"code": code_hash(), "config": config_hash(settings), "commit": commit()}


__all__ = ["code_hash", "commit", "config_hash", "fingerprint", "run_settings"]
