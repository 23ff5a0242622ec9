"""The simulation-based scorer: closed-loop runs, ranking, the placement scorer interface."""

from __future__ import annotations

import math

import numpy as np
import pytest

from placement.placement_file import Marker, load_placement
from plumbing.errors import InputError
from runtime.simscore import SimScorer
from runtime.simscore.score import run_score


@pytest.fixture(scope="module")
def ecs():
    return load_placement("uniform.yaml")


def test_good_placement_beats_bad(ecs):
    """Markers along the route vs no markers vs all markers in one dead end (same worlds).

    With the default filter (range-bearing), whose sightings correct the pose.  The thesis
    filter's binary observations do not separate these on six waypoints and three runs of the
    engine's robot (robot-run's: the gyro drifts as it warms up after its start-up
    calibration, and these runs' errors are dead reckoning's either way)."""
    site = ecs.site
    # a bad placement: every marker in the first metres of the route, behind the start
    dead_end = [m for m in ecs.markers if m.x < 7.0 and m.y < 5.0]
    assert dead_end
    sc = SimScorer(runs=3, workers=0, route_limit=6, filter="range-bearing")
    _, good = sc.evaluate_markers(site, ecs.markers)
    _, none = sc.evaluate_markers(site, [])
    _, dead = sc.evaluate_markers(site, dead_end)
    assert good["score"] < none["score"]
    assert good["score"] < dead["score"]
    assert good["runs"] == 3 and math.isfinite(good["stderr"])


def test_scorer_plugin_maps_indices_to_markers(ecs):
    from placement.problem import PlacementProblem
    from placement.scoring import available_scorers, get_scorer

    assert "sim" in available_scorers()  # through the rctag_robot.scorers entry point
    poses = np.array([(m.x, m.y, m.theta) for m in ecs.markers])
    problem = PlacementProblem.from_site(ecs.site, candidates=poses)
    sc = get_scorer("sim", runs=2, workers=0, route_limit=3)
    idx = [3, 0, 5]
    ms = sc.markers_for(problem, idx)
    import codec

    assert [m.id for m in ms] == [int(i) for i in codec.valid_ids()[:3]]
    assert [(m.x, m.y) for m in ms] == [tuple(poses[j, :2]) for j in (0, 3, 5)]
    v = sc.score(problem, idx)
    _, direct = sc.evaluate_markers(ecs.site, ms)
    assert v == direct["score"]  # deterministic: same seeds, same runs


def test_process_pool_equals_inline(ecs):
    inline = SimScorer(runs=2, workers=0, route_limit=3)
    pooled = SimScorer(runs=2, workers=2, route_limit=3)
    try:
        a, _ = inline.evaluate_markers(ecs.site, ecs.markers)
        b, _ = pooled.evaluate_markers(ecs.site, ecs.markers)
    finally:
        pooled.close()
    for x, y in zip(a, b):
        x.pop("wall_s"), y.pop("wall_s"), x.pop("filter_s"), y.pop("filter_s")
    assert a == b


def test_run_score_penalizes_failures():
    ok = {
        "n_waypoints": 3,
        "waypoints": [
            {"waypoint": 0, "error_m": 0.0},
            {"waypoint": 1, "error_m": 0.2},
            {"waypoint": 2, "error_m": 0.4},
        ],
    }
    failed = {
        "n_waypoints": 3,
        "waypoints": [{"waypoint": 0, "error_m": 0.0}, {"waypoint": 1, "error_m": None}],
    }
    assert run_score(ok) == pytest.approx(0.3)
    assert run_score(failed, penalty_m=4.0) == pytest.approx(4.0)


def test_sensor_sees_through_no_wall(ecs):
    from runtime.robot_config import default_robot_config
    from runtime.simscore.sensor import FastSensor

    rig = default_robot_config().rig()
    m = ecs.markers[0]
    # a marker right in front of camera 0, 1.5 m away, facing the robot: readable
    pose = (m.x + 1.5 * math.cos(m.theta), m.y + 1.5 * math.sin(m.theta), m.theta + math.pi)
    s = FastSensor(ecs.site, [Marker(m.id, m.x, m.y, m.theta)], rig)
    assert s.probability(pose)[0] > 0.5
    assert s.probability(pose, cameras=[2])[0] == 0.0  # camera 2 looks elsewhere
    # seen from behind its wall (the map's far side of the marker): never
    behind = (m.x - 0.5 * math.cos(m.theta), m.y - 0.5 * math.sin(m.theta), m.theta)
    assert s.probability(behind)[0] == 0.0


def test_dask_executor_equals_inline(ecs):
    from distributed import LocalCluster

    with LocalCluster(
        n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None
    ) as cluster:
        sc = SimScorer(runs=2, dask=cluster.scheduler_address, route_limit=3)
        try:
            _, a = sc.evaluate_markers(ecs.site, ecs.markers)
        finally:
            sc.close()
    _, b = SimScorer(runs=2, workers=0, route_limit=3).evaluate_markers(ecs.site, ecs.markers)
    assert a["run_scores"] == b["run_scores"]


def test_the_default_filter_is_robot_runs_and_the_environment_names_another(monkeypatch, ecs):
    # a placement scored for the robot is scored with the filter robot-run runs by default;
    # `robot-place optimize --scorer sim` passes no options, so RCTAG_SIM_FILTER chooses
    from runtime.localization.config import DEFAULT_FILTER
    from runtime.simscore.runs import run_batch

    monkeypatch.delenv("RCTAG_SIM_FILTER", raising=False)
    assert SimScorer(runs=1, workers=0).filter is None  # resolved to DEFAULT_FILTER per batch
    monkeypatch.setenv("RCTAG_SIM_FILTER", "thesis")
    assert SimScorer(runs=1, workers=0).filter == "thesis"
    assert SimScorer(runs=1, workers=0, filter="gradient").filter == "gradient"
    monkeypatch.setenv("RCTAG_SIM_FILTER", "nope")  # one line naming it, before any worker
    with pytest.raises(InputError, match="RCTAG_SIM_FILTER=nope: not a named filter"):
        SimScorer(runs=1, workers=0)
    with pytest.raises(InputError, match="not a named filter"):
        SimScorer(runs=1, workers=0, filter="nope2")
    monkeypatch.delenv("RCTAG_SIM_FILTER")
    from runtime.simscore.runs import markers_tuple

    mk = markers_tuple(ecs.markers)
    a = run_batch(ecs.site, mk, [4], None, {"route_limit": 2})
    b = run_batch(ecs.site, mk, [4], DEFAULT_FILTER, {"route_limit": 2})
    for x in (a[0], b[0]):
        x.pop("wall_s"), x.pop("filter_s", None)
    assert a == b
