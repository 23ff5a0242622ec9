"""The on-disk cache of run rows: one small JSON per (engine, site, filter, placement markers,
seed), written atomically the moment its run finishes, so a long experiment runs in pieces and
a rerun skips what is done.

Layout: ``CACHE/<engine>/<site>/<filter>/<placement>-<marker key>/s<seed>.json``, holding::

    {"format": 1, "key": {...the task...}, "fingerprint": {"code", "config", "commit"},
     "row": {...the run row of runtime.compare.outcomes...}, "cost": {"wall_s", "cpu_s"}}

An entry is *valid* when its key is the task's and its fingerprint's ``code`` and ``config``
are the current ones (:mod:`runtime.compare.fingerprint`); *stale* when the fingerprint
differs (made by other code or settings: never mixed in silently, the caller refuses or
reports it); a file that is not such an entry (truncated, edited, not JSON, values out of
range) is refused with one :class:`InputError` naming the file and the field.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

from pydantic import BaseModel, ConfigDict, Field

from plumbing.atomic import atomic_write_text
from plumbing.errors import InputError

FORMAT = 1
MAX_ENTRY_BYTES = 1 << 20
MAX_WAYPOINTS = 10_000
MAX_COUNT = 10**6


@dataclass(frozen=True)
class Task:
    """One run to make: ``placement`` is the label, ``marker_key`` its identity."""

    engine: str
    site: str
    placement: str
    marker_key: str
    filter: str
    seed: int
    phase: str = "main"

    def key(self) -> dict:
        return {
            "engine": self.engine,
            "site": self.site,
            "placement": self.placement,
            "marker_key": self.marker_key,
            "filter": self.filter,
            "seed": self.seed,
        }

    def relpath(self) -> Path:
        return (
            Path(self.engine)
            / self.site
            / self.filter
            / f"{self.placement}-{self.marker_key}"
            / f"s{self.seed}.json"
        )


class _Strict(BaseModel):
    model_config = ConfigDict(extra="ignore")


class WaypointRow(_Strict):
    waypoint: int = Field(ge=0, le=MAX_WAYPOINTS)
    error_m: float | None = Field(None, ge=0.0, le=1e6)
    bumps: int = Field(0, ge=0, le=MAX_COUNT)
    legs: int = Field(0, ge=0, le=MAX_COUNT)


class RunRow(_Strict):
    seed: int
    ok: bool
    reason: str = Field("", max_length=1000)
    failed_at: int = Field(-1, ge=-1, le=MAX_WAYPOINTS)
    reached: int = Field(ge=0, le=MAX_WAYPOINTS)
    n_waypoints: int = Field(ge=1, le=MAX_WAYPOINTS)
    bumps: int = Field(0, ge=0, le=MAX_COUNT)
    legs: int = Field(0, ge=0, le=MAX_COUNT)
    waypoints: list[WaypointRow] = Field(max_length=MAX_WAYPOINTS)


class Fingerprint(_Strict):
    code: str = Field(max_length=64)
    config: str = Field(max_length=64)
    commit: str = Field("unknown", max_length=64)


class Cost(_Strict):
    wall_s: float = Field(ge=0.0, le=1e7)
    cpu_s: float = Field(ge=0.0, le=1e7)
    # seconds in the filter (fast runs: the report's bound on the engines' ratio); entries
    # written before it was recorded have none
    filter_s: float | None = Field(None, ge=0.0, le=1e7)


class Entry(BaseModel):
    model_config = ConfigDict(extra="forbid")
    format: int
    key: dict
    fingerprint: Fingerprint
    row: RunRow
    cost: Cost


@dataclass
class Cached:
    """A read entry: its row (plain dict, as the report wants it), cost and fingerprint."""

    row: dict
    cost: dict
    fingerprint: dict
    stale: bool


class RunCache:
    def __init__(self, root: str | Path) -> None:
        self.root = Path(root)

    def path(self, task: Task) -> Path:
        return self.root / task.relpath()

    def read(self, task: Task, current: dict) -> Cached | None:
        """The entry of ``task`` (``None`` if absent); ``current`` is the fingerprint a run
        made now would have.  Raises InputError for a file that is not a valid entry."""
        from placement.validation import validate
        from plumbing.yaml_input import read_bounded

        path = self.path(task)
        if not path.exists():
            return None
        raw = read_bounded(path, MAX_ENTRY_BYTES, "cached run")
        try:
            data = json.loads(raw.decode("utf-8"), parse_constant=_refuse_constant)
        except (UnicodeDecodeError, ValueError) as err:
            raise InputError(
                path, f"corrupt cache file ({_first(err)}); delete it to rerun the run"
            ) from None
        if not isinstance(data, dict):
            raise InputError(path, "corrupt cache file (not a JSON object)")
        entry = validate(Entry, data, path)
        if entry.format != FORMAT:
            raise InputError(path, f"cache format {entry.format}, expected {FORMAT}", "format")
        want = task.key()
        for k, v in want.items():
            if entry.key.get(k) != v:
                raise InputError(path, f"holds {entry.key.get(k)!r}, expected {v!r}", f"key.{k}")
        row = entry.row
        if row.seed != task.seed:
            raise InputError(path, f"row of seed {row.seed}, expected {task.seed}", "row.seed")
        if row.reached > row.n_waypoints:
            raise InputError(path, "more waypoints reached than the route has", "row.reached")
        fp = entry.fingerprint.model_dump()
        stale = fp["code"] != current["code"] or fp["config"] != current["config"]
        out = dict(
            row.model_dump(),
            placement=task.placement,
            filter=task.filter,
            source=f"{task.engine} (cached)",
        )
        return Cached(out, entry.cost.model_dump(), fp, stale)

    def write(
        self,
        task: Task,
        row: dict,
        fingerprint: dict,
        wall_s: float,
        cpu_s: float,
        filter_s: float | None = None,
    ) -> Path:
        keep = {k: row[k] for k in RunRow.model_fields if k in row}
        cost = {"wall_s": round(float(wall_s), 3), "cpu_s": round(float(cpu_s), 3)}
        if filter_s is not None:
            cost["filter_s"] = round(float(filter_s), 4)
        entry = {
            "format": FORMAT,
            "key": task.key(),
            "fingerprint": fingerprint,
            "row": keep,
            "cost": cost,
        }
        text = json.dumps(entry, indent=1, allow_nan=False, default=_finite) + "\n"
        return atomic_write_text(self.path(task), text)


def _finite(v):
    f = float(v)
    if not math.isfinite(f):
        raise ValueError("non-finite value in a run row")
    return f


def _refuse_constant(name: str):
    raise ValueError(f"{name} is not a number a run row may hold")


def _first(err: BaseException) -> str:
    return str(err).splitlines()[0][:200] if str(err) else type(err).__name__


__all__ = ["Cached", "RunCache", "Task"]
