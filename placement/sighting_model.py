"""Which markers a stop of the route reads, from the robot's measured detection table.

The thesis's visibility (§3.2, :mod:`placement.visibility`) is an annulus sector per marker:
seen from 0.7 to 4.5 m within ±30° of its facing direction.  The robot's own detector, measured
through the renderer (:mod:`placement.detection_table`, ``robot-sim calibrate``), reads far
wider than that at the same reach: 60-70° off the marker's axis at 1-2 m, ±50° at 3 m, ±20-30°
at 3.75-4.25 m, and on axis to 4.5 m with the LC310 (the calibration's own estimate is R =
4.25 m).  In a hallway most markers are seen obliquely, so a scorer built on the sector can
misjudge which placement the robot localizes best with (the two-site report: on ECS the
sector's ``ekf-waypoints`` ranked uniform's waypoints worst, where the robot's filter error at
arrival was among the smallest).

:class:`SightingModel` gives the probability that one stop (two snapshots, before and after the
observation turn) reads a marker at a distance and view angle:

    q = Σ_c (hfov_c / 360°) · p_c(distance, view angle),   P = 1 − (1 − q)^snapshots

the chance that a marker at a random bearing is in camera c's field of view, times that camera
model's measured read rate, summed over the rig (the cameras' fields do not overlap), and the
snapshots taken as independent.  This is an approximation chosen from the rig's geometry, not
fitted to any run: the five cameras cover 75 % of the circle per snapshot, and the 36° turn
moves the gaps.  Line of sight is traced on the occupancy grid as the sector visibility does.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from placement.detection_table import DetectionTable
from placement.occupancy import FREE, OccupancyMap
from placement.visibility import _los
from plumbing.errors import InputError
from plumbing.kernel_cache import njit

# The robot's five cameras, model and horizontal field of view (runtime's default robot file;
# tests/placement/test_sighting_model.py checks that they agree).
RIG_CAMERAS: tuple[tuple[str, float], ...] = (
    ("MLC3000", 57.0),
    ("LC310", 50.0),
    ("MLC3000", 57.0),
    ("LC310", 50.0),
    ("MLC3000", 57.0),
)
SNAPSHOTS = 2  # per stop: before and after the observation turn
# Candidate-stop pairs in reach and in sight, at most: the kernel stops there, so its arrays
# (and the information rows built from them, 48 bytes each) stay under ~300 MB.
MAX_PAIRS = 4_000_000


@njit(cache=True)
def _pairs_in_reach(free, ox, oy, res, cand, stops, d_min, d_max, max_view, max_pairs):
    """(candidate, stop) index pairs within [d_min, d_max] m, within ``max_view`` rad of the
    marker's facing direction, and in line of sight; with their distance and view angle.
    More than ``max_pairs`` of them: the first ``max_pairs + 1`` (the caller refuses)."""
    n, s_count = cand.shape[0], stops.shape[0]
    cap = 1024
    pj = np.empty(cap, np.int64)
    ps = np.empty(cap, np.int64)
    pd = np.empty(cap)
    pa = np.empty(cap)
    m = 0
    for j in range(n):
        mx, my, th = cand[j, 0], cand[j, 1], cand[j, 2]
        for s in range(s_count):
            dx = stops[s, 0] - mx  # marker -> robot
            dy = stops[s, 1] - my
            d = math.hypot(dx, dy)
            if d < d_min or d > d_max:
                continue
            rel = math.atan2(dy, dx) - th
            view = math.atan2(math.sin(rel), math.cos(rel))
            if abs(view) > max_view:
                continue
            if not _los(free, (mx - ox) / res, (my - oy) / res, (stops[s, 0] - ox) / res,
                        (stops[s, 1] - oy) / res):  # fmt: skip
                continue
            if m > max_pairs:
                return pj[:m], ps[:m], pd[:m], pa[:m]
            if m == cap:
                cap *= 2
                pj = np.concatenate((pj, np.empty(cap - m, np.int64)))
                ps = np.concatenate((ps, np.empty(cap - m, np.int64)))
                pd = np.concatenate((pd, np.empty(cap - m)))
                pa = np.concatenate((pa, np.empty(cap - m)))
            pj[m], ps[m], pd[m], pa[m] = j, s, d, view
            m += 1
    return pj[:m], ps[:m], pd[:m], pa[:m]


@dataclass(frozen=True)
class SightingModel:
    """P(one stop reads a marker) from the measured table (module doc)."""

    table: DetectionTable
    cameras: tuple[tuple[str, float], ...] = RIG_CAMERAS
    snapshots: int = SNAPSHOTS

    def __post_init__(self) -> None:
        for name, hfov in self.cameras:
            self.table.model_index(name)  # an unknown model fails here, by name
            if not 0.0 < hfov <= 360.0:
                raise ValueError(f"camera field of view must be in (0, 360] degrees: {hfov}")
        if not 1 <= self.snapshots <= 100:
            raise ValueError(f"snapshots must be 1..100, got {self.snapshots}")

    def stop_probability(self, distance, view) -> np.ndarray:
        """P(read at one stop) for markers at ``distance`` m and ``view`` rad (arrays)."""
        q = np.zeros(np.broadcast(np.asarray(distance), np.asarray(view)).shape)
        for name, hfov in self.cameras:
            q = q + (hfov / 360.0) * np.asarray(self.table.probability(name, distance, view))
        q = np.clip(q, 0.0, 1.0)
        return 1.0 - (1.0 - q) ** self.snapshots

    def pairs(
        self, occ: OccupancyMap, candidates: np.ndarray, stops_xy: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(candidate, stop, P(read)) for every pair the table gives a chance (P > 0)."""
        free = np.ascontiguousarray(occ.state == FREE)
        cand = np.ascontiguousarray(candidates, dtype=np.float64).reshape(-1, 3)
        stops = np.ascontiguousarray(stops_xy, dtype=np.float64).reshape(-1, 2)
        t = self.table
        pj, ps, d, view = _pairs_in_reach(
            free, float(occ.origin[0]), float(occ.origin[1]), float(occ.resolution), cand,
            stops, float(t.distances[0]), float(t.distances[-1]),
            math.radians(float(max(abs(t.angles_deg[0]), abs(t.angles_deg[-1])))), MAX_PAIRS,
        )  # fmt: skip
        if pj.size > MAX_PAIRS:
            raise InputError(
                "<problem>",
                f"more than {MAX_PAIRS} candidate-stop sightings ({cand.shape[0]} candidates, "
                f"{stops.shape[0]} stops): sample fewer candidates or a shorter route",
                "candidates",
            )
        p = self.stop_probability(d, view)
        keep = p > 0.0
        return pj[keep], ps[keep], p[keep]


_DEFAULT: SightingModel | None = None


def default_sighting_model() -> SightingModel:
    """The bundled table with the robot's rig (loaded once)."""
    global _DEFAULT
    if _DEFAULT is None:
        _DEFAULT = SightingModel(DetectionTable.load())
    return _DEFAULT


__all__ = ["RIG_CAMERAS", "SightingModel", "default_sighting_model"]
