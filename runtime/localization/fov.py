"""The cameras' fields of view: which undetected markers could have been seen (§5.2).

The thesis assumed an omnidirectional robot in chapters 3–4, but its five webcams each saw 60°
or less, leaving blind spots (§5.2, fig. 5.3). An undetected marker is evidence only where some
camera looked at it, so the filter counts ``z = 0`` for marker j and particle i only if the
bearing from the particle to the marker, in the robot frame, lies inside some camera's FOV and
the marker is within ``max_range`` (rule ``'fov'``; see ``FilterConfig.undetected_rule``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class CameraFov:
    """Cameras of one observation snapshot, in the robot frame.

    ``mount_yaws``: each camera's optical axis, rad, counter-clockwise from the robot's heading.
    ``half_fovs``: each camera's horizontal half field of view, rad (one value or one per camera).
    ``max_range``: beyond this distance (m) no camera sees a marker; ``None`` means the marker
    model's maximum range R (a marker farther than R is never visible, thesis §3.3.4).
    """

    mount_yaws: tuple[float, ...]
    half_fovs: tuple[float, ...] | float
    max_range: float | None = None

    def arrays(self) -> tuple[np.ndarray, np.ndarray]:
        yaw = np.asarray(self.mount_yaws, dtype=np.float64).reshape(-1)
        half = np.broadcast_to(np.asarray(self.half_fovs, dtype=np.float64), yaw.shape).copy()
        if yaw.size == 0:
            raise ValueError("CameraFov needs at least one camera")
        if not (np.all(np.isfinite(yaw)) and np.all(np.isfinite(half))):
            raise ValueError("CameraFov angles must be finite")
        if np.any(half <= 0.0) or np.any(half > math.pi):
            raise ValueError("CameraFov half_fovs must be in (0, π]")
        if self.max_range is not None and not (self.max_range > 0.0):
            raise ValueError("CameraFov max_range must be positive")
        return yaw, half

    @classmethod
    def ring(cls, n: int = 5, half_fov_deg: float = 28.5, offset_deg: float = 0.0) -> CameraFov:
        """``n`` cameras at equal intervals (the thesis robot: five, ≤60° each, fig. 5.3)."""
        yaws = tuple(math.radians(offset_deg + 360.0 * k / n) for k in range(n))
        return cls(yaws, math.radians(half_fov_deg))

    @classmethod
    def omnidirectional(cls) -> CameraFov:
        return cls((0.0,), math.pi)


def fov_arrays(fov: CameraFov | None, default_range: float) -> tuple[np.ndarray, np.ndarray, float]:
    """(camera yaws, half FOVs, max range) with ``None`` = omnidirectional within R."""
    if fov is None:
        return np.zeros(1), np.full(1, math.pi), default_range
    yaw, half = fov.arrays()
    rng = default_range if fov.max_range is None else float(fov.max_range)
    return yaw, half, rng
