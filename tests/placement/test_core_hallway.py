"""Random hallway generator (§4.2), corridor routes, and the bench's shape (no timings)."""

from __future__ import annotations

import numpy as np

from placement.bench import format_bench, run_bench
from placement.hallway import generate_site, suggested_k
from placement.routes import corridor_route


def test_generator_is_deterministic_per_map_id():
    a, b, c = generate_site(4), generate_site(4), generate_site(5)
    assert np.array_equal(a.map.state, b.map.state)
    assert np.array_equal(a.waypoints, b.waypoints)
    assert a.map.shape != c.map.shape or not np.array_equal(a.map.state, c.map.state)
    assert a.map.resolution == 0.1 and a.name == "hallway-004"


def test_generated_sites_are_valid_and_k_grows_like_table_4_1():
    ks = []
    for i in range(30):
        s = generate_site(i)
        assert s.map.is_free_xy(s.waypoints[:, 0], s.waypoints[:, 1]).all()
        st = s.map.state
        assert not st[0].any() or (st[0] == 1).all()  # border is wall
        steps = np.hypot(*np.diff(s.waypoints, axis=0).T)
        assert steps.min() >= 1.2  # no duplicate waypoints (spacing 2.5 m, >= half)
        ks.append(suggested_k(s))
    assert min(ks) >= 3 and max(ks) <= 42
    assert 15 <= np.mean(ks) <= 23  # thesis: 19.2 on average


def test_generated_site_saves_and_loads(tmp_path):
    from placement.site import load_site

    s = generate_site(2)
    p = s.save(tmp_path / "h2.yaml")
    back = load_site(p)
    assert np.array_equal(back.map.state, s.map.state)
    assert np.allclose(back.waypoints, s.waypoints)


def test_corridor_route_is_deterministic_and_free():
    s = generate_site(7)
    r1 = corridor_route(s.map, 12)
    assert np.array_equal(r1, corridor_route(s.map, 12))
    assert r1.shape == (12, 2) and s.map.is_free_xy(r1[:, 0], r1[:, 1]).all()


def test_bench_returns_figures_side_by_side():
    res = run_bench(map_ids=(3,), repeats=1, eval_repeats=2, aces_path=None)
    g, e = res["greedy"], res["evaluation"]
    assert g["maps"][0]["map_id"] == 3 and g["median_s"] > 0 and g["speedup_vs_thesis"] > 0
    assert e["thesis_scipy_ms"] > 0 and e["ratio_full"] > 0 and e["ratio_swap"] > 0
    text = format_bench(res)
    assert "thesis-faithful" in text and "GH map" in text
