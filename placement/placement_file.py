"""A placement: the markers put on a site's walls, and how they were chosen.

Placement YAML (the site path is relative to this file, or ``bundled:NAME`` for a site that
ships with the package, e.g. ``bundled:ecs``)::

    site: ../sites/ecs/site.yaml
    markers:
      - {id: 17, x: 3.25, y: 1.05, theta: 1.5708}   # theta: facing direction, rad, map frame
    provenance:
      algorithm: cd          # up | hc | sa | cd | gh | manual | none | ...
      params: {restarts: 8}
      seed: 3
      sample_fraction: 0.05
      score: 5456.0
      scorer: set

A marker must sit on free space within ``WALL_TOLERANCE_M`` of a wall (non-free cell), face into
free space, use a valid RCTag code and not repeat another marker's ID.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from pydantic import BaseModel, ConfigDict, Field, field_validator

from placement.occupancy import read_yaml
from placement.site import MAX_COORD_M, Site, load_site, wall_distance
from placement.validation import one_line, validate
from plumbing.atomic import write_atomic
from plumbing.errors import InputError
from plumbing.yaml_input import check_regular_file, resolve_path

MAX_MARKERS = 4096
MAX_THETA_RAD = 4.0 * math.pi
WALL_TOLERANCE_M = 0.20
_DATA_DIR = Path(__file__).parent / "data"
BUNDLED_DIR = _DATA_DIR / "placements"
# A placement outside the package names a bundled site by name, not by a path into the
# package: such a path breaks when the repository moves or the package is installed elsewhere
# (a report folder built in one place and committed in another did, before this).
BUNDLED_SITES_DIR = _DATA_DIR / "sites"
BUNDLED_SITE_PREFIX = "bundled:"


class MarkerSpec(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)
    # strict: YAML ``true`` or ``3.0`` is not a tag ID (lax pydantic would read them as 1 and 3).
    id: int = Field(ge=0, le=4095, strict=True)
    x: float = Field(ge=-MAX_COORD_M, le=MAX_COORD_M)
    y: float = Field(ge=-MAX_COORD_M, le=MAX_COORD_M)
    theta: float

    @field_validator("theta")
    @classmethod
    def _radians(cls, v: float) -> float:
        # Degrees written by mistake (90, 270) would silently be read as radians.
        if abs(v) > MAX_THETA_RAD:
            raise ValueError(f"theta is in radians and must be within +-4*pi, got {v:g}")
        return v


class ProvenanceSpec(BaseModel):
    model_config = ConfigDict(extra="allow")
    algorithm: str = "manual"
    params: dict[str, Any] = Field(default_factory=dict)
    seed: int | None = None
    sample_fraction: float | None = None
    score: float | None = None
    scorer: str | None = None


class PlacementSpec(BaseModel):
    model_config = ConfigDict(extra="forbid")
    site: str = Field(min_length=1, max_length=4096)
    markers: list[MarkerSpec] = Field(default_factory=list, max_length=MAX_MARKERS)
    provenance: ProvenanceSpec = ProvenanceSpec()


@dataclass(frozen=True)
class Marker:
    id: int
    x: float
    y: float
    theta: float


@dataclass
class Placement:
    site: Site
    markers: list[Marker]
    provenance: dict = field(default_factory=dict)
    path: Path | None = None

    @property
    def ids(self) -> np.ndarray:
        return np.array([m.id for m in self.markers], dtype=np.int64)

    def poses(self) -> np.ndarray:
        """(M, 3) array of x, y, theta."""
        if not self.markers:
            return np.zeros((0, 3))
        return np.array([[m.x, m.y, m.theta] for m in self.markers], dtype=np.float64)

    def to_yaml_dict(self, site_ref: str) -> dict:
        return {
            "site": site_ref,
            "markers": [
                {
                    "id": int(m.id),
                    "x": round(float(m.x), 4),
                    "y": round(float(m.y), 4),
                    "theta": round(float(m.theta), 6),
                }
                for m in self.markers
            ],
            "provenance": _plain(self.provenance),
        }

    def save(self, path: str | Path) -> Path:
        """Write atomically (temp file then rename) so a failure leaves no half file."""
        path = Path(path)
        if self.site.path is None:
            raise ValueError("the site must be saved before a placement that refers to it")
        site_ref = site_reference(self.site.path, path)
        text = yaml.safe_dump(self.to_yaml_dict(site_ref), sort_keys=False)
        return write_atomic(path, lambda tmp: tmp.write_text(text, encoding="utf-8"))


def site_reference(site_path: str | Path, placement_path: str | Path) -> str:
    """How a placement file at ``placement_path`` names the site saved at ``site_path``:
    ``bundled:NAME`` for a bundled site referred to from outside the package, else the path
    relative to the placement's folder (a bundled placement keeps ``../sites/ecs/site.yaml``)."""
    import os

    target = Path(site_path).resolve()
    here = Path(placement_path).resolve().parent
    name = bundled_site_name(target)
    if name is not None and not here.is_relative_to(_DATA_DIR.resolve()):
        return BUNDLED_SITE_PREFIX + name
    return os.path.relpath(target, here)


def bundled_site_name(site_path: str | Path) -> str | None:
    """``NAME`` when ``site_path`` is a bundled site's ``site.yaml``, else ``None``."""
    target = Path(site_path).resolve()
    root = BUNDLED_SITES_DIR.resolve()
    if target.name == "site.yaml" and target.parent.parent == root:
        return target.parent.name
    return None


def bundled_site_path(name: str, source: str | Path) -> Path:
    """The ``site.yaml`` of the bundled site ``name``; InputError (naming ``source``'s ``site``
    field) if there is none."""
    names = sorted(p.parent.name for p in BUNDLED_SITES_DIR.glob("*/site.yaml"))
    if name not in names:  # also refuses "..", "/" and the like: only listed names pass
        raise InputError(
            source,
            f"no bundled site {name!r} (bundled: {', '.join(names) or 'none'})",
            "site",
        )
    return BUNDLED_SITES_DIR / name / "site.yaml"


def _plain(obj):
    """Convert numpy scalars/arrays so yaml.safe_dump can write them."""
    if isinstance(obj, dict):
        return {str(k): _plain(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_plain(v) for v in obj]
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    return obj


_SHADOW_NOTICES: set[str] = set()


def _notice_shadowing(p: Path) -> None:
    """One line on stderr (once per file and process) when a bare name such as ``cd.yaml``
    finds a local file while a bundled placement has the same name: the user may mean either."""
    import sys

    if p.parent != Path("."):
        return  # a path with a folder says which file it means
    for cand in (BUNDLED_DIR / p.name, BUNDLED_DIR / f"{p.name}.yaml"):
        if cand.is_file() and cand.resolve() != p.resolve() and str(p) not in _SHADOW_NOTICES:
            _SHADOW_NOTICES.add(str(p))
            print(
                f"{one_line(str(p))}: using this local file, not the bundled placement of the "
                f"same name ({cand})",
                file=sys.stderr,
            )
            return


def resolve_placement_path(name: str | Path) -> Path:
    """A path if it exists, else a bundled placement of that name (``cd.yaml`` or ``cd``)."""
    if not str(name) or "\x00" in str(name):
        raise InputError(repr(str(name)), "not a placement file name")
    shown = one_line(str(name))  # a name from the command line may hold a newline
    p = Path(name)
    if p.is_file():
        _notice_shadowing(p)
        return p
    for cand in (BUNDLED_DIR / p.name, BUNDLED_DIR / f"{p.name}.yaml"):
        if p.parent == Path(".") and cand.is_file():
            return cand
    bundled = ", ".join(sorted(q.name for q in BUNDLED_DIR.glob("*.yaml"))) or "none"
    raise InputError(shown, f"placement not found (not a file, nor bundled: {bundled})")


def load_placement(name: str | Path, check_walls: bool = True) -> Placement:
    """Load and validate a placement YAML, by path or by bundled name."""
    path = resolve_placement_path(name)
    spec = validate(PlacementSpec, read_yaml(path, "placement"), path)
    if spec.site.startswith(BUNDLED_SITE_PREFIX):
        site_path = bundled_site_path(spec.site[len(BUNDLED_SITE_PREFIX) :], path)
    else:
        site_path = resolve_path(path.parent / spec.site, path, "site")
    try:
        check_regular_file(site_path, "site")
    except InputError as err:
        raise InputError(path, f"{err.problem}: {site_path}", "site") from None
    site = load_site(site_path)
    markers = [Marker(m.id, m.x, m.y, m.theta) for m in spec.markers]
    check_markers(site, markers, path, check_walls=check_walls)
    return Placement(
        site, markers, spec.provenance.model_dump(), resolve_path(path, path, "placement")
    )


def check_markers(
    site: Site, markers: list[Marker], source: str | Path, check_walls: bool = True
) -> None:
    """Raise InputError (naming ``markers.<i>``) for a duplicate or bad ID, a marker off the
    map, off a wall, or facing into the wall."""
    from codec import is_valid_id

    seen: dict[int, int] = {}
    occ = site.map
    dist = wall_distance(occ) if check_walls and markers else None
    for i, m in enumerate(markers):
        f = f"markers.{i}"
        if m.id in seen:
            raise InputError(
                source, f"duplicate tag ID {m.id} (also markers.{seen[m.id]})", f"{f}.id"
            )
        seen[m.id] = i
        if not is_valid_id(m.id):
            raise InputError(source, f"tag ID {m.id} is a bad RCTag code (never issued)", f"{f}.id")
        row, col = occ.world_to_cell(m.x, m.y)
        if not occ.in_bounds(row, col):
            raise InputError(source, f"marker at ({m.x:.2f}, {m.y:.2f}) is off the map", f)
        if dist is None:
            continue
        if not occ.free[row, col] or dist[row, col] > WALL_TOLERANCE_M + occ.resolution:
            raise InputError(
                source,
                f"marker at ({m.x:.2f}, {m.y:.2f}) is not on a wall (must be on free space "
                f"within {WALL_TOLERANCE_M} m of a wall)",
                f,
            )
        # It must face into free space: a point 2 cells ahead is free.
        step = 2.0 * occ.resolution + 0.05
        ax, ay = m.x + step * math.cos(m.theta), m.y + step * math.sin(m.theta)
        if not occ.is_free_xy(ax, ay):
            raise InputError(
                source, "marker faces into the wall, not into free space", f"{f}.theta"
            )
