"""The experiment's speed section: per site, over all sites, and per filter."""

from __future__ import annotations

from typing import NamedTuple

import pytest

from runtime.compare.study_stats import speed, speeds_by_group


class _Task(NamedTuple):
    engine: str
    site: str
    placement: str
    filter: str
    seed: int


def _cost(cpu: float) -> dict:
    return {"wall_s": cpu, "cpu_s": cpu}


def _costs(filters: tuple[str, ...]) -> list[tuple]:
    out = []
    for site in ("ecs", "aces"):
        for f in filters:
            fast = 1.0 if f == "range-bearing" else 2.0
            for seed in range(3):
                out.append((_Task("robot-run", site, "uniform", f, seed), _cost(20.0 + seed)))
                out.append((_Task("fast", site, "uniform", f, seed), _cost(fast + 0.1 * seed)))
    # a fast run robot-run did not make: not a cell of the comparison
    out.append((_Task("fast", "ecs", "uniform", filters[0], 99), _cost(50.0)))
    return out


def test_the_ratio_per_filter_is_over_both_sites() -> None:
    sp = speeds_by_group(_costs(("range-bearing", "thesis")))
    # the sites first, then the totals: the report's order
    assert list(sp) == ["ecs", "aces", "all sites", "all sites, range-bearing", "all sites, thesis"]
    rb, th = sp["all sites, range-bearing"], sp["all sites, thesis"]
    assert rb["cells"] == th["cells"] == 6  # 2 sites x 3 seeds, the unpaired run left out
    assert rb["ratio_median_cpu"] == pytest.approx(21.0 / 1.1)
    assert th["ratio_median_cpu"] == pytest.approx(21.0 / 2.1)
    assert sp["all sites"]["cells"] == 12
    # here the overall median lies between the filters' medians
    assert th["ratio_median_cpu"] < sp["all sites"]["ratio_median_cpu"] < rb["ratio_median_cpu"]


def test_one_filter_has_no_per_filter_rows() -> None:
    sp = speeds_by_group(_costs(("range-bearing",)))
    assert set(sp) == {"ecs", "aces", "all sites"}
    assert sp["ecs"]["cells"] == 3


def test_the_ceiling_needs_the_filter_seconds_of_every_fast_run() -> None:
    costs = _costs(("range-bearing",))
    with_filter = [
        (t, dict(c, filter_s=0.25 + 0.01 * t.seed) if t.engine == "fast" else c) for t, c in costs
    ]
    ecs = speeds_by_group(with_filter)["ecs"]
    assert ecs["fast"]["median_filter_s"] == pytest.approx(0.26)
    assert ecs["ratio_cpu_ceiling"] == pytest.approx(21.0 / 0.26)
    # one fast run of the comparison without it (a cache entry from before): no ceiling
    first_fast = next(i for i, (t, _) in enumerate(with_filter) if t.engine == "fast")
    t, c = with_filter[first_fast]
    with_filter[first_fast] = (t, {k: v for k, v in c.items() if k != "filter_s"})
    ecs = speeds_by_group(with_filter)["ecs"]
    assert "ratio_cpu_ceiling" not in ecs and "median_filter_s" not in ecs["fast"]


def test_the_paired_ratio_is_each_runs_own_and_can_differ_from_the_ratio_of_medians() -> None:
    # Three cells.  robot-run's median is 20 s and fast's 1 s, so the ratio of the medians is
    # 20x; but the cells' own ratios are 10x, 15x and 100x (median 15x), and the totals
    # 60 / 2.63.
    costs = {
        ("robot-run", "a"): _cost(10.0),
        ("fast", "a"): _cost(1.0),
        ("robot-run", "b"): _cost(20.0),
        ("fast", "b"): _cost(20.0 / 15.0),
        ("robot-run", "c"): _cost(30.0),
        ("fast", "c"): _cost(0.3),
    }
    sp = speed(costs)
    assert sp["ratio_median_cpu"] == pytest.approx(20.0)
    assert sp["ratio_paired_median_cpu"] == pytest.approx(15.0)
    assert sp["ratio_total_cpu"] == pytest.approx(60.0 / (1.0 + 20.0 / 15.0 + 0.3))
