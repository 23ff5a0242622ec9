"""Patches and scores: hand-checked values, set vs thesis-count, incremental == full, registry."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import ndimage as ndi

from placement.hallway import generate_site
from placement.occupancy import OccupancyMap
from placement.problem import PlacementProblem
from placement.scorers import compare_set_vs_count, thesis_count_scipy, waypoint_areas
from placement.scorers.set_scorer import SetEvaluator
from placement.scoring import available_scorers, get_scorer
from placement.site import MarkerModel
from plumbing.errors import InputError


def brute_force_score(problem: PlacementProblem, indices) -> float:
    """g' (dm²) the slow, obvious way: scipy labelling of each waypoint's marker set."""
    codes = np.zeros(problem.occ.shape, np.int64)
    for slot, j in enumerate(indices):
        codes[problem.visibility_grid_of(j)] += 1 << slot
    codes[~problem.free] = -1
    total = 0
    for w in problem.wp_cells:
        r, c = problem.frow[w], problem.fcol[w]
        lab, _ = ndi.label(codes == codes[r, c])
        total += int((lab == lab[r, c]).sum())
    return total * problem.cell_area_dm2


def _two_marker_room():
    """A 4 m x 1.2 m room, one marker on each end wall, facing each other."""
    free = np.zeros((14, 42), bool)
    free[1:13, 1:41] = True
    occ = OccupancyMap.from_free_mask(free, 0.1)
    model = MarkerModel(alpha=math.radians(90), r=0.0, R=2.0)
    cands = np.array([[0.15, 0.65, 0.0], [4.05, 0.65, math.pi]])
    wps = np.array([[1.0, 0.65], [3.2, 0.65], [2.1, 0.15]])
    return PlacementProblem.from_map(occ, wps, model, candidates=cands)


def test_hand_checked_empty_and_single_marker_scores():
    prob = _two_marker_room()
    free_cells = 12 * 40
    # no markers: every waypoint's patch is the whole room (dm² = cells on a 0.1 m grid)
    assert get_scorer("set").score(prob, []) == 3 * free_cells
    # one marker: waypoint 0 is in its grid, the others in the rest of the room
    seen = int(prob.visibility_grid_of(0).sum())
    areas = waypoint_areas(prob, [0])
    assert areas[0] == seen
    assert get_scorer("set").score(prob, [0]) == brute_force_score(prob, [0])


def test_set_and_thesis_count_differ_where_equal_counts_touch():
    prob = _two_marker_room()
    sel = [0, 1]
    s = get_scorer("set").score(prob, sel)
    c = get_scorer("thesis-count").score(prob, sel)
    assert c == thesis_count_scipy(prob, sel)
    diff = compare_set_vs_count(prob, sel)
    assert c > s and diff
    for d in diff:
        assert d["count_dm2"] > d["set_dm2"]
    assert {d["waypoint"] for d in diff} <= {0, 1, 2}


def test_units_are_dm2_at_any_resolution():
    def prob(res):
        n = int(round(4.0 / res))
        free = np.zeros((n + 2, n + 2), bool)
        free[1:-1, 1:-1] = True
        occ = OccupancyMap.from_free_mask(free, res)
        return PlacementProblem.from_map(occ, np.array([[2.0, 2.0]]), candidates=np.zeros((0, 3)))

    a, b = prob(0.1), prob(0.05)
    assert a.cell_area_dm2 == pytest.approx(1.0) and b.cell_area_dm2 == pytest.approx(0.25)
    # an empty 4 m x 4 m room = 16 m^2 = 1600 dm^2 at both resolutions
    assert get_scorer("set").score(a, []) == pytest.approx(1600)
    assert get_scorer("set").score(b, []) == pytest.approx(1600)


@pytest.fixture(scope="module")
def hall():
    site = generate_site(8)
    prob = PlacementProblem.from_site(site, 0.15, seed=8)
    # extra waypoints all over the free space, so that markers cut patches in every way
    rng = np.random.default_rng(1)
    cells = rng.choice(prob.n_cells, 40, replace=False)
    x, y = prob.occ.cell_to_world(prob.frow[cells], prob.fcol[cells])
    wps = np.vstack([site.waypoints, np.column_stack([x, y])])
    return PlacementProblem.from_map(prob.occ, wps, candidates=prob.candidates)


def test_incremental_add_equals_full_evaluation_on_random_swaps(hall):
    rng = np.random.default_rng(7)
    ev = SetEvaluator(hall)
    n = hall.n_candidates
    checked = 0
    for _ in range(25):
        base = [int(i) for i in rng.choice(n, int(rng.integers(0, 25)), replace=False)]
        b = ev.make_base(base)
        assert b.score_cells() * hall.cell_area_dm2 == ev.full(base)
        js = [j for j in rng.choice(n, 12, replace=False) if j not in base]
        many = ev.add_many(b, js)
        for j, m in zip(js, many):
            full = ev.full([*base, int(j)])
            assert ev.add_to(b, int(j)) == full == m
            checked += 1
    assert checked > 200
    for _ in range(3):
        sel = [int(i) for i in rng.choice(n, 10, replace=False)]
        assert ev.full(sel) == brute_force_score(hall, sel)


def test_thesis_count_fast_equals_scipy_baseline(hall):
    rng = np.random.default_rng(3)
    for _ in range(5):
        sel = [int(i) for i in rng.choice(hall.n_candidates, 15, replace=False)]
        assert get_scorer("thesis-count").score(hall, sel) == thesis_count_scipy(hall, sel)
        # count patches contain set patches
        assert get_scorer("thesis-count").score(hall, sel) >= get_scorer("set").score(hall, sel)


def test_alternative_scorers_bound_the_set_score(hall):
    sel = list(range(0, hall.n_candidates, 9))
    s = get_scorer("set").score(hall, sel)
    assert get_scorer("adjacent").score(hall, sel) > s
    biggest = waypoint_areas(hall, sel).max()
    assert get_scorer("max-patch").score(hall, sel) >= biggest
    assert get_scorer("max-patch").score(hall, []) == hall.n_cells * hall.cell_area_dm2


def test_registry_names_the_known_scorers_for_an_unknown_one():
    """(Plug-ins through real entry points: tests/test_plugins.py.)"""
    names = available_scorers()
    assert {"set", "thesis-count", "adjacent", "max-patch"} <= set(names)
    with pytest.raises(InputError, match="known: .*max-patch"):
        get_scorer("nope")


def test_swap_evaluation_equals_full_evaluation_on_random_swaps(hall):
    """HC/SA's one-marker swap path (re-flood only touched patches, commit or undo)."""
    rng = np.random.default_rng(11)
    ev, ref = SetEvaluator(hall), SetEvaluator(hall)
    k = 12
    cur = [int(i) for i in rng.choice(hall.n_candidates, k, replace=False)]
    assert ev.swap_begin(cur) == ref.full(cur)
    tried = 0
    for _ in range(600):
        slot, j = int(rng.integers(k)), int(rng.integers(hall.n_candidates))
        if j in cur:
            continue
        trial = list(cur)
        trial[slot] = j
        assert ev.swap_try(slot, j) == ref.full(trial)
        accept = bool(rng.random() < 0.5)
        ev.swap_commit(accept)
        if accept:
            cur = trial
        tried += 1
    assert tried > 500
    assert ev.swap_begin(cur) == ref.full(cur)


def test_candidate_bitmask_signatures_restricted_to_a_selection_give_the_same_patches(hall):
    from placement.patches import full_mask, label_all

    sel = list(range(3, hall.n_candidates, 11))
    a_lab, a_area = label_all(hall.signatures(sel), full_mask(1), hall.nbr)
    b_lab, b_area = label_all(hall.candidate_signatures(), hall.selection_mask(sel), hall.nbr)
    assert np.array_equal(a_lab, b_lab) and np.array_equal(a_area, b_area)
