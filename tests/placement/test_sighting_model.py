"""The measured sighting model (placement/sighting_model.py) and the ``ekf-measured`` scorer."""

from __future__ import annotations

import math

import numpy as np
import pytest

from placement.detection_table import DetectionTable
from placement.problem import PlacementProblem
from placement.scorers.ekf import EkfEvaluator, EkfScorer
from placement.scoring import get_scorer
from placement.sighting_model import RIG_CAMERAS, SightingModel, default_sighting_model


def _table(p: float = 0.8) -> DetectionTable:
    """Reads at rate ``p`` from 0.5 to 3 m within ±45°, nothing outside."""
    d = np.array([0.5, 1.0, 3.0, 3.01])
    a = np.array([-60.0, -45.0, 45.0, 60.0])
    prob = np.zeros((1, 4, 4))
    prob[0, :3, 1:3] = p
    return DetectionTable(("cam",), d, a, prob)


def test_stop_probability_is_the_rig_coverage_times_the_rate_over_two_snapshots():
    m = SightingModel(_table(0.8), cameras=(("cam", 90.0), ("cam", 90.0)), snapshots=2)
    q = 0.5 * 0.8  # half the circle in view, read at 0.8 there
    assert m.stop_probability(1.0, 0.0) == pytest.approx(1 - (1 - q) ** 2)
    assert m.stop_probability(4.0, 0.0) == 0.0  # beyond the table
    assert m.stop_probability(1.0, math.radians(60)) == pytest.approx(0.0, abs=1e-12)  # off axis
    assert 0.0 < m.stop_probability(1.0, math.radians(50)) < m.stop_probability(1.0, 0.0)


def test_pairs_need_reach_view_angle_and_line_of_sight(corridor_problem, wall):
    prob = corridor_problem(wall[:1])  # one marker on the lower wall at x = 1.25, facing +y
    m = SightingModel(_table(), cameras=(("cam", 360.0),), snapshots=1)
    stops = np.array([[1.25, 1.25], [2.25, 1.25], [4.25, 1.25], [1.25, 0.35], [8.0, 1.25]])
    # 1.0 m straight out: seen; 1.41 m at 45°: seen; 3.2 m at 72°: off axis; 0.1 m: too close
    pj, ps, p = m.pairs(prob.occ, prob.candidates, stops)
    assert sorted(ps.tolist()) == [0, 1] and set(pj.tolist()) == {0}
    np.testing.assert_allclose(p, 0.8)
    # a wall between the marker and a stop hides it
    occ = prob.occ
    occ.state[:, 16:18] = 1  # a wall across the corridor at x = 1.6 .. 1.8 m
    _, ps2, _ = m.pairs(occ, prob.candidates, stops)
    assert ps2.tolist() == [0]


def test_measured_scorer_weighs_the_information_by_the_read_probability(corridor_problem, wall):
    prob = corridor_problem(wall)
    sure = SightingModel(_table(1.0), cameras=(("cam", 360.0),), snapshots=1)
    half = SightingModel(_table(0.5), cameras=(("cam", 360.0),), snapshots=1)
    a = EkfEvaluator(prob, sighting=sure).t
    b = EkfEvaluator(prob, sighting=half).t
    np.testing.assert_array_equal(a.ptr, b.ptr)
    np.testing.assert_allclose(b.info, 0.5 * a.info)
    sel = list(range(len(wall)))
    assert EkfScorer(sighting=sure, visibility="measured").score(prob, sel) < EkfScorer(
        sighting=half, visibility="measured"
    ).score(prob, sel)
    # incremental evaluation on measured rows equals the full recompute
    ev = EkfEvaluator(prob, sighting=half)
    base = ev.make_base(sel[1:])
    assert ev.add_to(base, 0) == pytest.approx(ev.full(sel), rel=1e-12)


def test_registered_and_the_default_model_matches_the_robot():
    from runtime.robot_config import default_robot_config

    sc = get_scorer("ekf-measured")
    assert sc.name == "ekf-measured" and sc.visibility == "measured"
    assert get_scorer("ekf").visibility == "sector"  # the two-site report's ekf, unchanged
    rig = default_robot_config().rig()
    assert [(m.model.name, round(math.degrees(m.model.hfov), 3)) for m in rig] == [
        (n, float(h)) for n, h in RIG_CAMERAS
    ]
    m = default_sighting_model()
    # the bundled table: a marker 1.5 m away 50° off its axis is read, one at 5 m is not
    assert m.stop_probability(1.5, math.radians(50)) > 0.5
    assert m.stop_probability(5.0, 0.0) == 0.0
    with pytest.raises(ValueError, match="visibility"):
        EkfScorer(visibility="cone")


def test_the_measured_waypoints_scorer_is_the_waypoint_sigma_on_the_measured_table(
    corridor_problem, wall
):
    prob = corridor_problem(wall)
    sc = get_scorer("ekf-measured-waypoints")
    assert sc.name == "ekf-measured-waypoints"
    assert (sc.visibility, sc.statistic) == ("measured", "waypoints")
    sel = list(range(0, prob.n_candidates - 1))
    ev = sc.evaluator(prob)
    sig = ev.sigma_profile(sel)  # (stops, 2): prior and posterior σ per stop
    wp = np.asarray(ev.t.stops.waypoint) >= 0
    assert wp.any() and sc.score(prob, sel) == pytest.approx(float(np.mean(sig[wp, 1])), rel=1e-9)
    # more markers never make the expected waypoint error larger
    assert sc.score(prob, sel) <= sc.score(prob, sel[:-2]) + 1e-12
    # a one-marker swap evaluated incrementally equals the full recompute
    ev.swap_begin(sel)
    out = [j for j in range(prob.n_candidates) if j not in sel][0]
    assert ev.swap_try(0, out) == pytest.approx(ev.full([out, *sel[1:]]), rel=1e-12)


def test_the_pair_kernel_cuts_by_view_angle_and_caps_the_pairs():
    from placement.sighting_model import _pairs_in_reach

    free = np.ones((40, 40), bool)
    cand = np.array([[1.0, 1.0, 0.0]])  # at (1, 1) facing +x, 0.1 m cells
    stops = np.array([[2.0, 1.0], [2.0, 2.0], [1.5, 2.0], [0.0, 1.0]])  # 0°, 45°, 63°, 180°
    args = (free, 0.0, 0.0, 0.1, cand, stops, 0.1, 3.0)
    pj, ps, d, view = _pairs_in_reach(*args, math.radians(50.0), 100)
    assert ps.tolist() == [0, 1]
    np.testing.assert_allclose(np.degrees(view), [0.0, 45.0], atol=1e-9)
    np.testing.assert_allclose(d, [1.0, math.sqrt(2.0)])
    _, ps, _, _ = _pairs_in_reach(*args, math.radians(70.0), 100)
    assert ps.tolist() == [0, 1, 2]
    _, ps, _, _ = _pairs_in_reach(*args, math.radians(70.0), 1)
    assert ps.size == 2  # one more than the cap: the caller refuses


def test_too_many_sightings_are_refused_in_one_line(monkeypatch, corridor_problem, wall):
    import placement.sighting_model as sm
    from plumbing.errors import InputError

    prob = corridor_problem(wall)
    m = SightingModel(_table(), cameras=(("cam", 360.0),), snapshots=1)
    monkeypatch.setattr(sm, "MAX_PAIRS", 3)
    with pytest.raises(InputError, match="more than 3 candidate-stop sightings"):
        m.pairs(prob.occ, prob.candidates, np.array([[x, 1.25] for x in np.arange(1, 9, 0.5)]))


def test_a_sighting_model_needs_the_measured_visibility():
    m = SightingModel(_table(), cameras=(("cam", 360.0),), snapshots=1)
    with pytest.raises(ValueError, match="measured"):
        EkfScorer(sighting=m)
    with pytest.raises(Exception, match="cam2"):
        SightingModel(_table(), cameras=(("cam2", 90.0),))


@pytest.mark.parametrize("site", ["ecs", "aces"])
def test_the_sector_ekf_still_scores_the_reports_placements_as_recorded(site):
    """The two-site report's ekf placements keep the score their optimizer recorded: the
    sector visibility is what it was (commit 1194808)."""
    from pathlib import Path

    from placement.placement_file import load_placement

    root = Path(__file__).resolve().parents[2] / "docs" / "experiment" / "two-sites"
    pl = load_placement(root / "placements" / site / "cd-ekf.yaml")
    prov = pl.provenance if isinstance(pl.provenance, dict) else pl.provenance.__dict__
    assert prov["scorer"] == "ekf"
    # re-run the recorded optimization's problem: the same sampled candidates, all of them
    prob = PlacementProblem.from_site(pl.site, sample_fraction=prov["sample_fraction"],
                                      seed=prov.get("sample_seed"))  # fmt: skip
    sel = [int(i) for i in prov["candidate_indices"]]
    assert get_scorer("ekf").score(prob, sel) == pytest.approx(prov["score"], rel=1e-9)


@pytest.mark.parametrize("site", ["ecs", "aces"])
@pytest.mark.parametrize("alg", ["cd", "gh"])
def test_the_measured_waypoints_placements_keep_their_recorded_scores(site, alg):
    """The experiment's placements of ``ekf-measured-waypoints`` were optimized with this
    scorer and run on the robot: a change to the scorer must not pass unnoticed."""
    from pathlib import Path

    from placement.placement_file import load_placement

    root = Path(__file__).resolve().parents[2] / "docs" / "experiment" / "two-sites"
    pl = load_placement(root / "placements" / site / f"{alg}-ekf-measured-waypoints.yaml")
    prov = pl.provenance
    assert prov["scorer"] == "ekf-measured-waypoints" and prov["algorithm"] == alg
    prob = PlacementProblem.from_site(pl.site, sample_fraction=prov["sample_fraction"],
                                      seed=prov.get("sample_seed"))  # fmt: skip
    sel = [int(i) for i in prov["candidate_indices"]]
    sc = get_scorer("ekf-measured-waypoints")
    assert sc.score(prob, sel) == pytest.approx(prov["score"], rel=1e-9)
