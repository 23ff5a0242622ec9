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


class WideDetector:
    """A detector that disagrees with the binary visibility model the way the rendered cameras
    do: it finds tags up to 75° off their normal (the model's sector: ±30°) within 4 m, in a
    camera's FOV, and misses one in five."""

    def __init__(self, markers, fov, seed=0):
        self.markers, self.fov = markers, fov
        self.rng = np.random.default_rng(seed)

    def seen(self, pose):
        yaw, half = self.fov.arrays()
        out = []
        for m in self.markers:
            dx, dy = pose[0] - m.x, pose[1] - m.y
            off = abs((math.atan2(dy, dx) - m.theta + math.pi) % (2 * math.pi) - math.pi)
            if math.hypot(dx, dy) > 4.0 or off > math.radians(75):
                continue
            b = math.atan2(-dy, -dx) - pose[2]
            in_view = any(
                abs((b - y + math.pi) % (2 * math.pi) - math.pi) <= h for y, h in zip(yaw, half)
            )
            if in_view and self.rng.random() > 0.2:
                out.append(m.id)
        return out


def patrol_with_recovery(kidnap_at=None, seed=0, steps=60):
    """amcl-recovery on a robot driving a square in the kidnap room and turning at each corner,
    with the wide detector; carried away at step ``kidnap_at`` (if given).  Returns the
    particles injected before and after that step, and the errors."""
    site, markers = kidnap_room()
    fov = CameraFov.ring(5, 28.5)
    det = WideDetector(markers, fov, seed)
    flt = make_filter({"base": "amcl-recovery", "use_bump": False}, site, markers, seed)
    pose = np.array([2.0, 2.0, 0.0])
    flt.reset(pose=tuple(pose))
    before = after = 0
    errors = []
    for k in range(steps):
        turn = math.pi / 2 if k % 8 == 7 else 0.0
        d = 0.0 if turn else 0.5
        if kidnap_at is not None and k == kidnap_at:
            pose = np.array([6.0, 5.5, pose[2] + 2.5])  # carried away; the filter is not told
        pose[2] = (pose[2] + turn + math.pi) % (2 * math.pi) - math.pi
        pose[0] += d * math.cos(pose[2])
        pose[1] += d * math.sin(pose[2])
        flt.predict(d, turn)
        info = flt.update_markers(det.seen(pose), fov=fov)
        if kidnap_at is None or k < kidnap_at:
            before += info.injected
        else:
            after += info.injected
        e = flt.estimate()
        errors.append(math.hypot(e.mean[0] - pose[0], e.mean[1] - pose[1]))
    return before, after, np.array(errors)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_amcl_recovery_does_not_inject_while_tracking_with_a_mismatched_detector(seed):
    # the visibility model misjudges most detections (a factor 0.18 each): the raw fit dips on
    # most snapshots, which the linear averages read as a drop; the filter tracks throughout
    before, _, err = patrol_with_recovery(seed=seed)
    assert np.median(err) < 0.5
    assert before == 0


def test_amcl_recovery_still_injects_after_a_kidnapping_with_a_mismatched_detector():
    _, after, err = patrol_with_recovery(kidnap_at=30, seed=0)
    assert err[30] > 2.0
    assert after > 0


def test_range_bearing_recovery_fit_does_not_follow_the_number_of_sightings():
    # the geometric models' likelihood comes back relative to the best particle; the fit must
    # use its absolute scale, or a snapshot with more sightings than the last one (a larger
    # reference likelihood) reads as a drop.  Driving the square, 0-6 sightings a snapshot.
    from runtime.camera_models import thesis_rig
    from runtime.localization.bench import _snapshot_sightings
    from runtime.localization.sighting import Observation, camera_views

    site, markers = kidnap_room()
    views = camera_views(thesis_rig())
    cfg = {"base": "range-bearing", "recovery": True, "use_bump": False}
    counts, injected = [], {}
    for kidnap_at in (None, 30):
        flt = make_filter(cfg, site, markers, seed=0)
        pose = np.array([2.0, 2.0, 0.0])
        flt.reset(pose=tuple(pose))
        injected[kidnap_at] = [0, 0]
        for k in range(60):
            turn = math.pi / 2 if k % 8 == 7 else 0.0
            d = 0.0 if turn else 0.5
            if kidnap_at is not None and k == kidnap_at:
                pose = np.array([6.0, 5.5, pose[2] + 2.5])
            pose[2] = (pose[2] + turn + math.pi) % (2 * math.pi) - math.pi
            pose[0] += d * math.cos(pose[2])
            pose[1] += d * math.sin(pose[2])
            flt.predict(d, turn)
            ss = _snapshot_sightings(site, markers, tuple(pose), views)
            counts.append(len(ss))
            info = flt.update(Observation(tuple(ss), tuple(range(len(views))), views))
            injected[kidnap_at][kidnap_at is not None and k >= kidnap_at] += info.injected
    assert max(counts) - min(counts) >= 3
    assert injected[None] == [0, 0]  # tracking: never
    assert injected[30][0] == 0 and injected[30][1] > 0  # after the kidnapping: yes
