"""Visibility models (§3.1.3, App. A): limits, normalizations, line of sight, kernels."""

import math

import numpy as np
import pytest
from scipy.integrate import quad

from placement.occupancy import OccupancyMap
from placement.placement_file import Marker
from placement.site import MarkerModel, Site
from runtime.localization import CameraFov, load_filter_config
from runtime.localization.fov_table import build_fov_table, diamond
from runtime.localization.observation import (
    marker_likelihood_csr,
    marker_likelihood_kernel,
    marker_likelihood_numpy,
)
from runtime.localization.visibility import (
    build_cell_index,
    build_rasters,
    gradient_h_r,
    gradient_h_theta,
    gradient_nu_r,
    gradient_nu_theta,
    gradient_nu_theta_as_printed,
    visibility_value,
    wrap,
)

MODEL = MarkerModel()  # α = 30°, r = 0.7, R = 4.5


def room(size=10.0, res=0.05, wall_x=None):
    n = int(round(size / res))
    free = np.zeros((n, n), bool)
    free[1:-1, 1:-1] = True
    if wall_x is not None:  # a wall across the room, with a gap at the top
        c = int(round(wall_x / res))
        free[: int(0.8 * n), c : c + 2] = False
    return OccupancyMap.from_free_mask(free, res)


def test_uniform_density_value_and_its_weak_effect():
    assert MODEL.sector_area == pytest.approx(10.35, abs=0.01)  # ν = α (R² − r²) in m²
    cfg = load_filter_config("thesis")
    p = visibility_value(2.0, 0.0, MODEL, cfg)
    assert p == pytest.approx(1 / MODEL.sector_area)
    # a detection raises a particle's weight inside the sector by only ≈ 1.4×
    a, b = cfg.p_z1_v1, cfg.p_z1_v0
    assert (a * p + b * (1 - p)) / b == pytest.approx(1.45, abs=0.02)


def test_uniform_is_proportional_to_binary_inside_and_zero_outside():
    r = np.linspace(0, 6, 301)[:, None]
    d = np.linspace(-math.pi, math.pi, 181)[None, :]
    uni = visibility_value(r, d, MODEL, load_filter_config("thesis"))
    binary = visibility_value(r, d, MODEL, load_filter_config("binary"))
    assert set(np.unique(binary)) == {0.0, 1.0}
    np.testing.assert_allclose(uni, binary / MODEL.sector_area)


def test_gradient_with_steep_betas_tends_to_binary_and_normalized_to_a_constant():
    r = np.linspace(0.01, 6, 400)[:, None]
    d = np.linspace(-math.pi, math.pi, 361)[None, :]
    binary = visibility_value(r, d, MODEL, load_filter_config("binary"))
    # keep away from the edges, where the limit is 1/2
    edge = (
        (np.abs(r - MODEL.r) < 0.05)
        | (np.abs(r - MODEL.R) < 0.05)
        | (np.abs(np.abs(d) - MODEL.alpha) < 0.02)
    )
    errs = []
    for beta in (10.0, 100.0, 1000.0):
        cfg = load_filter_config(
            {
                "base": "gradient",
                "gradient_normalize": False,
                "gradient_beta_rmin": beta,
                "gradient_beta_rmax": beta,
                "gradient_beta_theta": 2 * beta,
            }
        )
        g = visibility_value(r, d, MODEL, cfg)
        errs.append(np.max(np.abs(g - binary)[~edge]))
    assert errs[0] > errs[1] > errs[2] and errs[2] < 1e-6
    steep = {"gradient_beta_rmin": 1e3, "gradient_beta_rmax": 1e3, "gradient_beta_theta": 2e3}
    g = visibility_value(r, d, MODEL, load_filter_config({"base": "gradient", **steep}))
    inside = (binary == 1) & ~edge
    # A.6's normalization is per m·rad, not per m²: the limit is 1/((R − r)·2α), not 1/ν
    np.testing.assert_allclose(g[inside], 1 / ((MODEL.R - MODEL.r) * 2 * MODEL.alpha), rtol=1e-3)


@pytest.mark.parametrize("b1, b2", [(10.0, 5.0), (3.0, 2.0), (50.0, 50.0)])
def test_a4_normalization_is_the_integral(b1, b2):
    num, _ = quad(lambda r: float(gradient_h_r(r, MODEL, b1, b2)), 0, 60, limit=200)
    assert gradient_nu_r(MODEL, b1, b2) == pytest.approx(num, rel=1e-6)


@pytest.mark.parametrize("beta", [5.0, 20.0, 100.0])
def test_a5_as_printed_has_the_wrong_sign(beta):
    num, _ = quad(lambda w: float(gradient_h_theta(w, MODEL.alpha, beta)), -math.pi, math.pi)
    assert gradient_nu_theta(MODEL.alpha, beta) == pytest.approx(num, rel=1e-6)
    assert gradient_nu_theta_as_printed(MODEL.alpha, beta) == pytest.approx(-num, rel=1e-6)


def test_sector_wraps_the_angle_near_pi():
    cfg = load_filter_config("binary")
    m = MarkerModel()
    # a marker facing θ_j = π, particle at bearing −π + 0.1 from it: |ω − θ_j| = 2π − 0.1 raw
    delta = wrap(np.array([-math.pi + 0.1]) - math.pi)
    assert visibility_value(2.0, delta, m, cfg)[0] == 1.0


def test_line_of_sight_blocks_the_raster_behind_a_wall():
    occ = room(wall_x=5.0)
    mk = [Marker(1, 3.0, 2.0, 0.0)]  # facing +x, the wall at x = 5 in between for y < 8
    ras = build_rasters(occ, mk, MODEL, load_filter_config("binary"))
    row, col = occ.world_to_cell(np.array([4.0, 6.0]), np.array([2.0, 2.0]))
    assert ras.lookup(0, row, col).tolist() == [1.0, 0.0]
    cfg = load_filter_config({"base": "binary", "line_of_sight": False})
    no_los = build_rasters(occ, mk, MODEL, cfg)
    assert no_los.lookup(0, row, col).tolist() == [1.0, 1.0]


def test_gradient_raster_reaches_past_R_and_respects_line_of_sight():
    occ = room(wall_x=5.0)
    mk = [Marker(1, 3.0, 2.0, 0.0)]
    ras = build_rasters(occ, mk, MODEL, load_filter_config("gradient"))
    xs = np.array([3.0 + 1.9, 3.0 + 2.0, 3.0 + 2 * math.cos(1.05)])
    ys = np.array([2.0, 2.0, 2.0 + 2 * math.sin(1.05)])
    v = ras.lookup(0, *occ.world_to_cell(xs, ys))
    assert v[0] > 0.2 and v[1] == 0.0  # just before the wall; behind it
    assert 0 < v[2] < 1e-3  # 60° off the facing (α = 30°): the sigmoids' tail, tiny, not zero


def test_fov_table_matches_atan2_exactly():
    rng = np.random.default_rng(3)
    yaw, half = CameraFov.ring(5, 28.5).arrays()
    tab = build_fov_table(yaw, half)
    ang = rng.uniform(-math.pi, math.pi, 100_000)
    # + the exact FOV edges, the worst case for a table
    ang = np.concatenate([ang, wrap(yaw + half), wrap(yaw - half), wrap(yaw + half + 1e-9)])
    x, y = np.cos(ang), np.sin(ang)
    pa = np.array([diamond(a, b) for a, b in zip(x[:2000], y[:2000])])
    order = np.argsort(ang[:2000] % (2 * math.pi))
    assert np.all(np.diff(pa[order]) >= 0)  # monotone in the angle over [0, 2π)
    inside = np.zeros(ang.size, bool)
    for q, h in zip(yaw, half):
        inside |= np.abs(wrap(ang - q)) <= h
    dense_w = np.ones(ang.size)
    # the dense kernel with one marker at the origin and particles on the unit circle
    parts = np.column_stack([-x, -y, np.zeros(ang.size)])
    hcs = np.column_stack([np.ones(ang.size), np.zeros(ang.size)])
    one = np.zeros(1)
    marker_likelihood_kernel(
        parts, hcs, dense_w, -50.0, -50.0, 1.0, one, one, np.zeros(1, np.int64),
        np.zeros(1, np.int64), np.zeros(1, np.int64), np.zeros(1, np.int64),
        np.zeros(1, np.int64), np.zeros(1, np.float32), np.zeros(1, np.int8), 2, tab, yaw,
        np.cos(half), 4.0, 0.85, 0.15, 0.15, 0.5,
    )  # fmt: skip
    seen = dense_w == 0.5
    mism = seen != inside
    # only directions within float rounding of an edge may disagree
    assert mism.sum() <= 6


@pytest.mark.parametrize("rule", ["never", "always", "fov"])
@pytest.mark.parametrize("vis", ["uniform", "binary", "gradient"])
def test_numba_kernels_equal_the_numpy_reference(rule, vis):
    occ = room(wall_x=6.0)
    rng = np.random.default_rng(5)
    markers = [
        Marker(i, float(rng.uniform(1, 9)), float(rng.uniform(1, 9)), float(rng.uniform(-3, 3)))
        for i in range(12)
    ]
    cfg = load_filter_config({"base": "thesis", "visibility": vis, "undetected_rule": rule})
    ras = build_rasters(occ, markers, MODEL, cfg)
    cix = build_cell_index(ras, occ.shape)
    parts = np.column_stack(
        [rng.uniform(-0.5, 10.5, 20000), rng.uniform(-0.5, 10.5, 20000), rng.uniform(-4, 4, 20000)]
    )
    hcs = np.column_stack([np.cos(parts[:, 2]), np.sin(parts[:, 2])])
    z = (rng.random(12) < 0.4).astype(np.int8)
    yaw, half = CameraFov.ring(5, 28.5).arrays()
    tab = build_fov_table(yaw, half)
    table = (0.85, 0.15, 0.15, 0.85)
    code = {"never": 0, "always": 1, "fov": 2}[rule]
    ref = marker_likelihood_numpy(parts, ras, z, rule, yaw, half, MODEL.R, table)
    w1 = np.ones(len(parts))
    marker_likelihood_csr(
        parts, hcs, w1, 0.0, 0.0, 1 / occ.resolution, occ.shape[0], occ.shape[1], cix.indptr,
        cix.ent_j, cix.ent_pv, ras.mx, ras.my, z, int(z.sum()), code, tab, yaw, np.cos(half),
        MODEL.R**2, *table,
    )  # fmt: skip
    w2 = np.ones(len(parts))
    marker_likelihood_kernel(
        parts, hcs, w2, 0.0, 0.0, 1 / occ.resolution, ras.mx, ras.my, ras.row0, ras.col0,
        ras.nrows, ras.ncols, ras.offset, ras.data, z, code, tab, yaw, np.cos(half),
        MODEL.R**2, *table,
    )  # fmt: skip
    np.testing.assert_allclose(w1, ref, rtol=1e-9)
    np.testing.assert_allclose(w2, ref, rtol=1e-9)
    assert np.ptp(ref) > 0  # the case is not trivial


def test_particle_visibility_is_the_placement_raster():
    """The binary raster is exactly placement.visibility.visibility_grid (same cells)."""
    from placement.visibility import visibility_grid

    occ = room(wall_x=6.0)
    mk = Marker(4, 2.0, 3.0, 0.3)
    ras = build_rasters(occ, [mk], MODEL, load_filter_config("binary"))
    grid = visibility_grid(occ, mk.x, mk.y, mk.theta, MODEL)
    rows, cols = np.nonzero(np.ones(occ.shape, bool))
    mine = ras.lookup(0, rows, cols).reshape(occ.shape)
    np.testing.assert_array_equal(mine > 0, grid)
    assert grid.sum() > 1000


def test_site_fixture_unused_guard():
    # Site is part of the public model; keep the import meaningful for readers
    assert Site.default_start(np.array([[0.0, 0.0], [1.0, 1.0]]))[2] == pytest.approx(math.pi / 4)
