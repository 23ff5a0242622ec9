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

import itertools
import math
from dataclasses import dataclass, field

import numpy as np

from plumbing.kernel_cache import njit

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


# Why a sighting is refused, by the code :func:`_measure_kernel` returns (0: usable).
REFUSALS = (
    "",
    "non-finite corners",
    "corners outside the image",
    "corners are not a convex quad",
    "degenerate corners (edge under 4 px)",
    "degenerate corners (parallel diagonals)",
    "degenerate corners (flat vertical edges)",
    "degenerate corners",
)


def _undistort(view: CameraView, pts: np.ndarray) -> np.ndarray:
    """Pixel points (..., 2) of a camera with lens distortion to normalized image coordinates
    (OpenCV's model)."""
    import cv2

    K = np.asarray(view.K, dtype=np.float64).reshape(3, 3)
    d = np.asarray(view.dist, dtype=np.float64)
    u = cv2.undistortPoints(np.ascontiguousarray(pts, dtype=np.float64).reshape(-1, 1, 2), K, d)
    return u.reshape(pts.shape)


@njit(cache=True)
def _measure_kernel(corners, norm, cam, cams, tag_size, out):
    """Bearing, range and mean vertical edge (px) of each sighting into ``out`` (K, 3); returns
    the refusal codes (K,) (:data:`REFUSALS`, 0: usable).

    ``corners`` (K, 8) pixels; ``cam`` (K,) the row of ``cams`` (C, 7: width, height, fx, cx,
    fy, cy, distorted) of each sighting's camera; ``norm`` (K, 8) the normalized corners of
    the sightings of distorted cameras (undistorted by OpenCV beforehand), unused otherwise.
    """
    k_n = corners.shape[0]
    code = np.zeros(k_n, np.int64)
    m = EDGE_MARGIN_PX
    qx = np.empty(4)
    qy = np.empty(4)
    nx = np.empty(4)
    ny = np.empty(4)
    for k in range(k_n):
        finite = True
        for t in range(8):
            if not math.isfinite(corners[k, t]):
                finite = False
        if not finite:
            code[k] = 1
            continue
        c = cam[k]
        w1 = cams[c, 0] - 1.0 + m
        h1 = cams[c, 1] - 1.0 + m
        inside = True
        for t in range(4):
            qx[t] = corners[k, 2 * t]
            qy[t] = corners[k, 2 * t + 1]
            if qx[t] < -m or qy[t] < -m or qx[t] > w1 or qy[t] > h1:
                inside = False
        if not inside:
            code[k] = 2
            continue
        pos = 0
        neg = 0
        for t in range(4):
            a, b, e = t, (t + 1) % 4, (t + 2) % 4
            v = (qx[b] - qx[a]) * (qy[e] - qy[b]) - (qy[b] - qy[a]) * (qx[e] - qx[b])
            if v > 0:
                pos += 1
            elif v < 0:
                neg += 1
        if pos != 4 and neg != 4:
            code[k] = 3
            continue
        left_px = math.hypot(qx[3] - qx[0], qy[3] - qy[0])
        right_px = math.hypot(qx[2] - qx[1], qy[2] - qy[1])
        if min(left_px, right_px) < MIN_EDGE_PX:
            code[k] = 4
            continue
        if cams[c, 6] != 0.0:
            for t in range(4):
                nx[t] = norm[k, 2 * t]
                ny[t] = norm[k, 2 * t + 1]
        else:
            for t in range(4):
                nx[t] = (qx[t] - cams[c, 3]) / cams[c, 2]
                ny[t] = (qy[t] - cams[c, 5]) / cams[c, 4]
        # centre: intersection of the diagonals TL-BR and TR-BL
        rx, ry = nx[2] - nx[0], ny[2] - ny[0]
        sx, sy = nx[3] - nx[1], ny[3] - ny[1]
        den = rx * sy - ry * sx
        if abs(den) < 1e-12:
            code[k] = 5
            continue
        tt = ((nx[1] - nx[0]) * sy - (ny[1] - ny[0]) * sx) / den
        xc = nx[0] + tt * rx
        # depth of each vertical edge from its normalized height, the centre's depth their mean
        h_left = abs(ny[3] - ny[0])
        h_right = abs(ny[2] - ny[1])
        if not (h_left > 0 and h_right > 0):
            code[k] = 6
            continue
        z = 0.5 * (tag_size / h_left + tag_size / h_right)
        bearing = -math.atan(xc)
        rng = z * math.sqrt(1.0 + xc * xc)
        if not (math.isfinite(bearing) and math.isfinite(rng) and rng > 0):
            code[k] = 7
            continue
        out[k, 0] = bearing
        out[k, 1] = rng
        out[k, 2] = 0.5 * (left_px + right_px)
    return code


def camera_table(views) -> np.ndarray:
    """(C, 9) per camera: width, height, fx, cx, fy, cy, distorted (0/1), mount yaw, offset."""
    return np.array(
        [
            (v.width, v.height, v.K[0], v.K[2], v.K[4], v.K[5], float(any(v.dist)), v.yaw, v.offset)
            for v in views
        ],
        dtype=np.float64,
    ).reshape(-1, 9)


def corner_arrays(sightings, views, cams: np.ndarray):
    """The inputs of :func:`_measure_kernel` for ``sightings`` (each camera indexing ``views``,
    ``cams`` = :func:`camera_table` of them): ``(corners, norm, cam)``.  A corner tuple that is
    not 8 numbers long becomes NaN (refused as non-finite)."""
    k_n = len(sightings)
    if all(len(s.corners) == 8 for s in sightings):
        flat = itertools.chain.from_iterable([s.corners for s in sightings])
        corners = np.fromiter(flat, np.float64, 8 * k_n).reshape(k_n, 8)
    else:
        corners = np.full((k_n, 8), np.nan)
        for k, s in enumerate(sightings):
            if len(s.corners) == 8:
                corners[k] = s.corners
    cam = np.fromiter([s.camera for s in sightings], np.int64, k_n)
    norm = corners
    if k_n and cams[:, 6].any():
        distorted = cams[cam, 6] != 0.0
        norm = np.zeros((k_n, 8))
        for k in np.flatnonzero(distorted & np.isfinite(corners).all(axis=1)):
            norm[k] = _undistort(views[cam[k]], corners[k].reshape(4, 2)).ravel()
    return corners, norm, cam


def measure_sightings(sightings, views, tag_size: float) -> tuple[np.ndarray, np.ndarray]:
    """:func:`measure_sighting` for many sightings in one numba call: ``(out, codes)``, with
    ``out`` (K, 3) bearing, range and mean vertical edge in pixels, ``codes`` (K,) the refusal
    codes (:data:`REFUSALS`; 0: usable; the row of a refused sighting is undefined).  Each
    sighting's camera must index ``views``."""
    cams = camera_table(views)
    corners, norm, cam = corner_arrays(sightings, views, cams)
    out = np.zeros((len(sightings), 3))
    codes = _measure_kernel(corners, norm, cam, cams, float(tag_size), out)
    return out, codes


def measure_sighting(
    s: Sighting, view: CameraView, tag_size: float
) -> tuple[Measurement | None, str]:
    """Bearing and range of one sighting, or ``(None, reason)`` when its corners are unusable
    (the geometry is :func:`_measure_kernel`'s, see the module doc)."""
    out, codes = measure_sightings([Sighting(s.tag_id, 0, s.corners)], (view,), tag_size)
    if codes[0]:
        return None, REFUSALS[codes[0]]
    b, r, e = (float(v) for v in out[0])
    return Measurement(s.tag_id, s.camera, b, r, e), ""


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
