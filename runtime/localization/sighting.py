"""What one snapshot measured: tag sightings (ID, camera, pixel corners) and the cameras used.

An :class:`Observation` is the input of every marker observation model.  It carries what was
measured, not what a model makes of it: for each detected tag its ID, the camera that saw it and
the four pixel corners the detector returned (the tag's own TL, TR, BR, BL), plus the camera
models (intrinsics and mount) of the cameras that delivered a frame.  The thesis's sector models
only read the IDs and the cameras' fields of view; the geometric models turn the corners into a
bearing and a range (:func:`measure_sighting`).  The runtime records exactly this (the
``observe`` navigation event), so replay, re-detection, counterfactual placements and the
simulation scorer feed any model the same input.

Geometry of a sighting (level pinhole cameras, tags on vertical walls, both as in thesis §5.2):

* the corners are undistorted with the camera's ``dist`` (OpenCV's model) to normalized image
  coordinates (x right, y down, per unit depth);
* the tag centre is the intersection of the quad's diagonals (the projection of the square's
  centre, unlike the mean of the corners under perspective);
* **bearing** β: the horizontal angle from the optical axis to the centre, counter-clockwise
  positive (so a tag right of the image centre has β < 0): β = −atan(x_c);
* **range** ρ: the horizontal distance from the lens to the tag centre.  A vertical tag edge of
  height s at depth z spans s / z in normalized y, whatever the tag's turn about its vertical
  axis, so each of the two vertical edges gives its depth; the centre's depth z is their mean and
  ρ = z·sqrt(1 + x_c²).

A sighting whose corners are non-finite, outside the image (beyond a 2 px margin), not a convex
quad, or whose vertical edges are shorter than ``MIN_EDGE_PX`` is refused: :func:`measure_sighting`
returns ``None`` with the reason, and the models count and log it instead of using it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

MIN_EDGE_PX = 4.0
EDGE_MARGIN_PX = 2.0


@dataclass(frozen=True)
class CameraView:
    """One camera as the models need it: mount in the robot frame and pinhole intrinsics."""

    index: int
    yaw: float  # rad, counter-clockwise from the robot's heading
    offset: float  # m, lens distance from the robot centre along ``yaw``
    mount_height: float  # m, lens above the floor
    width: int
    height: int
    K: tuple[float, ...]  # row-major 3x3
    dist: tuple[float, ...] = (0.0, 0.0, 0.0, 0.0, 0.0)

    @property
    def half_hfov(self) -> float:
        """Half the horizontal field of view, as :class:`runtime.camera_models.CameraModel`
        defines it (fx = (width / 2) / tan(hfov / 2))."""
        return math.atan((self.width / 2.0) / self.K[0])


def camera_views(rig) -> tuple[CameraView, ...]:
    """Every camera of a rig as a :class:`CameraView`: the recorders' normalization of a rig
    (:func:`runtime.recording.rig.camera_geometry`, calibrated intrinsics included), less the
    names the models do not need."""
    from runtime.recording.rig import camera_geometry

    return tuple(
        CameraView(g.index, g.yaw, g.offset, g.mount_height, g.width, g.height, g.K, g.dist)
        for g in camera_geometry(rig)
    )


@dataclass(frozen=True)
class Sighting:
    """One detected tag in one camera's frame."""

    tag_id: int
    camera: int  # index into the rig
    corners: tuple[float, ...]  # 8 floats: x, y of the tag's TL, TR, BR, BL, in pixels

    def corner_array(self) -> np.ndarray:
        return np.asarray(self.corners, dtype=np.float64).reshape(4, 2)


@dataclass(frozen=True)
class Observation:
    """One snapshot: the sightings and the cameras that delivered a frame (see module doc)."""

    sightings: tuple[Sighting, ...] = ()
    cameras: tuple[int, ...] = ()  # cameras that delivered a frame (a dead one saw nothing)
    views: tuple[CameraView, ...] = ()  # the rig, indexed by camera number
    ids_only: tuple[int, ...] | None = None  # IDs without corners (the fast detection table)
    max_range: float | None = None
    fov_value: object | None = None  # a CameraFov given directly (update_markers(ids, fov))

    @property
    def ids(self) -> list[int]:
        if self.ids_only is not None:
            return sorted(set(self.ids_only) | {s.tag_id for s in self.sightings})
        return sorted({s.tag_id for s in self.sightings})

    def fov(self):
        """The :class:`~runtime.localization.fov.CameraFov` of the delivering cameras, or None."""
        from .fov import CameraFov

        if self.fov_value is not None:
            return self.fov_value
        ok = [self.views[i] for i in self.cameras if 0 <= i < len(self.views)]
        if not ok:
            return None
        return CameraFov(tuple(v.yaw for v in ok), tuple(v.half_hfov for v in ok), self.max_range)


@dataclass
class Measurement:
    """A sighting turned into geometry (see the module doc); angles in rad, lengths in m."""

    tag_id: int
    camera: int
    bearing: float  # from the optical axis, CCW positive
    range_m: float  # horizontal lens → tag centre
    edge_px: float  # mean vertical edge length in pixels (what the range noise depends on)
    extra: dict = field(default_factory=dict)


def _undistort(view: CameraView, pts: list[tuple[float, float]]) -> list[tuple[float, float]]:
    fx, _, cx, _, fy, cy = view.K[:6]
    if any(view.dist):
        import cv2

        K = np.asarray(view.K, dtype=np.float64).reshape(3, 3)
        d = np.asarray(view.dist, dtype=np.float64)
        u = cv2.undistortPoints(np.asarray(pts, dtype=np.float64).reshape(-1, 1, 2), K, d)
        return [(float(a), float(b)) for a, b in u.reshape(-1, 2)]
    return [((u - cx) / fx, (v - cy) / fy) for u, v in pts]


def _convex(q: list[tuple[float, float]]) -> bool:
    signs = []
    for i in range(4):
        a, b, c = q[i], q[(i + 1) % 4], q[(i + 2) % 4]
        signs.append((b[0] - a[0]) * (c[1] - b[1]) - (b[1] - a[1]) * (c[0] - b[0]))
    return all(v > 0 for v in signs) or all(v < 0 for v in signs)


def measure_sighting(
    s: Sighting, view: CameraView, tag_size: float
) -> tuple[Measurement | None, str]:
    """Bearing and range of one sighting, or ``(None, reason)`` when its corners are unusable.

    Plain floats, not numpy: it runs for every sighting of every snapshot, where 4×2 arrays
    cost more in overhead than in arithmetic (measured: ~10× faster)."""
    c = s.corners
    if len(c) != 8 or not all(math.isfinite(v) for v in c):
        return None, "non-finite corners"
    q = [(c[0], c[1]), (c[2], c[3]), (c[4], c[5]), (c[6], c[7])]
    m = EDGE_MARGIN_PX
    xs, ys = c[0::2], c[1::2]
    w1, h1 = view.width - 1 + m, view.height - 1 + m
    if min(xs) < -m or min(ys) < -m or max(xs) > w1 or max(ys) > h1:
        return None, "corners outside the image"
    if not _convex(q):
        return None, "corners are not a convex quad"
    left_px = math.hypot(q[3][0] - q[0][0], q[3][1] - q[0][1])
    right_px = math.hypot(q[2][0] - q[1][0], q[2][1] - q[1][1])
    if min(left_px, right_px) < MIN_EDGE_PX:
        return None, "degenerate corners (edge under 4 px)"
    n = _undistort(view, q)
    # centre: intersection of the diagonals TL-BR and TR-BL
    px, py = n[0]
    rx, ry = n[2][0] - px, n[2][1] - py
    qx, qy = n[1]
    sx, sy = n[3][0] - qx, n[3][1] - qy
    den = rx * sy - ry * sx
    if abs(den) < 1e-12:
        return None, "degenerate corners (parallel diagonals)"
    t = ((qx - px) * sy - (qy - py) * sx) / den
    xc = px + t * rx
    # depth of each vertical edge from its normalized height, the centre's depth their mean
    h_left = abs(n[3][1] - n[0][1])
    h_right = abs(n[2][1] - n[1][1])
    if not (h_left > 0 and h_right > 0):
        return None, "degenerate corners (flat vertical edges)"
    z = 0.5 * (tag_size / h_left + tag_size / h_right)
    bearing = -math.atan(xc)
    rng = z * math.sqrt(1.0 + xc * xc)
    if not (math.isfinite(bearing) and math.isfinite(rng) and rng > 0):
        return None, "degenerate corners"
    return Measurement(s.tag_id, s.camera, bearing, rng, 0.5 * (left_px + right_px)), ""


def project_tag_corners(
    view: CameraView,
    robot_pose,
    tag_center: tuple[float, float],
    tag_normal_angle: float,
    tag_size: float,
    tag_height: float,
) -> np.ndarray | None:
    """Pixel corners (4, 2: TL, TR, BR, BL) of a tag seen from ``robot_pose``, or None when
    it is behind the camera.  The inverse of :func:`measure_sighting` for synthetic sightings
    (the fast sensor model, counterfactual placements): distortion is not applied."""
    x, y, th = (float(v) for v in robot_pose)
    yaw = th + view.yaw
    cxw = x + view.offset * math.cos(yaw)
    cyw = y + view.offset * math.sin(yaw)
    # the tag's right, as a viewer facing it sees it: the normal turned by +90°
    nx, ny = math.cos(tag_normal_angle), math.sin(tag_normal_angle)
    rx, ry = -ny, nx
    h = tag_size / 2.0
    out = np.empty((4, 2))
    fx, _, cx, _, fy, cy = view.K[:6]
    cyaw, syaw = math.cos(yaw), math.sin(yaw)
    for k, (u, v) in enumerate(((-h, h), (h, h), (h, -h), (-h, -h))):
        wx = tag_center[0] + u * rx
        wy = tag_center[1] + u * ry
        wz = tag_height + v
        dx, dy = wx - cxw, wy - cyw
        depth = dx * cyaw + dy * syaw
        left = -dx * syaw + dy * cyaw  # camera's left
        if depth <= 1e-3:
            return None
        out[k, 0] = cx - fx * left / depth
        out[k, 1] = cy - fy * (wz - view.mount_height) / depth
    return out
