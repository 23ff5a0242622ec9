"""The fast sensor model: which markers a snapshot reads, without rendering a frame.

For each camera that delivered a frame and each marker, the probability that the real detector
reads the marker is looked up in the :class:`~placement.detection_table.DetectionTable` that
``robot-sim calibrate`` measured by rendering (distance lens → tag, view angle), and is zero when
the marker's centre is outside the camera's horizontal field of view or a wall is in between
(line of sight traced on the occupancy grid, as the placement visibility does).  The cameras are
independent; a marker is read when at least one camera reads it (one Bernoulli draw per marker
with P = 1 − Π(1 − p_camera)), as :meth:`DetectionTable.rig_probability` defines it.

The kernel is numba-compiled: one snapshot of 5 cameras × 30 markers costs a few µs, so the
simulation scorer spends its time in the filter, not here.
"""

from __future__ import annotations

import math

import numpy as np

from placement.detection_table import DetectionTable
from placement.occupancy import FREE
from placement.visibility import _los
from plumbing.kernel_cache import njit


@njit(cache=True)
def _interp(ds, angs, grid, d, a):
    if d < ds[0] or d > ds[-1] or a < angs[0] or a > angs[-1]:
        return 0.0
    i = np.searchsorted(ds, d, side="right") - 1
    j = np.searchsorted(angs, a, side="right") - 1
    i = min(max(i, 0), ds.shape[0] - 2)
    j = min(max(j, 0), angs.shape[0] - 2)
    tx = (d - ds[i]) / (ds[i + 1] - ds[i])
    ty = (a - angs[j]) / (angs[j + 1] - angs[j])
    return (
        grid[i, j] * (1 - tx) * (1 - ty)
        + grid[i + 1, j] * tx * (1 - ty)
        + grid[i, j + 1] * (1 - tx) * ty
        + grid[i + 1, j + 1] * tx * ty
    )


@njit(cache=True)
def _wrap(a):
    return math.atan2(math.sin(a), math.cos(a))


@njit(cache=True)
def _read_probability_per_camera(free, ox, oy, res, mk, cams, half, midx, ds, angs, prob):
    """P(read) per marker and camera, (M, C).  ``cams`` (C, 3): world x, y, yaw of each
    delivering camera; the line of sight is traced from the marker (its own cell untested) to
    each camera that could read it."""
    m = mk.shape[0]
    out = np.zeros((m, cams.shape[0]))
    for k in range(m):
        mcx = (mk[k, 0] - ox) / res
        mcy = (mk[k, 1] - oy) / res
        for c in range(cams.shape[0]):
            dx = mk[k, 0] - cams[c, 0]
            dy = mk[k, 1] - cams[c, 1]
            bearing = _wrap(math.atan2(dy, dx) - cams[c, 2])
            if abs(bearing) > half[c]:
                continue
            dist = math.hypot(dx, dy)
            view = math.degrees(_wrap(math.atan2(-dy, -dx) - mk[k, 2]))
            p = _interp(ds, angs, prob[midx[c]], dist, view)
            if p <= 0.0:
                continue
            if _los(free, mcx, mcy, (cams[c, 0] - ox) / res, (cams[c, 1] - oy) / res):
                out[k, c] = p
    return out


# Pixel noise of a synthetic sighting's corners: 0.12 px (σ, each coordinate) gives bearing and
# range errors of the size the renders through the detector show
# (runtime/localization/data/sighting_noise.json; tests/runtime/test_localization_geometry.py
# checks the match).
CORNER_SIGMA_PX = 0.12


class FastSensor:
    """Detection draws for one site, one marker set and one camera rig."""

    def __init__(self, site, markers, rig, table: DetectionTable | None = None) -> None:
        self.table = table if table is not None else DetectionTable.load()
        self.site, self.markers = site, list(markers)
        occ = site.map
        self.free = np.ascontiguousarray(occ.state == FREE)
        self.ox, self.oy = float(occ.origin[0]), float(occ.origin[1])
        self.res = float(occ.resolution)
        self.ids = np.array([int(m.id) for m in markers], dtype=np.int64)
        self.mk = np.array(
            [(float(m.x), float(m.y), float(m.theta)) for m in markers], dtype=np.float64
        ).reshape(-1, 3)
        self.rig = rig
        self.mounts = list(rig.mounts)
        self.midx = np.array(
            [self.table.model_index(m.model.name) for m in self.mounts], dtype=np.int64
        )
        self.half = np.array([m.model.hfov / 2.0 for m in self.mounts], dtype=np.float64)
        self.ds = np.ascontiguousarray(self.table.distances)
        self.angs = np.ascontiguousarray(self.table.angles_deg)
        self.prob = np.ascontiguousarray(self.table.prob)

    def probability(self, pose, cameras=None) -> np.ndarray:
        """P(read) of every marker from robot ``pose`` with the ``cameras`` (default: all)."""
        cams = range(len(self.mounts)) if cameras is None else list(cameras)
        cams = [i for i in cams if 0 <= i < len(self.mounts)]
        if len(self.mk) == 0 or not cams:
            return np.zeros(len(self.mk))
        cp = np.array([self.rig.camera_pose(pose, i) for i in cams], dtype=np.float64)
        # a marker is read when at least one camera reads it (independent cameras)
        return 1.0 - np.prod(1.0 - self._per_camera(cp, cams), axis=1)

    def _per_camera(self, cp: np.ndarray, cams: list[int]) -> np.ndarray:
        return _read_probability_per_camera(
            self.free,
            self.ox,
            self.oy,
            self.res,
            self.mk,
            np.ascontiguousarray(cp[:, [0, 1, 3]]),
            self.half[cams],
            self.midx[cams],
            self.ds,
            self.angs,
            self.prob,
        )

    def read_sightings(self, rng: np.random.Generator, pose, cameras=None):
        """One snapshot as the cameras deliver it: ``(ids, sightings)``.  Each camera reads each
        marker with its own table probability; a read's corners are the tag's projection from
        the true pose (:func:`runtime.localization.sighting.project_tag_corners`) with the
        range bias of the fit and ``CORNER_SIGMA_PX`` of pixel noise."""
        from runtime.localization.sighting import Sighting, project_tag_corners

        cams = range(len(self.mounts)) if cameras is None else list(cameras)
        cams = [i for i in cams if 0 <= i < len(self.mounts)]
        if len(self.mk) == 0 or not cams:
            return [], []
        cp = np.array([self.rig.camera_pose(pose, i) for i in cams], dtype=np.float64)
        p = self._per_camera(cp, cams)
        hit = rng.random(p.shape) < p
        views, centres, mm = self._geometry()
        sightings = []
        for k, ci in zip(*np.nonzero(hit)):
            cam = cams[ci]
            q = project_tag_corners(
                views[cam], pose, centres[k], float(self.mk[k, 2]), mm.tag_size, mm.mount_height
            )
            v = views[cam]
            if (
                q is None
                or q.min() < 0
                or q[:, 0].max() > v.width - 1
                or q[:, 1].max() > v.height - 1
            ):
                continue  # a tag cut by the image border is not read
            c = q.mean(axis=0)
            q = c + (q - c) / (1.0 + self.range_bias)  # the detector's range bias
            q = q + rng.normal(0.0, CORNER_SIGMA_PX, q.shape)
            corners = tuple(float(v) for v in q.ravel())
            sightings.append(Sighting(int(self.ids[k]), int(cam), corners))
        ids = sorted({s.tag_id for s in sightings})
        return ids, sightings

    def _geometry(self):
        if getattr(self, "_geo", None) is None:
            from runtime.localization.marker_geometry import tag_centres
            from runtime.localization.models.bearing import fitted_noise
            from runtime.localization.sighting import camera_views

            self.range_bias = float(fitted_noise()["range_rel_bias"])
            mm = self.site.marker_model
            centres = tag_centres(self.site.map, self.markers, tag_size=mm.tag_size)
            self._geo = (camera_views(self.rig), centres, mm)
        return self._geo

    def read(self, rng: np.random.Generator, pose, cameras=None) -> list[int]:
        """The sorted IDs one snapshot reads (a Bernoulli draw per marker)."""
        p = self.probability(pose, cameras)
        if len(p) == 0:
            return []
        hit = rng.random(len(p)) < p
        return sorted(int(i) for i in self.ids[hit])
