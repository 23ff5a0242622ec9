"""Optimizers on tiny maps where exhaustive search gives the optimum; budgets; bad input."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from placement.occupancy import OccupancyMap
from placement.optimizers import budget, exhaustive, optimize
from placement.optimizers.gh import compare_lazy
from placement.optimizers.sa import temperature
from placement.optimizers.up import placements
from placement.problem import PlacementProblem
from placement.scoring import get_scorer
from placement.site import MarkerModel
from plumbing.errors import InputError


@pytest.fixture(scope="module")
def tiny():
    """An L-shaped 0.1 m grid hallway with short-range markers: N = 10 candidates."""
    free = np.zeros((30, 40), bool)
    free[2:10, 2:38] = True  # horizontal leg
    free[2:28, 28:38] = True  # vertical leg
    occ = OccupancyMap.from_free_mask(free, 0.1)
    model = MarkerModel(alpha=math.radians(40), r=0.2, R=1.2)
    wps = np.array([[0.5, 0.6], [1.5, 0.6], [2.5, 0.6], [3.3, 0.6], [3.3, 1.6], [3.3, 2.5]])
    prob = PlacementProblem.from_map(occ, wps, model, sample_fraction=0.08, seed=0)
    assert 8 <= prob.n_candidates <= 14
    return prob


def test_exhaustive_is_the_brute_force_minimum(tiny):
    k = 3
    sc = get_scorer("set")
    every = {
        c: sc.score(tiny, list(c)) for c in itertools.combinations(range(tiny.n_candidates), k)
    }
    best, best_s = exhaustive(tiny, k)
    assert best_s == min(every.values())
    assert every[tuple(best)] == best_s


@pytest.mark.parametrize("k", [2, 3, 4])
def test_metaheuristics_reach_or_approach_the_optimum_on_a_tiny_map(tiny, k):
    """With the thesis's tiny budget k(N-k) (14..24 evaluations here) the stated bounds are:
    greedy and the best of 5 seeded HC / SA / CD runs within 7% of the optimum, and at
    least one of them exactly optimal; nothing ever beats the exhaustive optimum."""
    _, opt = exhaustive(tiny, k)
    gh = optimize(tiny, "gh", k)
    assert opt <= gh.score <= 1.07 * opt
    bests = {}
    for algo in ("hc", "sa", "cd"):
        bests[algo] = min(optimize(tiny, algo, k, seed=s).score for s in range(5))
        assert opt <= bests[algo] <= 1.07 * opt, algo
    assert min(bests.values()) == opt
    assert optimize(tiny, "up", k).score >= opt


def test_budgets_determinism_and_result_fields(tiny):
    k, n = 3, tiny.n_candidates
    calls = []
    for algo in ("hc", "sa", "cd"):
        r = optimize(tiny, algo, k, seed=4, progress=lambda d, t: calls.append((d, t)))
        assert r.evaluations == budget(k, n) + 1  # the initial placement, then k(N-k)
        again = optimize(tiny, algo, k, seed=4)
        assert (again.indices, again.score, again.evaluations) == (
            r.indices,
            r.score,
            r.evaluations,
        )
        assert len(r.indices) == k == len(set(r.indices))
        assert r.score == get_scorer("set").score(tiny, r.indices)
        assert r.algorithm == algo and r.seed == 4 and r.scorer == "set"
    assert calls and calls[-1][0] == calls[-1][1]
    gh = optimize(tiny, "gh", k, reuse=False)
    assert gh.evaluations == sum(n - t for t in range(k))
    assert optimize(tiny, "gh", k).evaluations <= gh.evaluations
    up = optimize(tiny, "up", k)
    assert up.evaluations == math.ceil(n / k)


def test_other_scorers_plug_into_optimize(tiny):
    for name in ("thesis-count", "adjacent", "max-patch"):
        r = optimize(tiny, "gh", 2, scorer=name)
        assert r.scorer == name
        assert r.score == get_scorer(name).score(tiny, r.indices)


def test_bad_k_algorithm_and_scorer(tiny):
    with pytest.raises(InputError, match="more than"):
        optimize(tiny, "gh", tiny.n_candidates + 1)
    with pytest.raises(InputError, match="at least 1"):
        optimize(tiny, "gh", 0)
    with pytest.raises(InputError, match="unknown algorithm"):
        optimize(tiny, "ga", 2)
    with pytest.raises(InputError, match="unknown scorer"):
        optimize(tiny, "gh", 2, scorer="bogus")
    with pytest.raises(InputError, match="no parameter 'restarts'"):
        optimize(tiny, "hc", 2, restarts=3)
    # params = inputs (rerunnable), stats = what the run reports
    r = optimize(tiny, "hc", 2, restart_fraction=0.2)
    assert r.params == {"restart_fraction": 0.2} and "restarts" in r.stats
    assert optimize(tiny, "hc", 2, **r.params).indices == r.indices


def test_sa_temperature_reading_and_up_shifts():
    assert temperature(0, 100) == pytest.approx(0.5)
    assert temperature(100, 100) == pytest.approx(0.125)
    assert temperature(50, 100) == pytest.approx(0.25)
    shifts = placements(10, 3)
    assert len(shifts) == 4
    assert shifts[0] == [0, 3, 6] and shifts[1] == [1, 4, 7] and shifts[3] == [3, 6, 9]


def test_lazy_greedy_is_reported_against_plain(tiny):
    c = compare_lazy(tiny, 4)
    assert c["lazy_evaluations"] <= c["plain_evaluations"] + tiny.n_candidates
    if c["first_difference"] is None:
        assert c["plain"] == c["lazy"]
    else:
        assert c["plain"][: c["first_difference"]] == c["lazy"][: c["first_difference"]]
    lazy = optimize(tiny, "gh", 4, lazy=True)
    assert sorted(c["lazy"]) == lazy.indices


def test_greedy_score_reuse_is_exact():
    """GH reuses a candidate's score change when it touches the same patches as last round;
    that must give exactly plain greedy's picks, with fewer real evaluations."""
    from placement.hallway import generate_site, suggested_k

    site = generate_site(0)
    prob = PlacementProblem.from_site(site, 0.15, seed=0)
    k = suggested_k(site)
    plain = optimize(prob, "gh", k, reuse=False)
    fast = optimize(prob, "gh", k)
    assert fast.indices == plain.indices and fast.score == plain.score
    assert fast.evaluations < plain.evaluations
