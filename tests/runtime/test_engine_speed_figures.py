"""The engines' per-run speed figures of the bench (agreement.speed_figures)."""

import math

import pytest

from runtime.simscore.agreement import speed_figures


def _row(wall: float, cpu: float, filter_s: float | None = None) -> dict:
    r = {"wall_s": wall, "cpu_s": cpu}
    if filter_s is not None:
        r["filter_s"] = filter_s
    return r


def test_ratios_are_of_the_medians_and_the_ceiling_is_robot_run_cpu_over_the_fast_filter():
    robot = [_row(8.0, 10.0), _row(9.0, 12.0), _row(30.0, 40.0)]  # median wall 9, CPU 12
    fast = [_row(0.5, 0.5, 0.2), _row(0.6, 0.6, 0.3), _row(5.0, 5.0, 4.0)]  # median 0.6, 0.3
    sp = speed_figures(robot, fast)
    assert sp["robot-run"] == {"wall_s": 9.0, "cpu_s": 12.0}
    assert sp["fast"] == {"wall_s": 0.6, "cpu_s": 0.6, "filter_s": 0.3}
    assert sp["ratio_wall"] == pytest.approx(15.0)
    assert sp["ratio_cpu"] == pytest.approx(20.0)
    assert sp["ratio_cpu_ceiling"] == pytest.approx(40.0)
    # the share is the median of each run's own share, not a ratio of medians
    assert sp["fast_filter_share"] == pytest.approx(0.5)


def test_a_ceiling_needs_the_fast_rows_filter_seconds():
    sp = speed_figures([_row(9.0, 12.0)], [_row(0.6, 0.6)])
    assert sp["ratio_cpu"] == pytest.approx(20.0)
    assert math.isnan(sp["fast"]["filter_s"])
    assert math.isnan(sp["fast_filter_share"]) and math.isnan(sp["ratio_cpu_ceiling"])


def test_no_fast_cost_gives_no_ratio_rather_than_a_division_error():
    sp = speed_figures([_row(9.0, 12.0)], [_row(0.0, 0.0, 0.0)])
    assert math.isnan(sp["ratio_wall"]) and math.isnan(sp["ratio_cpu"])
    assert math.isnan(sp["ratio_cpu_ceiling"])
