"""The tag-geometry observation models: sightings → bearing and range, their likelihoods, the
fitted noise, the refusal of bad corners, robustness to a wrong ID, and the plug-in registry."""

from __future__ import annotations

import json
import logging
import math
import sys

import cv2
import numpy as np
import pytest

from placement.placement_file import load_placement
from plumbing.errors import InputError
from runtime.camera_models import thesis_rig
from runtime.localization import make_filter
from runtime.localization.estimate import dominant_mode, make_estimate
from runtime.localization.marker_geometry import tag_centres
from runtime.localization.models import registry
from runtime.localization.models.bearing import FIT_FILE, BearingConfig
from runtime.localization.models.range_bearing import RangeBearingConfig
from runtime.localization.sighting import (
    Observation,
    Sighting,
    camera_views,
    measure_sighting,
    project_tag_corners,
)

TAG, HEIGHT = 0.155, 0.30


@pytest.fixture(scope="module")
def ecs():
    pl = load_placement("cd.yaml")
    return pl.site, pl.markers


@pytest.fixture(scope="module")
def views():
    return camera_views(thesis_rig())


def _truth(view, pose, centre):
    yaw = pose[2] + view.yaw
    lx = pose[0] + view.offset * math.cos(yaw)
    ly = pose[1] + view.offset * math.sin(yaw)
    b = math.atan2(centre[1] - ly, centre[0] - lx) - yaw
    return math.atan2(math.sin(b), math.cos(b)), math.hypot(centre[0] - lx, centre[1] - ly)


def test_measure_inverts_the_projection(views):
    rng = np.random.default_rng(1)
    n = 0
    for _ in range(200):
        v = views[int(rng.integers(5))]
        pose = (0.0, 0.0, float(rng.uniform(-math.pi, math.pi)))
        d = rng.uniform(0.8, 5.0)
        b = rng.uniform(-0.8, 0.8) * v.half_hfov
        yaw = pose[2] + v.yaw
        lx, ly = v.offset * math.cos(yaw), v.offset * math.sin(yaw)
        centre = (lx + d * math.cos(yaw + b), ly + d * math.sin(yaw + b))
        normal = yaw + b + math.pi + rng.uniform(-1.0, 1.0)  # facing the lens, turned ±57°
        q = project_tag_corners(v, pose, centre, normal, TAG, HEIGHT)
        m, why = measure_sighting(Sighting(7, v.index, tuple(q.ravel())), v, TAG)
        if m is None:
            continue  # partly outside the image
        n += 1
        bt, rt = _truth(v, pose, centre)
        assert m.bearing == pytest.approx(bt, abs=1e-9)
        assert m.range_m == pytest.approx(rt, rel=1e-9)
    assert n > 100


def test_measure_undistorts_with_the_cameras_distortion(views):
    import dataclasses

    v = dataclasses.replace(views[0], dist=(-0.25, 0.08, 0.0, 0.0, 0.0))
    K = np.asarray(v.K).reshape(3, 3)
    # a tag 2 m ahead, 0.4 m to the left, facing the camera
    pts = np.array([[-0.0775, 0.0775], [0.0775, 0.0775], [0.0775, -0.0775], [-0.0775, -0.0775]])
    centre_cam = np.array([-0.4, HEIGHT - v.mount_height, 2.0])  # camera frame: x right, y down
    obj = np.array([[centre_cam[0] + u, -(HEIGHT - v.mount_height) - w, centre_cam[2]]
                    for u, w in pts])  # fmt: skip
    img, _ = cv2.projectPoints(obj, np.zeros(3), np.zeros(3), K, np.asarray(v.dist))
    m, _ = measure_sighting(Sighting(3, 0, tuple(img.reshape(-1))), v, TAG)
    assert m.bearing == pytest.approx(math.atan2(0.4, 2.0), abs=1e-4)
    assert m.range_m == pytest.approx(math.hypot(0.4, 2.0), rel=1e-3)


@pytest.mark.parametrize(
    "corners, reason",
    [
        ((np.nan,) * 8, "non-finite"),
        ((10, 10, 60, 10, 60, 60, 10, 60000), "outside the image"),
        ((10, 10, 60, 60, 60, 10, 10, 60), "convex"),  # bow-tie
        ((10, 10, 12, 10, 12, 12, 10, 12), "degenerate"),
    ],
)
def test_bad_corners_are_refused_counted_and_logged(ecs, views, corners, reason, caplog):
    site, markers = ecs
    m, why = measure_sighting(Sighting(markers[0].id, 0, tuple(map(float, corners))), views[0], TAG)
    assert m is None and reason in why
    flt = make_filter("range-bearing", site, markers, seed=0)
    before = flt.estimate().particles
    obs = Observation((Sighting(markers[0].id, 0, tuple(map(float, corners))),), (0,), views)
    with caplog.at_level(logging.INFO, logger="runtime.localization"):
        info = flt.update(obs)
    assert info.refused == 1 and not info.resampled
    np.testing.assert_array_equal(flt.estimate().particles, before)  # no evidence, no change
    assert any("refused" in r.message for r in caplog.records)


def _sightings_from(pose, site, markers, views, ids=None):
    centres = tag_centres(site.map, markers, tag_size=site.marker_model.tag_size)
    out = []
    for k, mk in enumerate(markers):
        if ids is not None and mk.id not in ids:
            continue
        for v in views:
            q = project_tag_corners(v, pose, centres[k], mk.theta, TAG, HEIGHT)
            if q is None:
                continue
            s = Sighting(mk.id, v.index, tuple(q.ravel()))
            m, _ = measure_sighting(s, v, TAG)
            if m is not None and m.range_m < 4.0 and abs(m.bearing) < v.half_hfov:
                b = math.atan2(centres[k][1] - pose[1], centres[k][0] - pose[0])
                if math.cos(b - mk.theta) < -0.3:  # the tag faces the robot
                    out.append(s)
    return out


def test_likelihood_peaks_at_the_true_pose(ecs, views):
    site, markers = ecs
    pose = (8.0, 2.6, 0.3)
    ss = _sightings_from(pose, site, markers, views)
    assert len(ss) >= 2
    flt = make_filter("range-bearing", site, markers, seed=0)
    model = flt.models.markers
    g = np.linspace(-0.3, 0.3, 31)
    X, Y, T = np.meshgrid(g, g, np.linspace(-0.1, 0.1, 11), indexing="ij")
    parts = np.column_stack([pose[0] + X.ravel(), pose[1] + Y.ravel(), pose[2] + T.ravel()])
    w = model.likelihood(parts, Observation(tuple(ss), tuple(range(5)), views))
    best = parts[int(np.argmax(w))]
    assert math.hypot(best[0] - pose[0], best[1] - pose[1]) < 0.03
    assert abs(best[2] - pose[2]) < 0.03


def test_one_wrong_id_does_not_collapse_the_cloud(ecs, views):
    site, markers = ecs
    pose = (8.0, 2.6, 0.3)
    good = _sightings_from(pose, site, markers, views)
    far = max(markers, key=lambda m: math.hypot(m.x - pose[0], m.y - pose[1]))
    # a sighting with the corners of a real read but the ID of a marker 30 m away
    wrong = Sighting(far.id, good[0].camera, good[0].corners)
    for cfg in ("range-bearing", "bearing"):
        flt = make_filter(cfg, site, markers, seed=3)
        flt.reset(pose, np.diag([0.2**2, 0.2**2, 0.05**2]))
        flt.update(Observation((*good, wrong), tuple(range(5)), views))
        e = flt.estimate()
        assert math.hypot(e.mean[0] - pose[0], e.mean[1] - pose[1]) < 0.08, cfg
        assert not e.lost


def test_default_noise_is_the_committed_fit():
    fit = json.loads(FIT_FILE.read_text())["pooled"]
    b, r = BearingConfig(), RangeBearingConfig()
    assert b.bearing_sigma_deg == pytest.approx(fit["bearing_sigma_deg"])
    assert r.range_rel_bias == pytest.approx(fit["range_rel_bias"])
    assert r.range_rel_sigma_per_m == pytest.approx(fit["range_rel_sigma_per_m"])
    assert fit["reads"] >= 500 and "sighting_noise" in json.loads(FIT_FILE.read_text())["command"]


def test_fast_sensor_sightings_match_the_fitted_noise(ecs):
    """The fast engine's synthetic corners give bearing and range errors of the fitted size."""
    from runtime.robot_config import default_robot_config
    from runtime.simscore.sensor import FastSensor

    site, markers = ecs
    rig = default_robot_config().rig()
    fs, vs = FastSensor(site, markers, rig), camera_views(rig)
    centres = tag_centres(site.map, markers, tag_size=site.marker_model.tag_size)
    idx = {m.id: k for k, m in enumerate(markers)}
    rng = np.random.default_rng(0)
    eb, er = [], []
    for wp in site.waypoints:
        for th in np.linspace(-3.0, 3.0, 12):
            pose = (wp[0], wp[1], th)
            for s in fs.read_sightings(rng, pose)[1]:
                m, _ = measure_sighting(s, vs[s.camera], TAG)
                bt, rt = _truth(vs[s.camera], pose, centres[idx[s.tag_id]])
                eb.append(math.degrees(m.bearing - bt))
                er.append((m.range_m - rt) / rt)
    fit = json.loads(FIT_FILE.read_text())["pooled"]
    assert len(eb) > 50
    mad = 1.4826 * np.median(np.abs(np.asarray(eb) - np.median(eb)))
    assert 0.5 * fit["bearing_sigma_deg"] < mad < 2.0 * fit["bearing_sigma_deg"]
    assert abs(np.median(er) - fit["range_rel_bias"]) < 0.003


def test_dominant_mode_and_lost():
    rng = np.random.default_rng(0)
    a = rng.normal([0, 0, 0], 0.05, (700, 3))
    b = rng.normal([3, 0, 0], 0.05, (300, 3))
    parts = np.vstack([a, b])
    w = np.full(1000, 1e-3)
    mean, _cov, mw = dominant_mode(parts, w)
    assert abs(mean[0]) < 0.02 and mw == pytest.approx(0.7, abs=0.01)
    e = make_estimate(parts, w, 1000, {}, use_mode=True)
    assert abs(e.mean[0]) < 0.02 and e.cloud_mean[0] == pytest.approx(0.9, abs=0.05)
    assert not e.lost  # 70 % in one mode
    split = make_estimate(np.vstack([a[:500], b[:300], b[:200]]), w, 1000, {}, use_mode=True)
    assert split.lost and "split" in split.lost_reason
    wide = make_estimate(rng.normal(0, 2.0, (1000, 3)), w, 1000, {}, use_mode=False)
    assert wide.lost


def test_a_throwaway_observation_model_plugs_in_through_entry_points(tmp_path, ecs, monkeypatch):
    """One file, one registration line: the real entry-point mechanism finds the model."""
    site, markers = ecs
    (tmp_path / "throwaway_model.py").write_text(
        "import numpy as np\n"
        "from runtime.localization.models.base import ModelConfig, ObservationModel\n"
        "class Cfg(ModelConfig):\n    gain: float = 2.0\n"
        "class Const(ObservationModel):\n    name = 'const'\n    Config = Cfg\n"
        "    def likelihood(self, particles, observation, cs=None):\n"
        "        return np.full(len(particles), self.config.gain)\n"
    )
    dist = tmp_path / "throwaway-0.1.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: throwaway\nVersion: 0.1\n")
    (dist / "entry_points.txt").write_text(
        "[rctag_robot.observation_models]\nconst = throwaway_model:Const\n"
        "broken = throwaway_missing_module:Nope\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    registry.clear_cache()
    try:
        assert "const" in registry.available()
        flt = make_filter(
            {"base": "thesis", "observation_model": "const", "observation_params": {"gain": 3}},
            site, markers, seed=0,
        )  # fmt: skip
        info = flt.update(Observation((), (0,), camera_views(thesis_rig())))
        assert info.ess == pytest.approx(flt.n)  # a constant likelihood leaves the weights even
        with pytest.raises(InputError, match="failed to load"):
            make_filter({"observation_model": "broken"}, site, markers)
        with pytest.raises(InputError, match="observation_params.gain"):
            make_filter(
                {"observation_model": "const", "observation_params": {"gain": "x"}}, site, markers
            )
        with pytest.raises(InputError, match="unknown model"):
            make_filter({"observation_model": "nope"}, site, markers)
    finally:
        sys.modules.pop("throwaway_model", None)
        registry.clear_cache()


def test_geometric_filter_completes_a_closed_loop_route(capsys):
    """The range-bearing filter drives the whole ECS route in the fast engine, where dead
    reckoning on the same world does not get far (a fixed seed not used by the benchmark)."""
    from runtime.localization.accuracy import main

    out = main([
        "--engine", "fast", "--seeds", "240-241", "--placements", "cd.yaml", "--closed-loop",
        "range-bearing", "dead-reckoning", "--json", "-q",
    ])  # fmt: skip
    assert out == 0
    res = json.loads(capsys.readouterr().out)["placements"]["cd"]["closed_loop"]
    rb, dr = res["range-bearing"], res["dead-reckoning"]
    assert rb["completed"] == 2 and rb["reached_mean"] == 14
    assert rb["true_distance_at_waypoints_m"] < 0.1 < dr["true_distance_at_waypoints_m"]
    assert dr["completed"] < 2


def test_oracle_needs_the_truth(ecs):
    site, markers = ecs
    with pytest.raises(InputError, match="simulation only"):
        make_filter("oracle", site, markers)
    f = make_filter("oracle", site, markers, truth=lambda: (1.0, 2.0, 0.5))
    assert tuple(f.estimate().mean) == (1.0, 2.0, 0.5)


def test_marker_sheets_sit_on_the_wall_face(ecs):
    site, markers = ecs
    c = tag_centres(site.map, markers, tag_size=site.marker_model.tag_size)
    half = site.marker_model.tag_size / 2.0
    across = [u * site.marker_model.tag_size for u in (-0.5, -0.25, 0.0, 0.25, 0.5)]
    ahead_of_pose = 0
    for (x, y), m in zip(c, markers):
        nx, ny = math.cos(m.theta), math.sin(m.theta)
        along = (x - m.x) * nx + (y - m.y) * ny
        assert math.hypot(x - m.x, y - m.y) <= 0.31
        # no part of the sheet is inside a wall
        assert all(site.map.is_free_xy(x - u * ny, y + u * nx) for u in across), m
        # a step further behind some point of its width is not free: it lies on the
        # front-most face behind it
        behind = [
            site.map.is_free_xy(x - u * ny - 0.01 * nx, y + u * nx - 0.01 * ny) for u in across
        ]
        assert not all(behind) or along == 0.0, m
        if along > 1e-9:  # in front of the pose only where the sheet at the pose was in a wall
            at_pose = [site.map.is_free_xy(m.x - u * ny, m.y + u * nx) for u in across]
            assert not all(at_pose) and along <= half, m
            ahead_of_pose += 1
    assert ahead_of_pose >= 1  # ECS's corner sheets (the bundled placement has some)


def test_a_run_records_the_models_parameters_not_just_their_name():
    """A recording attaches the resolved parameters, so a replay still reproduces the live run
    after the fitted defaults are refitted."""
    from runtime.localization import load_filter_config
    from runtime.localization.model_set import with_resolved_params

    cfg = with_resolved_params(load_filter_config("range-bearing"))
    p = cfg.observation_params
    assert p["bearing_sigma_deg"] == RangeBearingConfig().bearing_sigma_deg
    assert {"range_rel_bias", "marker_sigma_m", "outlier"} <= set(p)
    again = with_resolved_params(load_filter_config(cfg.model_dump(mode="json")))
    assert again.observation_params == p
    with pytest.raises(InputError, match="observation_params.outlier"):
        with_resolved_params(
            load_filter_config({"base": "range-bearing", "observation_params": {"outlier": 2}})
        )


def test_dominant_mode_of_a_cloud_without_weight_does_not_divide_by_zero():
    # the compiled start-bin search divided by the heaviest bin's weight: 0 here
    from runtime.localization.estimate import dominant_mode

    rng = np.random.default_rng(0)
    poses = np.column_stack([rng.normal(3.0, 0.1, 200), rng.normal(-1.0, 0.1, 200), np.zeros(200)])
    mean, cov, weight = dominant_mode(poses, np.zeros(200))
    assert np.all(np.isfinite(mean)) and np.all(np.isfinite(cov))
