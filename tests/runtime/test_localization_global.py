"""Global localization in a symmetric corridor, and recovery from a kidnapping."""

import math

import numpy as np
import pytest

from placement.occupancy import OccupancyMap
from placement.placement_file import Marker
from placement.site import Site
from runtime.localization import CameraFov, load_filter_config, make_filter
from runtime.localization.visibility import build_rasters

RES = 0.05


def box(width_m, height_m):
    free = np.zeros((int(round(height_m / RES)) + 2, int(round(width_m / RES)) + 2), bool)
    free[1:-1, 1:-1] = True
    return OccupancyMap.from_free_mask(free, RES)


class Truth:
    """Noise-free detections from the true pose: in the marker's (binary) visibility raster
    and inside one of the cameras' FOV."""

    def __init__(self, site, markers, fov):
        self.site, self.markers, self.fov = site, markers, fov
        self.ras = build_rasters(site.map, markers, site.marker_model, load_filter_config("binary"))

    def seen(self, pose):
        r, c = self.site.map.world_to_cell(pose[0], pose[1])
        out = []
        for j, m in enumerate(self.markers):
            if self.ras.lookup(j, np.array([r]), np.array([c]))[0] <= 0:
                continue
            if self.fov is not None:
                b = math.atan2(m.y - pose[1], m.x - pose[0]) - pose[2]
                yaw, half = self.fov.arrays()
                if not any(
                    abs((b - y + math.pi) % (2 * math.pi) - math.pi) <= h for y, h in zip(yaw, half)
                ):
                    continue
            out.append(m.id)
        return out


def test_global_localization_in_a_symmetric_corridor_needs_a_marker():
    length = 16.0
    occ = box(length, 1.0)
    yc = RES + 0.5
    site = Site("corridor", occ, np.array([[1.0, yc]]), (1.0, yc, 0.0))
    # the corridor is symmetric end to end; one marker on the far end wall breaks the symmetry
    markers = [Marker(7, length + RES - 0.01, yc, math.pi)]
    truth = Truth(site, markers, None)
    cfg = {
        "base": "binary",
        "start": "uniform",
        "n_particles": 10_000,
        "occupied_weight": 0.0,  # particles driving into walls die: the map's own information
        "use_bump": False,
        "estimate": "mean",  # the spread asserted below is the whole cloud's
    }
    flt = make_filter(cfg, site, markers, seed=0)
    x = 1.0
    log = []
    for _ in range(27):
        x += 0.5
        flt.predict(0.5, 0.0)
        seen = truth.seen((x, yc, 0.0))
        flt.update_markers(seen)
        e = flt.estimate()
        log.append((x, bool(seen), e.spread, e.mean[0], e.mean[2]))
    first = next(i for i, row in enumerate(log) if row[1])
    assert log[first][0] > 11.0  # the marker is first seen ~4.5 m from the end wall
    # before it: the belief stays spread along the corridor (no convergence)
    assert min(row[2] for row in log[:first]) > 2.0
    # three detections later it has converged on the right end, heading +x
    for x, _, spread, mx, mth in log[first + 3 :]:
        assert spread < 0.7
        assert abs(mx - x) < 0.4
        assert abs(mth) < 0.1


def kidnap_room():
    size = 8.0
    occ = box(size, size)
    lo, hi = RES + 0.01, size + RES - 0.01
    markers = []
    for i, t in enumerate((0.15, 0.5, 0.85)):
        p = RES + t * size
        markers += [
            Marker(4 * i, p, lo, math.pi / 2),
            Marker(4 * i + 1, p, hi, -math.pi / 2),
            Marker(4 * i + 2, lo, p, 0.0),
            Marker(4 * i + 3, hi, p, math.pi),
        ]
    return Site("room", occ, np.array([[2.0, 2.0]]), (2.0, 2.0, 0.0)), markers


def spin_with_kidnap(name, seed=3):
    site, markers = kidnap_room()
    fov = CameraFov.ring(5, 28.5)
    truth = Truth(site, markers, fov)
    flt = make_filter({"base": name, "n_particles": 5000, "use_bump": False}, site, markers, seed)
    pose = np.array([2.0, 2.0, 0.0])
    flt.reset(pose=tuple(pose))
    errors, injected, early = [], 0, 0
    for k in range(32):
        if k == 8:
            pose = np.array([4.3, 3.7, 2.0])  # carried away; the filter is not told
        pose[2] = (pose[2] + 0.6 + math.pi) % (2 * math.pi) - math.pi
        flt.predict(0.0, 0.6)  # spinning in place, observing with five cameras
        info = flt.update_markers(truth.seen(pose), fov=fov)
        injected += info.injected if k >= 8 else 0
        early += info.injected if k < 8 else 0
        e = flt.estimate()
        errors.append(math.hypot(e.mean[0] - pose[0], e.mean[1] - pose[1]))
    spin_with_kidnap.early = early
    return np.array(errors), injected


@pytest.mark.parametrize("seed", [3, 4])
def test_amcl_recovery_recovers_from_a_kidnapping(seed):
    err, injected = spin_with_kidnap("amcl-recovery", seed)
    assert np.max(err[:8]) < 0.3  # tracking before the kidnapping
    assert err[8] > 2.0  # then lost
    assert injected > 0
    assert spin_with_kidnap.early == 0  # never while it was tracking
    # found again, to within the patch that 3-4 binary sectors leave when spinning in place
    # (no translation, so no position diffusion: seeds 0-9 give medians of 0.1-0.6 m)
    assert np.median(err[16:]) < 0.8
    assert np.median(err[16:]) < 0.3 * err[8]


def test_without_recovery_the_kidnapped_filter_stays_lost():
    err, injected = spin_with_kidnap("binary")
    assert np.max(err[:8]) < 0.3
    assert injected == 0
    assert np.min(err[8:]) > 2.0
