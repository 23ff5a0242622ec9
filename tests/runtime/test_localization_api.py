"""Localization API: configs, outputs, bad input, zero weights (runtime.localization)."""

import logging
import math

import numpy as np
import pytest

from placement.occupancy import OccupancyMap
from placement.placement_file import Marker
from placement.site import Site
from plumbing.errors import InputError
from runtime.localization import (
    NAMED_CONFIGS,
    CameraFov,
    Estimate,
    load_filter_config,
    make_filter,
)


def corridor_site(length=6.0, width=1.2, res=0.05):
    rows, cols = int(round(width / res)) + 2, int(round(length / res)) + 2
    free = np.zeros((rows, cols), bool)
    free[1:-1, 1:-1] = True
    occ = OccupancyMap.from_free_mask(free, res)
    y0 = res + width / 2
    return Site("corridor", occ, np.array([[1.0, y0]]), (1.0, y0, 0.0))


MARKERS = [Marker(11, 3.0, 0.06, math.pi / 2), Marker(12, 5.0, 1.19, -math.pi / 2)]


@pytest.mark.parametrize("name", sorted(NAMED_CONFIGS))
def test_every_named_config_runs_a_step(name):
    site = corridor_site()
    flt = make_filter(
        {"base": name, "n_particles": 300, "kld_n_min": 50, "hist_n_theta": 12}, site, MARKERS,
        truth=lambda: (site.start[0] + 0.5, site.start[1], 0.1),  # the oracle's "true pose"
    )  # fmt: skip
    flt.reset(pose=site.start)
    flt.predict(0.5, 0.1)
    info = flt.update_markers([11], fov=CameraFov.ring(5, 28.5))
    flt.update_bump(False, True)
    est = flt.estimate()
    assert isinstance(est, Estimate)
    assert est.mean.shape == (3,) and est.cov.shape == (3, 3)
    assert np.all(np.isfinite(est.mean)) and np.all(np.isfinite(est.cov))
    assert est.particles.shape == (est.n, 3) and est.weights.shape == (est.n,)
    assert est.weights.sum() == pytest.approx(1.0)
    assert est.spread == pytest.approx(math.sqrt(est.cov[0, 0] + est.cov[1, 1]))
    assert info.n_detected == 1
    assert abs(est.mean[0] - 1.5) < 0.3  # moved half a metre along +x


def test_config_dict_with_base_overrides_and_yaml(tmp_path):
    cfg = load_filter_config({"base": "thesis", "resampler": "stratified", "n_particles": 77})
    assert cfg.resampler == "stratified" and cfg.n_particles == 77
    assert cfg.visibility == "uniform"
    p = tmp_path / "f.yaml"
    p.write_text("base: binary\nresample_when: ess\ness_threshold: 0.3\n")
    cfg = load_filter_config(p)
    assert (cfg.visibility, cfg.resample_when, cfg.ess_threshold) == ("binary", "ess", 0.3)


@pytest.mark.parametrize(
    "bad, field",
    [
        ({"resampler": "bogus"}, "resampler"),
        ({"n_particles": 0}, "n_particles"),
        ({"p_z1_v1": 1.5}, "p_z1_v1"),
        ({"visibilty": "binary"}, "visibilty"),
        ({"base": "nope"}, "base"),
    ],
)
def test_bad_config_names_the_field(bad, field):
    with pytest.raises(InputError) as err:
        load_filter_config(bad)
    assert err.value.field == field
    assert field in str(err.value)


def test_unknown_config_name_is_an_input_error():
    with pytest.raises(InputError, match="not a named filter config"):
        load_filter_config("no-such-config")


def test_bad_odometry_is_rejected_and_leaves_the_filter_unchanged():
    flt = make_filter({"base": "thesis", "n_particles": 200}, corridor_site(), MARKERS)
    before = flt.estimate().particles
    for args in [(math.nan, 0.0), (0.0, math.inf), (0.1, 0.0, "gyro", 0.0)]:
        with pytest.raises(InputError):
            flt.predict(*args)
    with pytest.raises(ValueError, match="angle_source"):
        flt.predict(0.1, 0.0, angle_source="compass")
    np.testing.assert_array_equal(flt.estimate().particles, before)


def test_unknown_marker_ids_are_ignored_reported_and_logged(caplog):
    flt = make_filter({"base": "binary", "n_particles": 200}, corridor_site(), MARKERS)
    with caplog.at_level(logging.WARNING, logger="runtime.localization"):
        info = flt.update_markers([11, 999, 998])
    assert info.unknown_ids == [998, 999] and info.n_detected == 1
    assert "999" in caplog.text
    with pytest.raises(InputError):
        flt.update_markers(["11"])


def test_empty_marker_list_is_allowed_and_uninformative():
    flt = make_filter({"base": "binary", "n_particles": 200}, corridor_site(), [])
    before = flt.estimate().particles
    info = flt.update_markers([5])
    assert info.unknown_ids == [5] and not info.resampled
    np.testing.assert_array_equal(flt.estimate().particles, before)


def test_duplicate_marker_ids_are_rejected():
    with pytest.raises(InputError, match="duplicate"):
        make_filter("binary", corridor_site(), [MARKERS[0], MARKERS[0]])


@pytest.mark.parametrize("mode", ["keep", "reinit"])
def test_all_weights_zero_recovers_as_configured(mode, caplog):
    # a = p(z=1|v=1) = 1 and b = p(z=1|v=0) = 0: detecting a marker nobody can see is impossible
    cfg = {"base": "binary", "n_particles": 500, "p_z1_v0": 0.0, "on_zero_weights": mode}
    site = corridor_site()
    flt = make_filter(cfg, site, MARKERS)
    flt.reset(pose=(1.0, 0.65, math.pi), cov=np.diag([1e-4, 1e-4, 1e-4]))  # far from both
    before = flt.estimate()
    with caplog.at_level(logging.WARNING, logger="runtime.localization"):
        info = flt.update_markers([11, 12])
    est = flt.estimate()
    assert info.zero_weights == mode and "zero" in caplog.text
    assert np.all(np.isfinite(est.mean)) and est.weights.sum() == pytest.approx(1.0)
    if mode == "keep":
        np.testing.assert_array_equal(est.particles, before.particles)
    else:  # uniform over the free space of the corridor
        assert est.particles[:, 0].std() > 1.0


def test_circular_mean_across_the_branch_cut():
    flt = make_filter({"base": "dead-reckoning", "n_particles": 4000}, corridor_site(), [])
    flt.reset(pose=(2.0, 0.6, math.pi - 0.01), cov=np.diag([1e-4, 1e-4, 0.05**2]))
    est = flt.estimate()
    assert abs(abs(est.mean[2]) - (math.pi - 0.01)) < 0.01  # not ≈ 0, as a naive mean would be
    assert est.cov[2, 2] == pytest.approx(0.05**2, rel=0.1)


def test_dead_reckoning_ignores_markers_and_bumps():
    flt = make_filter({"base": "dead-reckoning", "n_particles": 300}, corridor_site(), MARKERS)
    before = flt.estimate().particles
    flt.update_markers([11])
    flt.update_bump(True, True)
    np.testing.assert_array_equal(flt.estimate().particles, before)


def test_bump_pulls_particles_toward_the_wall_on_that_side():
    site = corridor_site(width=1.2)
    flt = make_filter({"base": "binary", "n_particles": 5000}, site, [])
    # heading +x; the left (+y) wall at y = 1.25; spread across the corridor's width
    flt.reset(pose=(3.0, 0.65, 0.0), cov=np.diag([0.01, 0.25**2, 1e-4]))
    flt.update_bump(left=True, right=False)
    y_left = flt.estimate().mean[1]
    flt.reset(pose=(3.0, 0.65, 0.0), cov=np.diag([0.01, 0.25**2, 1e-4]))
    flt.update_bump(left=False, right=True)
    y_right = flt.estimate().mean[1]
    # the left bumper point is at y + 0.17 sin 35° ≈ y + 0.10: touching means y ≈ 1.15; the
    # Gaussian prior (0.65 ± 0.25) holds the posterior mean back to ≈ 0.92 (and ≈ 0.38 right)
    assert 0.85 < y_left < 1.15 and 0.15 < y_right < 0.45
    assert flt.estimate().ess < 0.5 * flt.n  # a bump is informative


def test_kld_adapts_the_particle_count_to_the_spread():
    site = corridor_site(length=10.0, width=4.0)
    cfg = {"base": "kld", "n_particles": 5000, "kld_n_max": 20000}
    tight = make_filter(cfg, site, [])
    tight.reset(pose=(5.0, 2.0, 0.0), cov=np.diag([0.01**2, 0.01**2, 0.01**2]))
    wide = make_filter(cfg, site, [])
    wide.reset(pose=(5.0, 2.0, 0.0), cov=np.diag([1.0, 1.0, 1.0]))
    for f in (tight, wide):
        f.update_bump(True, False)  # any update triggers the (KLD) resampling
    assert tight.estimate().n == tight.cfg.kld_n_min
    assert wide.estimate().n > 10 * tight.cfg.kld_n_min


def test_resample_only_when_ess_falls_below_the_threshold():
    site = corridor_site()
    cfg = {"base": "binary", "n_particles": 2000, "resample_when": "ess", "ess_threshold": 0.9}
    flt = make_filter(cfg, site, MARKERS)
    flt.reset(pose=(2.0, 0.6, 0.0), cov=np.diag([0.3**2, 0.2**2, 0.1**2]))
    weak = flt.update_bump(False, False)  # no bump: no information, nothing to do
    assert not weak.resampled
    # a detection of marker 11 (x = 3, facing +y) from x ≈ 2 is possible for few particles
    info = flt.update_markers([11])
    assert info.ess < 0.9 * 2000 and info.resampled
    assert np.allclose(flt.estimate().weights, 1 / 2000)
    # thesis-style uniform visibility barely changes the weights: ESS stays high, no resample
    flt2 = make_filter({**cfg, "visibility": "uniform"}, site, MARKERS)
    flt2.reset(pose=(2.0, 0.6, 0.0), cov=np.diag([0.3**2, 0.2**2, 0.1**2]))
    info2 = flt2.update_markers([11])
    assert info2.ess > 0.9 * 2000 and not info2.resampled
    assert info2.ess > info.ess
    assert not np.allclose(flt2.estimate().weights, 1 / 2000)


def test_uniform_start_covers_free_space_only():
    site = corridor_site(length=6.0, width=1.2)
    flt = make_filter({"base": "binary", "start": "uniform", "n_particles": 20_000}, site, [])
    p = flt.estimate().particles
    assert np.all(site.map.is_free_xy(p[:, 0], p[:, 1]))
    assert p[:, 0].min() < 0.2 and p[:, 0].max() > 5.8
    assert np.histogram(p[:, 2], bins=8, range=(-math.pi, math.pi))[0].min() > 2000


def test_benchmark_command_runs_and_prints_json(capsys):
    """A smoke test of the benchmark's plumbing (its figures are not asserted: not a timed test)."""
    import json

    from runtime.localization import bench

    assert bench.main(["--json", "--reps", "3", "--n", "200", "--markers", "5"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert {r["scenario"] for r in out["rows"]} == {"dense", "spread"}
    row = out["rows"][0]
    assert row["n"] == 200 and row["markers"] == 5
    assert row["ours_cpu_ms_median"] > 0 and row["numpy_cpu_ms_median"] > 0


@pytest.mark.parametrize("max_range", [None, 3.0, 8.0])
def test_filter_weights_equal_the_numpy_reference_for_any_camera_range(max_range):
    from runtime.localization.observation import marker_likelihood_numpy
    from runtime.localization.particle_filter import fov_arrays

    site = corridor_site(length=10.0, width=3.0)
    markers = [Marker(1, 3.0, 0.06, 1.4), Marker(2, 6.0, 3.04, -1.6), Marker(3, 9.94, 1.5, 3.1)]
    cfg = {"base": "binary", "n_particles": 3000, "resample_when": "ess", "ess_threshold": 1e-9}
    flt = make_filter(cfg, site, markers, seed=4)
    flt.reset(pose=(5.0, 1.5, 0.3), cov=np.diag([2.0, 0.5, 2.0]))
    fov = CameraFov((0.0, 2.0, -2.0), math.radians(30), max_range)
    poses = flt.estimate().particles
    info = flt.update_markers([2], fov=fov)
    assert not info.resampled
    yaw, half, rng_ = fov_arrays(fov, site.marker_model.R)
    z = np.array([0, 1, 0], np.int8)
    sector = flt.models.markers
    ref = marker_likelihood_numpy(poses, sector.rasters, z, "fov", yaw, half, rng_, sector.table)
    np.testing.assert_allclose(flt.estimate().weights, ref / ref.sum(), rtol=1e-9)


def test_camera_fov_given_as_lists_works_too():
    flt = make_filter({"base": "binary", "n_particles": 300}, corridor_site(), MARKERS)
    a = flt.update_markers([11], fov=CameraFov([0.0, 1.2], [0.5, 0.5], 4.0))
    b = flt.update_markers([11], fov=CameraFov((0.0, 1.2), (0.5, 0.5), 4.0))
    assert a.n_detected == b.n_detected == 1
    with pytest.raises(ValueError, match="half_fovs"):
        flt.update_markers([11], fov=CameraFov((0.0,), 0.0))
