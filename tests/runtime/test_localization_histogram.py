"""The particle filter converges to the exact histogram posterior as N grows (tiny map)."""

import math
from pathlib import Path

import numpy as np
import pytest

from placement.ecs import BUNDLED_DIR as ECS_DIR
from placement.occupancy import OccupancyMap
from placement.placement_file import Marker
from placement.site import Site
from runtime.localization import CameraFov, load_filter_config, make_filter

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


def test_a_band_around_a_huge_route_is_refused_before_the_work():
    from plumbing.errors import InputError

    occ = OccupancyMap.from_free_mask(np.ones((500, 500), bool), 0.05)
    route = np.column_stack([np.linspace(1, 20, 10_000), np.full(10_000, 5.0)])
    site = Site("long", occ, route, (1.0, 5.0, 0.0))
    with pytest.raises(InputError) as err:  # 250 000 cells x 10 000 waypoints
        make_filter({"base": "histogram", "hist_band_m": 1.0, "use_markers": False}, site, [])
    assert err.value.field == "hist_band_m"
    flt = make_filter(
        {"base": "histogram", "hist_band_m": 1.0, "hist_cell_m": 0.5, "use_markers": False},
        Site("short", occ, route[::100], (1.0, 5.0, 0.0)), [],
    )  # fmt: skip
    # 0.5 m cells whose centre is within 1 m of the line y = 5 from x = 1 to 19.8: 4 rows x 41
    assert sorted(set(flt.cell_y)) == [4.25, 4.75, 5.25, 5.75] and flt.n == 4 * 41 * 36


def test_histogram_rejects_a_map_too_large():
    from plumbing.errors import InputError

    occ = OccupancyMap.from_free_mask(np.ones((500, 500), bool), 0.05)
    site = Site("big", occ, np.array([[1.0, 1.0]]), (1.0, 1.0, 0.0))
    with pytest.raises(InputError) as err:
        make_filter("histogram", site, [])
    assert err.value.field == "hist_max_states"


# --- sparse states, scatter predict, rotating bins: the same posterior, on the ECS site --------
SAMPLE = Path(__file__).resolve().parents[2] / "recordings" / "sample" / "ecs-cd-s0.mcap"
ECS = ECS_DIR / "site.yaml"


def shift_add(dst, src, sr, sc, w):
    """dst[r + sr, c + sc] += w src[r, c] where both are on the grid."""
    rows, cols = src.shape
    r_in, c_in = slice(max(0, -sr), min(rows, rows - sr)), slice(max(0, -sc), min(cols, cols - sc))
    r_out, c_out = slice(max(0, sr), min(rows, rows + sr)), slice(max(0, sc), min(cols, cols + sc))
    if r_in.start < r_in.stop and c_in.start < c_in.stop:
        dst[r_out, c_out] += w * src[r_in, c_in]


def dense_move(b, thetas, xp, qp, xg, qg, d_lin, s_drift, res, dtheta):
    """The straight move as the dense filter did it: every node's mass, 4 cells x 2 bins,
    shifted and added over the whole (heading, row, col) grid; mass off the grid dropped."""
    from runtime.localization.motion import INV_2SQRT3

    nt, rows, cols = b.shape
    out = np.zeros_like(b)
    for kt in range(nt):
        c, s = math.cos(thetas[kt]), math.sin(thetas[kt])
        for ip, qpi in enumerate(qp):
            for i1, g1 in enumerate(xg):
                for i2, g2 in enumerate(xg):
                    q = qpi * qg[i1] * qg[i2]
                    lat = abs(d_lin) * s_drift * (0.5 * g1 + INV_2SQRT3 * g2)
                    dist = d_lin + xp[ip]
                    fc, fr = (dist * c - lat * s) / res, (dist * s + lat * c) / res
                    ft = kt + s_drift * g1 / dtheta
                    c0, r0, t0 = math.floor(fc), math.floor(fr), math.floor(ft)
                    for dt_, wt in ((0, 1 - (ft - t0)), (1, ft - t0)):
                        for dr, wr in ((0, 1 - (fr - r0)), (1, fr - r0)):
                            for dc, wc in ((0, 1 - (fc - c0)), (1, fc - c0)):
                                w = q * wt * wr * wc
                                shift_add(out[(t0 + dt_) % nt], b[kt], r0 + dr, c0 + dc, w)
    return out


@pytest.mark.parametrize("states, cell", [("all", 0.1), ("free", None)])
def test_scatter_predict_equals_the_dense_shift_and_add(world, states, cell):
    from runtime.localization.histogram import _nodes

    site, _ = world
    flt = make_filter(
        {"base": "histogram", **COMMON, "hist_states": states, "hist_n_theta": 12,
         "hist_quadrature": 3, "hist_cell_m": cell, "use_markers": False},
        site, [],
    )  # fmt: skip
    rng = np.random.default_rng(4)
    rows, cols = flt.grid.shape
    dense = np.zeros((flt.nt, rows, cols))
    # mass everywhere on the state set, and some next to the walls where it leaves it
    dense[:, flt.cell_r, flt.cell_c] = rng.random((flt.nt, flt.cell_r.size))
    b = dense[:, flt.cell_r, flt.cell_c].T.copy()  # (cells, headings) as the filter stores it
    d_lin, s_lin, s_drift = 0.37, 0.03, 0.05
    xp, qp = _nodes(3, s_lin)
    xg, qg = _nodes(3, 1.0)
    want = dense_move(dense, flt.thetas, xp, qp, xg, qg, d_lin, s_drift, flt.cell, flt.dtheta)
    got = flt._move(b, d_lin, s_lin, s_drift)
    np.testing.assert_allclose(got, want[:, flt.cell_r, flt.cell_c].T, rtol=1e-12, atol=1e-15)
    if states == "free":  # the walls carry no states: what the dense grid put there is dropped
        assert flt.n < flt.nt * rows * cols
        assert got.sum() < want.sum() - 1e-6


def test_a_noise_free_turn_rotates_the_bins_without_spreading_the_belief(world):
    site, _ = world
    cfg = {"base": "histogram", **COMMON, "ang_var_per_rad": 0.0, "use_markers": False}
    flt = make_filter(cfg, site, [])
    flt.reset(pose=site.start)
    before, est0 = flt.p.copy(), flt.estimate()
    flt.predict(0.0, 0.37 * flt.dtheta)  # a third of a bin: a shift would split every state
    np.testing.assert_array_equal(flt.p, before)
    est1 = flt.estimate()
    assert est1.mean[2] - est0.mean[2] == pytest.approx(0.37 * flt.dtheta, abs=1e-12)
    assert est1.cov[2, 2] == pytest.approx(est0.cov[2, 2], rel=1e-9)
    # the state of a pose is found in the rotated bins
    sup = np.flatnonzero(flt.p)
    poses, _ = flt.centres(sup)
    np.testing.assert_array_equal(flt.state_index(poses), sup)


def test_uniform_start_on_coarse_cells_weighs_each_cell_by_its_free_share(world):
    site, _ = world
    flt = make_filter(
        {"base": "histogram", "start": "uniform", "hist_states": "all", "hist_cell_m": 0.2},
        site,
        [],
    )
    per_cell = flt.p.reshape(flt.shape).sum(axis=1)
    # 0.2 m cells of 4 x 4 map cells; the border wall is one map cell wide
    assert per_cell.max() == pytest.approx(per_cell[flt.cell_id[1, 1]])
    assert per_cell[flt.cell_id[0, 1]] == pytest.approx(per_cell.max() * 12 / 16)
    assert per_cell[flt.cell_id[0, 0]] == pytest.approx(per_cell.max() * 9 / 16)


@pytest.fixture(scope="module")
def ecs_site():
    from placement.site import load_site

    return load_site(ECS)


def test_the_state_cap_is_checked_before_allocating_and_names_the_field(ecs_site):
    from plumbing.errors import InputError

    with pytest.raises(InputError) as err:
        make_filter({"base": "histogram", "hist_states": "all"}, ecs_site, [])
    assert err.value.field == "hist_max_states"
    assert "170200 cells" in str(err.value) and "\n" not in str(err.value)
    with pytest.raises(InputError) as err:
        make_filter({"base": "histogram", "hist_max_states": 1_000_000}, ecs_site, [])
    assert err.value.field == "hist_max_states"  # 1.32 M free states
    with pytest.raises(InputError) as err:
        make_filter({"base": "histogram", "hist_cell_m": 0.07}, ecs_site, [])
    assert err.value.field == "hist_cell_m"
    with pytest.raises(InputError) as err:
        load_filter_config({"base": "histogram", "hist_max_states": 10**9})
    assert err.value.field == "hist_max_states"
    with pytest.raises(InputError) as err:  # a band so thin that no cell centre is in it
        make_filter({"base": "histogram", "hist_band_m": 1e-9}, ecs_site, [])
    assert err.value.field == "hist_band_m"


def test_sparse_state_sets_on_the_ecs_site(ecs_site):
    from runtime.localization.histogram import _polyline_distance

    free = make_filter({"base": "histogram", "use_markers": False}, ecs_site, [])
    assert free.n == int(ecs_site.map.free.sum()) * 36 == 1_322_568
    coarse = make_filter({"base": "histogram", "hist_cell_m": 0.1, "hist_states": "all",
                          "use_markers": False}, ecs_site, [])  # fmt: skip
    assert coarse.n == 185 * 230 * 36 and coarse.cell == pytest.approx(0.1)
    band = make_filter(
        {"base": "histogram", "hist_band_m": 0.5, "use_markers": False}, ecs_site, []
    )
    d = _polyline_distance(band.cell_x, band.cell_y, ecs_site.waypoints)
    assert d.max() <= 0.5 and band.n < 0.6 * free.n


def test_geometric_models_are_widened_by_the_cell_extent(ecs_site):
    from runtime.localization.models.bearing import BearingConfig

    d = BearingConfig()
    markers = load_inputs_cached().placement.markers
    cfg = {"base": "histogram", "observation_model": "range-bearing", "hist_cell_m": 0.1}
    got = make_filter(cfg, ecs_site, markers).models.markers.config
    assert got.marker_sigma_m == pytest.approx(math.hypot(d.marker_sigma_m, 0.1 / math.sqrt(12)))
    assert got.camera_yaw_sigma_deg == pytest.approx(
        math.hypot(d.camera_yaw_sigma_deg, 10 / 12**0.5)
    )
    off = make_filter({**cfg, "hist_cell_noise": False}, ecs_site, markers).models.markers.config
    assert off.marker_sigma_m == d.marker_sigma_m
    # a user's own value is widened too, and the sector model has no such noise
    mine = make_filter({**cfg, "observation_params": {"marker_sigma_m": 0.2}}, ecs_site, markers)
    assert mine.models.markers.config.marker_sigma_m == pytest.approx(
        math.hypot(0.2, 0.1 / 12**0.5)
    )
    from runtime.localization.histogram import _cell_noise_params

    sector = load_filter_config("histogram")
    assert _cell_noise_params(sector, 0.1, math.radians(10)) is sector


_INPUTS = []


def load_inputs_cached():
    from runtime.replay.inputs import load_inputs

    if not _INPUTS:
        _INPUTS.append(load_inputs(SAMPLE))
    return _INPUTS[0]


def errors_to_truth(run, inputs):
    from runtime.replay.inputs import truth_at

    tr = np.array([truth_at(inputs.truth, t) for t in run.t])
    return np.hypot(run.mean[:, 0] - tr[:, 0], run.mean[:, 1] - tr[:, 1])


@pytest.mark.parametrize(
    "config, pf_config, truth_bound, pf_bound",
    [
        # measured: error to truth <= 0.23 m; 20 000 particles within 0.05 m (4 seeds)
        ({"base": "histogram", "estimate": "mean"}, {"base": "binary", "estimate": "mean"},
         0.30, 0.10),
        # measured: <= 0.09 m; particles within 0.023 m
        ({"base": "histogram", "observation_model": "range-bearing", "estimate": "mean"},
         {"base": "range-bearing", "estimate": "mean"}, 0.15, 0.05),
    ],
)  # fmt: skip
def test_the_histogram_replays_the_ecs_sample(config, pf_config, truth_bound, pf_bound):
    from runtime.replay.engine import replay_filter

    inputs = load_inputs_cached()
    run = replay_filter(inputs, config)
    recorded = {"predict": 0, "markers": 0, "estimate": 0}
    for s in inputs.steps:
        kind = type(s).__name__
        if kind == "Predict":
            recorded["predict"] += 1
        elif kind == "Observe" and s.cameras:
            recorded["markers"] += 1
        elif kind == "EstimatePoint":
            recorded["estimate"] += 1
    assert {k: run.calls[k] for k in recorded} == recorded
    err = errors_to_truth(run, inputs)
    assert err.max() <= truth_bound, err
    # the particle filter with the same model converges to the same posterior (means compared:
    # the mode estimate jumps between grid cells)
    pf = replay_filter(inputs, {**pf_config, "n_particles": 20_000}, seed=1)
    gap = np.hypot(*(pf.mean[:, :2] - run.mean[:, :2]).T)
    assert gap.max() <= pf_bound, gap
    assert run.spread.max() < 0.5  # the belief stayed one tight mode: it did track


def test_robot_replay_runs_the_histogram_on_the_sample(capsys):
    import json

    from runtime.cli.replay import main

    assert main([str(SAMPLE), "--filter", "histogram", "--filter", "thesis", "--json", "-q"]) == 0
    rows = {r["filter"]: r for r in json.loads(capsys.readouterr().out)["filters"]}
    hist = rows["histogram"]
    assert hist["estimates"] == rows["thesis"]["estimates"] > 10
    assert hist["ate_rmse_m"] < 0.2  # measured 0.130
    assert len(hist["waypoints"]) == 2


@pytest.mark.parametrize("argv", [["--repeat", "0"], ["--configs", "nope"], ["--dense-cell", "9"]])
def test_histogram_bench_refuses_bad_arguments_in_one_line(capsys, argv):
    from runtime.localization.histogram_bench import main

    assert main([*argv, "-q"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and argv[0] in err, err
