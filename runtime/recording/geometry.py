"""Small planar-geometry helpers shared by the MCAP recorder and the Rerun logger."""

from __future__ import annotations

import math

import numpy as np


def yaw_to_quat(yaw: float) -> dict:
    """A rotation about +z as a ROS ``geometry_msgs/Quaternion`` dict."""
    h = 0.5 * float(yaw)
    return {"x": 0.0, "y": 0.0, "z": math.sin(h), "w": math.cos(h)}


def quat_to_yaw(q) -> float:
    """Yaw of a quaternion (object with x, y, z, w); exact for pure z rotations up to rounding."""
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def compose(a: tuple[float, float, float], b: tuple[float, float, float]):
    """SE(2) composition a ∘ b."""
    ax, ay, at = a
    bx, by, bt = b
    c, s = math.cos(at), math.sin(at)
    return (ax + c * bx - s * by, ay + s * bx + c * by, at + bt)


def inverse(a: tuple[float, float, float]):
    ax, ay, at = a
    c, s = math.cos(at), math.sin(at)
    return (-(c * ax + s * ay), s * ax - c * ay, -at)


def sector_outline(
    x: float, y: float, theta: float, alpha: float, r: float, R: float, n: int = 16
) -> np.ndarray:
    """Closed outline (K, 2) of a marker's visibility annulus sector (thesis §3.3.4).

    The sector spans ``theta ± alpha`` between radii ``r`` and ``R`` around the marker.
    """
    a = np.linspace(theta - alpha, theta + alpha, n)
    outer = np.stack([x + R * np.cos(a), y + R * np.sin(a)], axis=1)
    inner = np.stack([x + r * np.cos(a[::-1]), y + r * np.sin(a[::-1])], axis=1)
    pts = np.concatenate([outer, inner, outer[:1]], axis=0)
    return pts


def subsample_indices(n: int, k: int) -> np.ndarray:
    """At most ``k`` evenly spaced indices of ``range(n)`` (deterministic, keeps order)."""
    if n <= k:
        return np.arange(n)
    return np.linspace(0, n - 1, k).round().astype(np.int64)
