"""Drawing helpers and entity paths the kinds' Rerun views share (imported only when drawing:
``rerun`` takes seconds to import, and the recorder and reader never need it)."""

from __future__ import annotations

import math
import re

import numpy as np
import rerun as rr

from runtime.recording.blueprint import CAMERAS, EVENTS, MAP, PLOTS, camera_path

FLOOR_Z = 0.01  # route, trajectories, particles: just above the grid
TRUTH_COLOR = (255, 255, 255)
_NAME_RE = re.compile(r"[^A-Za-z0-9_\-]")


def entity_name(name: str) -> str:
    return _NAME_RE.sub("_", str(name)) or "filter"


def xyz(x, y, z: float = 0.0) -> np.ndarray:
    """Map-frame metres as 3-D points (the map frame unchanged; ``z`` lifts a layer above the
    grid so lines drawn on the floor stay visible)."""
    x = np.asarray(x, dtype=np.float32)
    return np.stack(
        [x, np.asarray(y, dtype=np.float32), np.full_like(x, float(z), dtype=np.float32)], axis=-1
    )


def yaw_quat(theta: float) -> rr.Quaternion:
    return rr.Quaternion(xyzw=[0.0, 0.0, math.sin(0.5 * theta), math.cos(0.5 * theta)])


def heading(theta: float, length: float = 0.3) -> list[list[float]]:
    return [[length * math.cos(theta), length * math.sin(theta), 0.0]]


def weight_colors(w: np.ndarray) -> np.ndarray:
    """Low weight dark blue → high weight yellow (relative to the largest weight)."""
    w = np.asarray(w, dtype=float)
    top = float(w.max()) if len(w) else 1.0
    s = np.clip(w / top, 0.0, 1.0) if top > 0 else np.zeros_like(w)
    lo, hi = np.array([40, 30, 120]), np.array([255, 230, 40])
    return (lo + s[:, None] * (hi - lo)).astype(np.uint8)


__all__ = [
    "CAMERAS",
    "EVENTS",
    "FLOOR_Z",
    "MAP",
    "PLOTS",
    "TRUTH_COLOR",
    "camera_path",
    "entity_name",
    "heading",
    "weight_colors",
    "xyz",
    "yaw_quat",
]
