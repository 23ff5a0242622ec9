"""The particle filter converges to the exact histogram posterior as N grows (tiny map)."""

import math

import numpy as np
import pytest

from placement.occupancy import OccupancyMap
from placement.placement_file import Marker
from placement.site import Site
from runtime.localization import CameraFov, make_filter

COMMON = {
    "visibility": "binary",
    "start_sigma": [0.15, 0.15, 0.25],
    "lin_var_per_m": 0.01,
    "ang_var_per_rad": 0.01,
    "drift_var_per_m": 0.005,
    "use_bump": False,
}
STEPS = [((0.5, 0.2), [1]), ((0.4, -0.1), [1, 2]), ((0.3, 0.0), [])]


@pytest.fixture(scope="module")
def world():
    free = np.zeros((40, 60), bool)  # a 3 m x 2 m room, 0.05 m cells
    free[1:-1, 1:-1] = True
    occ = OccupancyMap.from_free_mask(free, 0.05)
    site = Site("tiny", occ, np.array([[0.8, 1.0]]), (0.8, 1.0, 0.0))
    markers = [Marker(1, 2.0, 0.06, math.pi / 2), Marker(2, 2.94, 1.2, math.pi)]
    return site, markers


def run(flt, site):
    fov = CameraFov.ring(5, 28.5)
    flt.reset(pose=site.start)
    for (d_lin, d_ang), seen in STEPS:
        flt.predict(d_lin, d_ang)
        flt.update_markers(seen, fov=fov)
    return flt.estimate()


def coarse_xy(est, occ, k=4):
    """x–y marginal on 0.2 m bins (k x k cells)."""
    row, col = occ.world_to_cell(est.particles[:, 0], est.particles[:, 1])
    ok = occ.in_bounds(row, col)
    q = np.zeros(occ.shape)
    np.add.at(q, (row[ok], col[ok]), est.weights[ok])
    r, c = q.shape
    q = q[: r // k * k, : c // k * k].reshape(r // k, k, c // k, k).sum(axis=(1, 3))
    return q / q.sum()


@pytest.fixture(scope="module")
def exact(world):
    site, markers = world
    hist = make_filter({"base": "histogram", **COMMON, "hist_n_theta": 72}, site, markers)
    return run(hist, site)


def test_total_variation_to_the_exact_posterior_falls_with_n(world, exact):
    site, markers = world
    p = coarse_xy(exact, site.map)
    tv = {}
    for n in (100, 1000, 10_000, 100_000):
        vals = []
        for seed in range(3):
            flt = make_filter({"base": "binary", **COMMON, "n_particles": n}, site, markers, seed)
            vals.append(0.5 * np.abs(coarse_xy(run(flt, site), site.map) - p).sum())
        tv[n] = float(np.mean(vals))
    ns = sorted(tv)
    assert all(tv[a] > tv[b] for a, b in zip(ns, ns[1:])), tv
    # Monte Carlo error ~ 1/sqrt(N) down to the grid's discretization floor
    assert tv[100] > 0.2 and tv[100_000] < 0.05, tv


def test_exact_and_particle_moments_agree(world, exact):
    site, markers = world
    flt = make_filter({"base": "binary", **COMMON, "n_particles": 100_000}, site, markers, 9)
    est = run(flt, site)
    np.testing.assert_allclose(est.mean[:2], exact.mean[:2], atol=0.02)
    assert est.mean[2] == pytest.approx(exact.mean[2], abs=0.03)
    assert est.spread == pytest.approx(exact.spread, rel=0.1)
    # the belief did move: the marker updates pulled it off the odometry-only prediction
    assert exact.spread < 0.4


def test_histogram_rejects_a_map_too_large():
    from codec.errors import InputError

    occ = OccupancyMap.from_free_mask(np.ones((500, 500), bool), 0.05)
    site = Site("big", occ, np.array([[1.0, 1.0]]), (1.0, 1.0, 0.0))
    with pytest.raises(InputError) as err:
        make_filter("histogram", site, [])
    assert err.value.field == "hist_max_states"
