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
from typing import Any

import cv2
import numpy as np
import yaml
from numpy.typing import ArrayLike

from codec.image_input import ImageHeaderError, decode_gray, image_header
from plumbing.atomic import write_atomic
from plumbing.errors import InputError
from plumbing.yaml_input import read_bounded, read_yaml, resolve_path

FREE = 0
OCCUPIED = 1
UNKNOWN = 2

MAX_MAP_CELLS = 40_000_000  # bound on untrusted map images (e.g. 6000 x 6000)
# The formats map_server maps come in (Pillow's names; PPM covers PBM/PGM/PPM).
MAP_FORMATS = ("PPM", "PNG", "BMP", "JPEG")
MAX_MAP_BYTES = 4 * MAX_MAP_CELLS  # an uncompressed 32-bit image of that size
MIN_RESOLUTION = 1e-4  # m per cell; finer than this is a unit mistake, and overflows indices
MAX_ORIGIN_M = 1e6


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

    def world_to_cell(self, x: ArrayLike, y: ArrayLike) -> tuple[Any, Any]:
        """(row, col): int64 arrays for array input, Python ints for scalars."""
        col = np.floor((np.asarray(x) - self.origin[0]) / self.resolution).astype(np.int64)
        row = np.floor((np.asarray(y) - self.origin[1]) / self.resolution).astype(np.int64)
        if np.ndim(col) == 0:
            return int(row), int(col)
        return row, col

    def cell_to_world(self, row: ArrayLike, col: ArrayLike) -> tuple[Any, Any]:
        """(x, y) of cell centres: float arrays for array input, floats for scalars."""
        x = self.origin[0] + (np.asarray(col) + 0.5) * self.resolution
        y = self.origin[1] + (np.asarray(row) + 0.5) * self.resolution
        if np.ndim(x) == 0:
            return float(x), float(y)
        return x, y

    def in_bounds(self, row: ArrayLike, col: ArrayLike) -> np.ndarray:
        r, c = np.asarray(row), np.asarray(col)
        return (r >= 0) & (r < self.state.shape[0]) & (c >= 0) & (c < self.state.shape[1])

    def is_free_xy(self, x: ArrayLike, y: ArrayLike) -> bool | np.ndarray:
        row, col = self.world_to_cell(x, y)
        row, col = np.asarray(row), np.asarray(col)
        ok = self.in_bounds(row, col)
        out = np.zeros(np.shape(row), dtype=bool)
        out[ok] = self.state[row[ok], col[ok]] == FREE
        return bool(out) if out.ndim == 0 else out

    # --- construction ----------------------------------------------------------------------
    @classmethod
    def from_free_mask(
        cls,
        free: np.ndarray,
        resolution: float,
        origin: tuple[float, float] = (0.0, 0.0),
        source: str = "<memory>",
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
        if not _is_number(res) or not (MIN_RESOLUTION <= res < 100):
            raise InputError(
                yaml_path,
                f"must be a number of metres in [{MIN_RESOLUTION}, 100), got {res!r}",
                "resolution",
            )
        origin = meta["origin"]
        if (
            not isinstance(origin, list)
            or len(origin) != 3
            or not all(_is_number(v) and abs(v) <= MAX_ORIGIN_M for v in origin)
        ):
            raise InputError(
                yaml_path,
                f"must be a list [x, y, yaw] of numbers within +-{MAX_ORIGIN_M:g}",
                "origin",
            )
        if abs(origin[2]) > 1e-9:
            raise InputError(yaml_path, "a non-zero origin yaw is not supported", "origin")
        negate = meta.get("negate", 0)
        if negate not in (0, 1, True, False) or isinstance(negate, float):
            raise InputError(yaml_path, "must be 0 or 1", "negate")
        occ_t = meta.get("occupied_thresh", 0.65)
        free_t = meta.get("free_thresh", 0.196)
        for name, v in (("occupied_thresh", occ_t), ("free_thresh", free_t)):
            if not _is_number(v) or not (0.0 <= v <= 1.0):
                raise InputError(yaml_path, f"must be a number in [0, 1], got {v!r}", name)
        if free_t > occ_t:
            raise InputError(yaml_path, "free_thresh is above occupied_thresh", "free_thresh")
        mode = meta.get("mode", "trinary")
        if mode not in ("trinary", "scale", "raw"):
            raise InputError(yaml_path, f"unknown mode {mode!r}", "mode")
        image = meta["image"]
        if not isinstance(image, str) or not image or "\x00" in image:
            raise InputError(yaml_path, "must be a file name", "image")
        img_path = resolve_path(yaml_path.parent / image, yaml_path, "image")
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
        write_atomic(img_path, lambda tmp: tmp.write_bytes(buf.tobytes()))
        meta = {
            "image": img_path.name,
            "resolution": self.resolution,
            "origin": [self.origin[0], self.origin[1], 0.0],
            "negate": 0,
            "occupied_thresh": 0.65,
            "free_thresh": 0.196,
        }
        text = yaml.safe_dump(meta, sort_keys=False)
        write_atomic(yaml_path, lambda tmp: tmp.write_text(text, encoding="utf-8"))


def _is_number(v: object) -> bool:
    """A finite int or float that is not a bool (YAML ``true`` is not a resolution)."""
    return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)


def _read_image_bounded(img_path: Path, yaml_path: Path) -> np.ndarray:
    """Decode a map image as 8-bit grey, refusing (from the header) before decoding a bomb."""
    name = img_path.name
    try:
        data = read_bounded(img_path, MAX_MAP_BYTES, "map image")
    except InputError as err:
        raise InputError(yaml_path, f"{err.problem} ({img_path})", "image") from None
    try:
        head = image_header(data)
        if head.format not in MAP_FORMATS:
            raise ImageHeaderError(f"{head.format} is not a PGM, PNG, BMP or JPEG image")
    except ImageHeaderError as err:
        raise InputError(
            yaml_path, f"map image {name}: {err}", "image"
        ) from None
    w, h = head.width, head.height
    if w <= 0 or h <= 0 or w * h > MAX_MAP_CELLS:
        raise InputError(
            yaml_path,
            f"map image {name} is {w} x {h} px ({head.format} header); the limit is "
            f"{MAX_MAP_CELLS} cells",
            "image",
        )
    # IMREAD_GRAYSCALE inside: 8 bits, one channel (16-bit and colour images are converted),
    # so the decoded array is never more than MAX_MAP_CELLS bytes.
    try:
        return decode_gray(data, img_path, max_pixels=MAX_MAP_CELLS)
    except ImageHeaderError as err:
        raise InputError(
            yaml_path, f"map image {name}: {err}", "image"
        ) from None
