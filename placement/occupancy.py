"""Occupancy grid maps in the ROS map_server format (a YAML file plus a PGM/PNG image).

Conventions used everywhere in this project:

* ``grid[row, col]`` with **row 0 at the bottom** (the map frame's y grows with the row index).
  map_server images have row 0 at the *top*, so the image is flipped on load.
* World point ``(x, y)`` in metres lies in cell ``col = floor((x - ox) / res)``,
  ``row = floor((y - oy) / res)``; cell centres are at ``ox + (col + 0.5) * res``.
* Origin yaw other than 0 is rejected: none of the maps here use it and supporting it everywhere
  would cost more than it is worth.
* ``state`` holds FREE / OCCUPIED / UNKNOWN.  Unknown cells are never free.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
import yaml

from codec.errors import InputError

FREE = 0
OCCUPIED = 1
UNKNOWN = 2

MAX_MAP_CELLS = 40_000_000  # bound on untrusted map images (e.g. 6000 x 6000)
MAX_YAML_BYTES = 1_000_000


def read_yaml(path: Path, what: str = "YAML") -> dict:
    """Read a small untrusted YAML mapping with ``yaml.safe_load``; errors name the file."""
    path = Path(path)
    if not path.is_file():
        raise InputError(path, f"{what} file not found")
    size = path.stat().st_size
    if size > MAX_YAML_BYTES:
        raise InputError(path, f"{what} file is {size} bytes, more than {MAX_YAML_BYTES}")
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except (yaml.YAMLError, UnicodeDecodeError) as err:
        raise InputError(path, f"malformed YAML: {str(err).splitlines()[0]}") from None
    if not isinstance(data, dict):
        raise InputError(path, "expected a YAML mapping at the top level")
    return data


@dataclass(frozen=True)
class OccupancyMap:
    """A 2-D occupancy grid. ``state`` is uint8 (FREE/OCCUPIED/UNKNOWN), row 0 = bottom."""

    state: np.ndarray
    resolution: float
    origin: tuple[float, float]
    source: str = "<memory>"

    # --- derived views -------------------------------------------------------------------
    @property
    def shape(self) -> tuple[int, int]:
        return self.state.shape  # (rows, cols)

    @property
    def free(self) -> np.ndarray:
        return self.state == FREE

    @property
    def occupied(self) -> np.ndarray:
        return self.state == OCCUPIED

    @property
    def width_m(self) -> float:
        return self.state.shape[1] * self.resolution

    @property
    def height_m(self) -> float:
        return self.state.shape[0] * self.resolution

    def world_to_cell(self, x, y):
        """Return (row, col) integer arrays (or ints) for world coordinates."""
        col = np.floor((np.asarray(x) - self.origin[0]) / self.resolution).astype(np.int64)
        row = np.floor((np.asarray(y) - self.origin[1]) / self.resolution).astype(np.int64)
        if np.ndim(col) == 0:
            return int(row), int(col)
        return row, col

    def cell_to_world(self, row, col):
        """Return (x, y) of cell centres."""
        x = self.origin[0] + (np.asarray(col) + 0.5) * self.resolution
        y = self.origin[1] + (np.asarray(row) + 0.5) * self.resolution
        if np.ndim(x) == 0:
            return float(x), float(y)
        return x, y

    def in_bounds(self, row, col):
        r, c = np.asarray(row), np.asarray(col)
        return (r >= 0) & (r < self.state.shape[0]) & (c >= 0) & (c < self.state.shape[1])

    def is_free_xy(self, x, y):
        row, col = self.world_to_cell(x, y)
        row, col = np.asarray(row), np.asarray(col)
        ok = self.in_bounds(row, col)
        out = np.zeros(np.shape(row), dtype=bool)
        out[ok] = self.state[row[ok], col[ok]] == FREE
        return bool(out) if out.ndim == 0 else out

    # --- construction ----------------------------------------------------------------------
    @classmethod
    def from_free_mask(
        cls, free: np.ndarray, resolution: float, origin=(0.0, 0.0), source: str = "<memory>"
    ) -> OccupancyMap:
        """Build from a boolean mask (True = free, everything else occupied); row 0 = bottom."""
        state = np.where(np.asarray(free, dtype=bool), FREE, OCCUPIED).astype(np.uint8)
        return cls(state, float(resolution), (float(origin[0]), float(origin[1])), source)

    @classmethod
    def load(cls, yaml_path: str | Path) -> OccupancyMap:
        """Load a ROS map_server YAML + image. Raises :class:`InputError` naming file and field."""
        yaml_path = Path(yaml_path)
        meta = read_yaml(yaml_path, "map")
        for key in ("image", "resolution", "origin"):
            if key not in meta:
                raise InputError(yaml_path, "missing required field", key)
        res = meta["resolution"]
        if not isinstance(res, int | float) or isinstance(res, bool) or not (0 < res < 100):
            raise InputError(
                yaml_path, f"must be a positive number of metres, got {res!r}", "resolution"
            )
        origin = meta["origin"]
        if (
            not isinstance(origin, list)
            or len(origin) != 3
            or not all(isinstance(v, int | float) and math.isfinite(v) for v in origin)
        ):
            raise InputError(yaml_path, "must be a list [x, y, yaw] of numbers", "origin")
        if abs(origin[2]) > 1e-9:
            raise InputError(yaml_path, "a non-zero origin yaw is not supported", "origin")
        negate = meta.get("negate", 0)
        if negate not in (0, 1, True, False):
            raise InputError(yaml_path, "must be 0 or 1", "negate")
        occ_t = meta.get("occupied_thresh", 0.65)
        free_t = meta.get("free_thresh", 0.196)
        for name, v in (("occupied_thresh", occ_t), ("free_thresh", free_t)):
            if not isinstance(v, int | float) or not (0.0 <= v <= 1.0):
                raise InputError(yaml_path, f"must be a number in [0, 1], got {v!r}", name)
        if free_t > occ_t:
            raise InputError(yaml_path, "free_thresh is above occupied_thresh", "free_thresh")
        mode = meta.get("mode", "trinary")
        if mode not in ("trinary", "scale", "raw"):
            raise InputError(yaml_path, f"unknown mode {mode!r}", "mode")
        image = meta["image"]
        if not isinstance(image, str):
            raise InputError(yaml_path, "must be a file name", "image")
        img_path = (yaml_path.parent / image).resolve()
        if not img_path.is_file():
            raise InputError(yaml_path, f"map image {img_path} not found", "image")
        img = _read_image_bounded(img_path, yaml_path)
        if mode == "raw":
            p = img.astype(np.float64) / 100.0
        else:
            v = img.astype(np.float64)
            p = v / 255.0 if negate else (255.0 - v) / 255.0
        state = np.full(img.shape, UNKNOWN, dtype=np.uint8)
        state[p > occ_t] = OCCUPIED
        state[p < free_t] = FREE
        state = np.ascontiguousarray(state[::-1])  # image row 0 is the top
        return cls(state, float(res), (float(origin[0]), float(origin[1])), str(yaml_path))

    def save(self, yaml_path: str | Path) -> None:
        """Write map_server YAML + PGM (trinary: 254 free, 0 occupied, 205 unknown)."""
        yaml_path = Path(yaml_path)
        img_path = yaml_path.with_suffix(".pgm")
        img = np.full(self.state.shape, 205, dtype=np.uint8)
        img[self.state == FREE] = 254
        img[self.state == OCCUPIED] = 0
        ok, buf = cv2.imencode(".pgm", img[::-1])
        if not ok:
            raise RuntimeError("could not encode PGM")
        img_path.write_bytes(buf.tobytes())
        meta = {
            "image": img_path.name,
            "resolution": self.resolution,
            "origin": [self.origin[0], self.origin[1], 0.0],
            "negate": 0,
            "occupied_thresh": 0.65,
            "free_thresh": 0.196,
        }
        yaml_path.write_text(yaml.safe_dump(meta, sort_keys=False), encoding="utf-8")


def _read_image_bounded(img_path: Path, yaml_path: Path) -> np.ndarray:
    data = img_path.read_bytes()
    if len(data) > 4 * MAX_MAP_CELLS:
        raise InputError(yaml_path, f"map image {img_path.name} is too large", "image")
    arr = np.frombuffer(data, dtype=np.uint8)
    img = cv2.imdecode(arr, cv2.IMREAD_UNCHANGED)
    if img is None:
        raise InputError(yaml_path, f"map image {img_path.name} is not a readable image", "image")
    if img.ndim == 3:
        img = cv2.cvtColor(img[..., :3], cv2.COLOR_BGR2GRAY)
    if img.dtype != np.uint8:
        img = (img.astype(np.float64) * 255.0 / max(1, np.iinfo(img.dtype).max)).astype(np.uint8)
    if img.size == 0 or img.size > MAX_MAP_CELLS:
        raise InputError(
            yaml_path, f"map image has {img.size} cells (limit {MAX_MAP_CELLS})", "image"
        )
    return img
