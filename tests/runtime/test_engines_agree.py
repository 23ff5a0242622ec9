"""The fast engine and robot-run are one simulated robot: on the same seeds and placement they
agree on waypoints reached and on the mean waypoint error.

Setup: a 4 m corridor with three markers and a three-waypoint route (two legs of 1.2 m,
:func:`runtime.pipeline.short_site.write_short_site`), the default filter (range-bearing) in
both engines, seeds 0-5.  robot-run is the full simulator (ptys, rendered frames, the real
detector); the fast engine is the same runtime code with the detection model and unframed
serial links (:mod:`runtime.simscore.closed_loop`).  A seed draws the same wheel, wheel-base,
start-pose and gyro errors in both.

Tolerances, and why:

* runs completed: at most one run apart (each engine completes at least 5 of 6 runs).  The
  route is easy; a failing run in one engine only is a sign of a different robot.
* waypoints reached: the means over the runs within 1/3 waypoint (two waypoints in 18).
* mean waypoint error (per run, over its reached waypoints 1 and 2): the difference of the
  means within 3 standard errors (Welch, from the two samples of six) plus 1 cm.  The per-run
  errors are bimodal on this route (about 1-4 cm, or 15-20 cm at the first waypoint in some
  runs, in both engines), so the standard error is a few centimetres; the 1 cm floor is for what the
  engines do differently on purpose: synthetic sightings against rendered ones and a 30 ms
  physics step against 5 ms.  At the time of writing the means were 5.5 cm (fast) and 5.7 cm
  (robot-run), the difference −0.2 ± 2.7 cm.
"""

from __future__ import annotations

import pytest

from placement.placement_file import load_placement
from runtime.pipeline.short_site import write_short_site
from runtime.simscore import agreement

SEEDS = list(range(6))


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    path = write_short_site(
        tmp_path_factory.mktemp("agree"), route_x=(0.8, 2.0, 3.2), marker_ids=(5, 9, 12)
    )
    pl = load_placement(path)
    return {e: agreement.run_engine(e, pl, SEEDS, max_sim_s=300.0) for e in agreement.ENGINES}


def test_engines_agree_on_runs_completed_and_waypoints_reached(runs):
    fast, robot = (agreement.summarize(runs[e]) for e in ("fast", "robot-run"))
    assert fast["runs"] == robot["runs"] == len(SEEDS)
    assert min(fast["completed"], robot["completed"]) >= len(SEEDS) - 1
    assert abs(fast["completed"] - robot["completed"]) <= 1
    assert abs(fast["reached_mean"] - robot["reached_mean"]) <= 1.0 / 3.0 + 1e-9


def test_engines_agree_on_mean_waypoint_error(runs):
    c = agreement.compare(runs["fast"], runs["robot-run"])
    fast, robot = (agreement.summarize(runs[e]) for e in ("fast", "robot-run"))
    assert 0.0 < fast["mean_waypoint_error_m"] < 0.5 and 0.0 < robot["mean_waypoint_error_m"] < 0.5
    assert abs(c["error_diff_m"]) <= 3.0 * c["error_diff_se_m"] + 0.01, c


def test_every_run_row_carries_its_cpu_time(runs):
    # the benchmark's CPU ratio reads these: robot-run renders and detects, so its CPU per
    # simulated second is larger than the fast engine's
    for e in agreement.ENGINES:
        assert all(r["cpu_s"] > 0.0 for r in runs[e]), e
    fast, robot = (agreement.summarize(runs[e]) for e in ("fast", "robot-run"))
    assert (
        robot["cpu_s_median"] / robot["sim_s_median"] > fast["cpu_s_median"] / fast["sim_s_median"]
    )
