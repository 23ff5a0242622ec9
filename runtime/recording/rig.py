"""The camera rig as the recorders need it: per camera its mount and its intrinsics.

Accepts a :class:`runtime.camera_models.CameraRig` (anything with ``mounts`` whose items have
``index``, ``yaw``, ``offset`` and a ``model`` with ``name``, ``width``, ``height``, ``K``,
``dist``, ``mount_height``), or a plain list of dicts (keys: ``yaw`` rad or ``yaw_deg``,
``offset``, ``mount_height``, ``width``, ``height``, ``fx``/``fy``/``cx``/``cy`` or
``hfov_deg``, ``dist``, ``name``).  ``None`` means the thesis's five-camera rig.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class CameraGeometry:
    index: int
    name: str
    yaw: float  # rad, from the robot's heading
    offset: float  # m, lens distance from the robot centre along yaw
    mount_height: float  # m, lens above the floor
    width: int
    height: int
    K: tuple[float, ...]  # row-major 3x3
    dist: tuple[float, ...]

    @property
    def frame(self) -> str:
        return f"camera_{self.index}"

    @property
    def optical_frame(self) -> str:
        return f"camera_{self.index}_optical"


def _from_dict(i: int, d: dict) -> CameraGeometry:
    width = int(d.get("width", 640))
    height = int(d.get("height", 480))
    if "fx" in d:
        fx = float(d["fx"])
        fy = float(d.get("fy", fx))
    else:
        fx = (width / 2.0) / math.tan(math.radians(float(d.get("hfov_deg", 57.0))) / 2.0)
        fy = fx
    cx = float(d.get("cx", (width - 1) / 2.0))
    cy = float(d.get("cy", (height - 1) / 2.0))
    yaw = float(d["yaw"]) if "yaw" in d else math.radians(float(d.get("yaw_deg", 72.0 * i)))
    return CameraGeometry(
        index=int(d.get("index", i)),
        name=str(d.get("name", d.get("model", f"camera_{i}"))),
        yaw=yaw,
        offset=float(d.get("offset", 0.0)),
        mount_height=float(d.get("mount_height", d.get("height_m", 0.11))),
        width=width,
        height=height,
        K=(fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0),
        dist=tuple(float(v) for v in d.get("dist", (0.0,) * 5)),
    )


def camera_geometry(rig=None) -> list[CameraGeometry]:
    """Normalize a rig (see module doc) to a list of :class:`CameraGeometry`."""
    if rig is None:
        try:
            from runtime.camera_models import thesis_rig

            rig = thesis_rig()
        except ImportError:  # the camera models are optional for the recorders
            rig = [{"yaw_deg": 72.0 * i} for i in range(5)]
    mounts = getattr(rig, "mounts", rig)
    out = []
    for i, m in enumerate(mounts):
        if isinstance(m, dict):
            out.append(_from_dict(i, m))
            continue
        model = m.model
        K = np.asarray(model.K, dtype=float).reshape(-1)
        out.append(
            CameraGeometry(
                index=int(m.index),
                name=str(model.name),
                yaw=float(m.yaw),
                offset=float(getattr(m, "offset", 0.0)),
                mount_height=float(model.mount_height),
                width=int(model.width),
                height=int(model.height),
                K=tuple(float(v) for v in K),
                dist=tuple(float(v) for v in getattr(model, "dist", (0.0,) * 5)),
            )
        )
    return out
