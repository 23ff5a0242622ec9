"""The Reuleaux construction of §3.2.1 / App. B, checked numerically against its formulas."""

import math

import numpy as np
import pytest

from placement.reuleaux import (
    check,
    derived_area,
    disk_overlap_area,
    printed_area,
    printed_max_deviation,
    reuleaux_poses,
    vertex_distance,
)
from placement.site import MarkerModel

FULL_DISK = dict(alpha=math.pi, r=0.0)  # the idealisation the thesis's argument assumes
R = 4.5


def test_generator_puts_three_markers_at_r_w_facing_the_waypoint():
    wps = [(1.0, 2.0), (5.0, -1.0)]
    poses = reuleaux_poses(wps, r_w=1.5)
    assert poses.shape == (6, 3)
    for i, (wx, wy) in enumerate(wps):
        trio = poses[3 * i : 3 * i + 3]
        np.testing.assert_allclose(np.hypot(trio[:, 0] - wx, trio[:, 1] - wy), 1.5)
        # Facing the waypoint: one step along theta gets closer by that step.
        ahead = trio[:, :2] + 0.1 * np.c_[np.cos(trio[:, 2]), np.sin(trio[:, 2])]
        np.testing.assert_allclose(np.hypot(ahead[:, 0] - wx, ahead[:, 1] - wy), 1.4, atol=1e-9)
        ang = np.sort(np.mod(np.arctan2(trio[:, 1] - wy, trio[:, 0] - wx), 2 * math.pi))
        np.testing.assert_allclose(np.diff(ang), 2 * math.pi / 3, atol=1e-9)


def test_true_reuleaux_case_matches_the_derivation_not_the_printed_area():
    # At R = sqrt(3) r_w each marker lies on the other two circles: a true Reuleaux triangle.
    r_w = R / math.sqrt(3)
    c = check(MarkerModel(R=R, **FULL_DISK), r_w, step=0.01)
    assert c.numeric_area == pytest.approx(c.derived_area, abs=c.numeric_area_err)
    assert c.derived_area == pytest.approx(0.5 * (math.pi - math.sqrt(3)) * R**2, rel=1e-9)
    assert c.disk_overlap_area == pytest.approx(c.derived_area, rel=1e-9)
    # The printed formula multiplies by (1 - 1/sqrt 3) where the derivation divides: ~31x small.
    assert c.printed_area / c.derived_area == pytest.approx((1 - 1 / math.sqrt(3)) ** 4, rel=1e-9)
    assert c.numeric_area > 25 * c.printed_area
    # d: equality with the thesis's bound here.
    assert c.numeric_max_deviation == pytest.approx(c.printed_max_deviation, abs=0.02)


@pytest.mark.parametrize("r_w, derived_is", [(2.0, "over"), (3.75, "under")])
def test_elsewhere_neither_formula_is_the_overlap_area(r_w, derived_is):
    c = check(MarkerModel(R=R, **FULL_DISK), r_w, step=0.01)
    # The closed form for three disks is the real area.
    assert c.numeric_area == pytest.approx(c.disk_overlap_area, abs=c.numeric_area_err)
    gap = c.derived_area - c.numeric_area
    assert abs(gap) > 3 * c.numeric_area_err  # a real difference, beyond the grid error
    assert (gap > 0) == (derived_is == "over")
    assert c.printed_area < 0.1 * c.numeric_area


def test_max_deviation_bound_fails_between_r_w_and_sqrt3_r_w():
    r_w = R / 1.2
    c = check(MarkerModel(R=R, **FULL_DISK), r_w, step=0.01)
    assert c.numeric_max_deviation == pytest.approx(vertex_distance(R, r_w), abs=0.02)
    assert c.numeric_max_deviation > 1.15 * printed_max_deviation(R, r_w)
    # ... and holds (is an upper bound) beyond sqrt(3) r_w.
    for rw in (1.0, 2.0, 2.5):
        assert vertex_distance(R, rw) <= printed_max_deviation(R, rw)


def test_thesis_marker_sector_clips_the_patch():
    # alpha = 30 deg, r = 0.7, R = 4.5: the +-30 deg sectors cut the vertices off.
    c = check(MarkerModel(), 2.0, step=0.01)
    assert c.numeric_area < 0.25 * disk_overlap_area(R, 2.0)
    assert c.numeric_max_deviation < 0.5 * vertex_distance(R, 2.0)
    assert derived_area(R, 2.0) > printed_area(R, 2.0)


def test_the_library_visibility_grids_of_the_generated_trio_give_the_same_patch():
    # Open space (no walls in range): the AND of the three discretized visibility grids
    # (placement.visibility, line of sight and all) is the numerical Reuleaux patch.
    from placement.occupancy import OccupancyMap
    from placement.visibility import visibility_grid

    res = 0.05
    occ = OccupancyMap.from_free_mask(np.ones((400, 400), bool), res, origin=(-10.0, -10.0))
    model = MarkerModel()
    wp = (0.0125, 0.0125)  # off the cell lattice, so no sample sits exactly on a sector edge
    both = np.ones(occ.shape, bool)
    for x, y, t in reuleaux_poses([wp], r_w=2.0):
        both &= visibility_grid(occ, x, y, t, model)
    c = check(model, 2.0, step=0.01)
    area = both.sum() * res * res
    assert area == pytest.approx(c.numeric_area, rel=0.05)
    r, col = occ.world_to_cell(*wp)
    assert both[r, col]  # the waypoint is inside its patch
