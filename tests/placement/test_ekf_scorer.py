"""The EKF scorer (placement/scorers/ekf.py): hand-computable cases, monotonicity, incremental =
full recompute, registration, and its noise figures against the runtime's."""

from __future__ import annotations

import math

import numpy as np
import pytest

from placement.filter_noise import DEFAULT_NOISE, FilterNoise
from placement.route_stops import route_stops
from placement.scorers.ekf import STATISTICS, EkfEvaluator, EkfScorer, sighting_information
from placement.scoring import get_scorer

N = DEFAULT_NOISE


def test_one_sighting_information_by_hand():
    # marker 2 m straight ahead: range Jacobian (-1, 0, 0), bearing Jacobian (0, -1/2, -1)
    vr = (2.0 * math.hypot(0.0004, 0.00042 * 2.0)) ** 2 + 0.03**2
    vb = math.radians(0.0056) ** 2 + math.radians(0.5) ** 2 + (0.03 / 2.0) ** 2
    info = sighting_information(np.array([2.0]), np.array([0.0]))[0]
    want = [1 / vr, 0.0, 0.0, 0.25 / vb, 0.5 / vb, 1.0 / vb]  # xx, xy, xθ, yy, yθ, θθ
    np.testing.assert_allclose(info, want, rtol=1e-12, atol=1e-12)


def _unpack(v):
    return np.array([[v[0], v[1], v[2]], [v[1], v[3], v[4]], [v[2], v[4], v[5]]])


def test_no_markers_is_dead_reckoning_growth(corridor_problem, wall):
    prob = corridor_problem(wall)
    ev = EkfEvaluator(prob)
    sig = ev.sigma_profile([])
    # by hand, first stop: 1 m along +x from diag(0.01, 0.01, 0.0025), no turn (start heading
    # toward waypoint 1): Pxx = 0.01 + q_l, Pyy = 0.01 + 1² · 0.0025 + q_d / 3
    pxx = 0.01 + N.lin_var_per_m
    pyy = 0.01 + 0.0025 + N.drift_var_per_m / 3
    assert sig[0, 0] == pytest.approx(math.sqrt(pxx + pyy), rel=1e-12)
    # nothing seen: posterior = prior, and the σ grows at every stop
    np.testing.assert_array_equal(sig[:, 0], sig[:, 1])
    assert np.all(np.diff(sig[:, 0]) > 0)
    # an independent dense-matrix propagation along the same 8 one-metre segments
    p = np.diag([0.01, 0.01, 0.0025])
    obs = N.ang_var_per_rad * 2 * math.radians(36.0)
    want = []
    for _ in range(8):
        f = np.array([[1, 0, 0], [0, 1, 1.0], [0, 0, 1]])  # heading 0, d = 1: ∂y/∂θ = d
        q = np.array(
            [
                [N.lin_var_per_m, 0, 0],
                [0, N.drift_var_per_m / 3, N.drift_var_per_m / 2],
                [0, N.drift_var_per_m / 2, N.drift_var_per_m],
            ]
        )
        p = f @ p @ f.T + q
        want.append(math.sqrt(p[0, 0] + p[1, 1]))
        p[2, 2] += obs
    np.testing.assert_allclose(sig[:, 0], want, rtol=1e-12)


def test_one_marker_in_view_updates_as_the_information_form_says(corridor_problem):
    # one marker on the lower wall right below the stop at x = 3.05: the stops 1 m either side
    # are 45° off its facing, outside the ±30° sector
    marker = np.array([[3.05, 0.25, math.pi / 2]])
    prob = corridor_problem(marker)
    ev = EkfEvaluator(prob)
    t = ev.t
    assert t.stop_of.tolist() == [1]
    s = 1
    # replay the prior at that stop with no markers, then update by hand
    none = EkfEvaluator(prob)
    none.full([])
    sig = ev.sigma_profile([0])
    assert sig[s, 0] == pytest.approx(none.sigmas[s, 0], rel=1e-12)  # same prior up to s
    # the prior covariance at stop s, from a dense propagation
    p = np.diag([0.01, 0.01, 0.0025])
    obs = N.ang_var_per_rad * 2 * math.radians(36.0)
    q = np.array(
        [
            [N.lin_var_per_m, 0, 0],
            [0, N.drift_var_per_m / 3, N.drift_var_per_m / 2],
            [0, N.drift_var_per_m / 2, N.drift_var_per_m],
        ]
    )
    f = np.array([[1, 0, 0], [0, 1, 1.0], [0, 0, 1]])
    for k in range(s + 1):
        p = f @ p @ f.T + q
        if k < s:
            p[2, 2] += obs
    d = marker[0, :2] - t.stops.xy[s]
    info = _unpack(sighting_information(d[:1], d[1:])[0])
    post = np.linalg.inv(np.linalg.inv(p) + info)
    assert sig[s, 1] == pytest.approx(math.sqrt(post[0, 0] + post[1, 1]), rel=1e-9)
    assert sig[s, 1] < sig[s, 0] / 2  # one range-bearing sighting: a few centimetres


def test_more_markers_never_increase_sigma(corridor_problem, wall):
    prob = corridor_problem(wall)
    ev = EkfEvaluator(prob)
    rng = np.random.default_rng(3)
    for _ in range(20):
        sel = list(rng.choice(len(wall), rng.integers(0, len(wall)), replace=False))
        rest = [j for j in range(len(wall)) if j not in sel]
        a = ev.sigma_profile(sel)
        b = ev.sigma_profile(sel + [int(rng.choice(rest))])
        assert np.all(b <= a + 1e-12)
        for stat in STATISTICS:
            sc = EkfScorer(stat)
            assert sc.score(prob, sel + [int(rest[0])]) <= sc.score(prob, sel) + 1e-12


@pytest.mark.parametrize("stat", STATISTICS)
def test_incremental_equals_full_recompute(stat, corridor_problem, wall):
    prob = corridor_problem(wall)
    ev = EkfEvaluator(prob, stat)
    rng = np.random.default_rng(11)
    n, k = len(wall), 4
    cur = [int(i) for i in rng.choice(n, k, replace=False)]
    # base + candidate (GH, CD)
    base = ev.make_base(cur[1:])
    js = [j for j in range(n) if j not in cur[1:]]
    many = ev.add_many(base, js)
    for j, v in zip(js, many):
        assert v == pytest.approx(ev.full(cur[1:] + [j]), rel=1e-12, abs=1e-15)
        assert ev.add_to(base, j) == v
    np.testing.assert_array_equal(base.info, ev.information(cur[1:]))  # base left intact
    # swaps (HC, SA), accepted and rejected, against recomputing each trial
    assert ev.swap_begin(cur) == pytest.approx(ev.full(cur), rel=1e-12)
    for _ in range(30):
        slot = int(rng.integers(k))
        j = int(rng.choice([c for c in range(n) if c not in cur]))
        trial = list(cur)
        trial[slot] = j
        got = ev.swap_try(slot, j)
        assert got == pytest.approx(ev.full(trial), rel=1e-12, abs=1e-15)
        accept = bool(rng.integers(2))
        ev.swap_commit(accept)
        if accept:
            cur = trial
        np.testing.assert_allclose(ev._cur_info, ev.information(cur), rtol=1e-12, atol=1e-9)


def test_statistics_order_the_obvious_cases(corridor_problem, wall):
    prob = corridor_problem(wall)
    fail = EkfScorer("fail")
    assert 0.0 <= fail.score(prob, list(range(len(wall)))) < fail.score(prob, []) <= 1.0
    mean = EkfScorer()
    assert mean.score(prob, list(range(len(wall)))) < 0.1 < mean.score(prob, [])


def test_route_stops_follow_the_procedure():
    stops = route_stops(np.array([[0.0, 0.0], [2.5, 0.0], [2.5, 2.0]]), start_theta=0.0)
    # 1 m, 1 m, 0.5 m to waypoint 1, then a quarter turn and 1 m, 1 m to waypoint 2
    np.testing.assert_allclose(stops.dist, [1, 1, 0.5, 1, 1])
    np.testing.assert_allclose(stops.turn, [0, 0, 0, math.pi / 2, 0])
    assert stops.waypoint.tolist() == [-1, -1, 1, -1, 2]
    assert stops.next_heading[2] == pytest.approx(math.pi / 2)  # leaves the corner northward


def test_registered_and_on_the_cli(capsys):
    from placement.cli import main

    for name in ("ekf", "ekf-max", "ekf-waypoints", "ekf-fail"):
        assert get_scorer(name).name == name
    assert main(["score", "cd.yaml", "--scorer", "ekf", "--json"]) == 0
    assert '"ekf"' in capsys.readouterr().out


def test_noise_figures_agree_with_the_runtime():
    # placement copies these numbers (it never imports runtime); here they are compared
    from runtime.localization.config import FilterConfig
    from runtime.localization.models.bearing import BearingConfig, fitted_noise
    from runtime.localization.models.range_bearing import RangeBearingConfig
    from runtime.navigation.procedure import NavParams

    fit = fitted_noise()
    b, rb, fc, nav = BearingConfig(), RangeBearingConfig(), FilterConfig(), NavParams()
    n = FilterNoise()
    assert n.bearing_sigma_deg == fit["bearing_sigma_deg"]
    assert math.radians(max(n.bearing_sigma_deg, 1e-3)) == math.radians(b.bearing_sigma_deg)
    assert (n.camera_yaw_sigma_deg, n.marker_sigma_m, n.outlier) == (
        b.camera_yaw_sigma_deg,
        b.marker_sigma_m,
        b.outlier,
    )
    assert n.range_rel_sigma_floor == fit["range_rel_sigma_floor"]
    assert max(n.range_rel_sigma_floor, 1e-4) == rb.range_rel_sigma_floor
    assert n.range_rel_sigma_per_m == rb.range_rel_sigma_per_m == fit["range_rel_sigma_per_m"]
    assert rb.range_sigma_scale == 1.0
    assert (n.lin_var_per_m, n.ang_var_per_rad, n.drift_var_per_m) == (
        fc.lin_var_per_m,
        fc.ang_var_per_rad,
        fc.drift_var_per_m,
    )
    assert n.start_sigma == tuple(fc.start_sigma)
    assert fc.motion_order == "turn-move"
    assert n.robot_radius_m == fc.robot_radius
    # the same radius checks a site's routes (robot-place site) and is the simulated disk
    from placement.site_builder import ROBOT_RADIUS_M
    from runtime.sim.config import SimConfig

    assert ROBOT_RADIUS_M == fc.robot_radius == SimConfig().robot_radius_m
    assert (n.observe_every_m, n.observe_turn_deg, n.max_distance_m) == (
        nav.observe_every_m,
        nav.observe_turn_deg,
        nav.max_distance_m,
    )
    # the default filter is the one this scorer models
    from runtime.localization.config import DEFAULT_FILTER, NAMED_CONFIGS

    assert NAMED_CONFIGS[DEFAULT_FILTER]["observation_model"] == "range-bearing"
