"""A site: an occupancy map, the robot's route of waypoints, and the marker visibility model.

Site YAML (paths are relative to the YAML file)::

    name: ecs
    map: map.yaml                 # ROS map_server YAML
    start: [1.0, 2.0, 0.0]        # optional x, y, theta (rad); default: first waypoint,
                                  # heading toward the second
    route:                        # ordered waypoints in metres, map frame
      - [1.0, 2.0]
      - [4.0, 2.0]
    marker_model:                 # thesis §3.3.4 defaults
      alpha_deg: 30               # half-angle of the annulus sector
      r: 0.7                      # minimum range, m
      R: 4.5                      # maximum range, m
      tag_size: 0.155             # printed tag width, m
      mount_height: 0.30          # height of the tag centre above the floor, m
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml
from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from placement.occupancy import FREE, OccupancyMap, read_yaml
from placement.validation import validate
from plumbing.atomic import write_atomic
from plumbing.errors import InputError
from plumbing.yaml_input import check_regular_file, resolve_path

MAX_WAYPOINTS = 10_000
MAX_COORD_M = 1e6  # beyond this, cell indices overflow; no site is 1000 km across


class MarkerModelSpec(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)
    alpha_deg: float = Field(30.0, gt=0.0, le=180.0, description="half-angle, (0, 180] degrees")
    r: float = Field(0.7, ge=0.0)
    R: float = Field(4.5, gt=0.0, le=100.0)
    tag_size: float = Field(0.155, gt=0.0, le=5.0)
    mount_height: float = Field(0.30, ge=0.0, le=10.0)

    @model_validator(mode="after")
    def _ranges(self):
        if self.r >= self.R:
            raise ValueError(f"r ({self.r}) must be smaller than R ({self.R})")
        return self


class SiteSpec(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)
    name: str = Field("site", max_length=200)
    map: str = Field(min_length=1, max_length=4096)
    start: list[float] | None = None
    route: list[list[float]] = Field(min_length=1, max_length=MAX_WAYPOINTS)
    marker_model: MarkerModelSpec = MarkerModelSpec()

    @field_validator("route")
    @classmethod
    def _pairs(cls, v):
        for i, p in enumerate(v):
            if len(p) != 2 or not all(abs(c) <= MAX_COORD_M for c in p):
                raise ValueError(f"waypoint {i} must be [x, y] with |x|, |y| <= {MAX_COORD_M:g} m")
        return v

    @field_validator("start")
    @classmethod
    def _start(cls, v):
        if v is not None and (len(v) != 3 or not all(abs(c) <= MAX_COORD_M for c in v)):
            raise ValueError(f"start must be [x, y, theta] with values within +-{MAX_COORD_M:g}")
        return v


@dataclass(frozen=True)
class MarkerModel:
    """The annulus-sector visibility model of one marker (angles in radians)."""

    alpha: float = math.radians(30.0)
    r: float = 0.7
    R: float = 4.5
    tag_size: float = 0.155
    mount_height: float = 0.30

    @property
    def sector_area(self) -> float:
        """ν: area of the annulus sector, α·(R² − r²) (the sector spans 2α)."""
        return self.alpha * (self.R**2 - self.r**2)

    def to_dict(self) -> dict:
        return {
            "alpha_deg": round(math.degrees(self.alpha), 9),
            "r": self.r,
            "R": self.R,
            "tag_size": self.tag_size,
            "mount_height": self.mount_height,
        }


@dataclass(frozen=True)
class Site:
    name: str
    map: OccupancyMap
    waypoints: np.ndarray  # (W, 2) float64, metres
    start: tuple[float, float, float]
    marker_model: MarkerModel = field(default_factory=MarkerModel)
    path: Path | None = None  # the site YAML, when loaded from disk
    map_path: Path | None = None

    @staticmethod
    def default_start(waypoints: np.ndarray) -> tuple[float, float, float]:
        w = np.asarray(waypoints, dtype=float)
        theta = 0.0
        if len(w) > 1:
            theta = math.atan2(w[1, 1] - w[0, 1], w[1, 0] - w[0, 0])
        return (float(w[0, 0]), float(w[0, 1]), theta)

    def to_yaml_dict(self, map_ref: str) -> dict:
        return {
            "name": self.name,
            "map": map_ref,
            "start": [float(v) for v in self.start],
            "route": [[float(x), float(y)] for x, y in self.waypoints],
            "marker_model": self.marker_model.to_dict(),
        }

    def save(self, path: str | Path) -> Path:
        """Write the site YAML and its map (``<stem>_map.yaml`` + ``.pgm``) beside it."""
        path = Path(path)
        map_yaml = path.with_name(path.stem + "_map.yaml")
        self.map.save(map_yaml)
        text = yaml.safe_dump(self.to_yaml_dict(map_yaml.name), sort_keys=False)
        return write_atomic(path, lambda tmp: tmp.write_text(text, encoding="utf-8"))


def load_site(path: str | Path) -> Site:
    """Load and validate a site YAML. Errors name the file, the field and the problem."""
    path = Path(path)
    spec = validate(SiteSpec, read_yaml(path, "site"), path)
    map_path = resolve_path(path.parent / spec.map, path, "map")
    try:
        check_regular_file(map_path, "map")
    except InputError as err:
        raise InputError(path, f"{err.problem}: {map_path}", "map") from None
    occ = OccupancyMap.load(map_path)
    wps = np.asarray(spec.route, dtype=np.float64)
    free = occ.is_free_xy(wps[:, 0], wps[:, 1])
    for i in np.flatnonzero(~np.atleast_1d(free)):
        x, y = wps[i]
        raise InputError(path, f"waypoint ({x:.2f}, {y:.2f}) is not in free space", f"route.{i}")
    start = tuple(spec.start) if spec.start is not None else Site.default_start(wps)
    if not occ.is_free_xy(start[0], start[1]):
        raise InputError(path, "start pose is not in free space", "start")
    mm = spec.marker_model
    model = MarkerModel(math.radians(mm.alpha_deg), mm.r, mm.R, mm.tag_size, mm.mount_height)
    return Site(spec.name, occ, wps, start, model, resolve_path(path, path, "site"), map_path)


def wall_distance(occ: OccupancyMap) -> np.ndarray:
    """Distance in metres from each cell centre to the nearest non-free cell."""
    from scipy.ndimage import distance_transform_edt

    return distance_transform_edt(occ.state == FREE) * occ.resolution


__all__ = ["FREE", "MarkerModel", "Site", "load_site", "wall_distance"]
