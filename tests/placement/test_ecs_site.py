"""The bundled ECS site keeps the numbers of thesis §5.1 / App. E and is reproducible."""

import numpy as np
import pytest

from placement import ecs
from placement.site import load_site

BUNDLED = ecs.BUNDLED_DIR / "site.yaml"


def test_route_has_14_waypoints_45_m_and_gaps_between_2_3_and_4_m():
    site = load_site(BUNDLED)
    wps = site.waypoints
    assert len(wps) == 14
    gaps = np.hypot(*np.diff(wps, axis=0).T)
    assert abs(gaps.sum() - 45.0) < 1.0
    assert gaps.min() >= 2.3 - 1e-9 and gaps.max() <= 4.0 + 1e-9
    assert site.map.resolution == 0.05


def test_three_connected_segments_with_corners_at_waypoints_5_and_9():
    wps = load_site(BUNDLED).waypoints
    d = np.diff(wps, axis=0)
    heading = np.round(np.degrees(np.arctan2(d[:, 1], d[:, 0]))).astype(int)
    turns = np.flatnonzero(heading[1:] != heading[:-1]) + 1  # index of the corner waypoint
    assert list(turns + 1) == [5, 9]  # 1-based, as the thesis counts
    assert len(set(heading.tolist())) == 3


def test_hallways_are_1_6_m_plus_minus_0_2():
    widths = np.round(ecs.hallway_widths(ecs.build_site()), 3)
    wall_to_wall = widths[widths < 1.85]  # 1.85 and more: a door recess or a nook opens a wall
    assert wall_to_wall.min() >= 1.4 - 1e-9 and wall_to_wall.max() <= 1.8 + 1e-9
    values, counts = np.unique(wall_to_wall, return_counts=True)
    assert values[np.argmax(counts)] == 1.6  # mostly 1.6 m ...
    assert {1.4, 1.8} <= set(values.tolist())  # ... with stretches of 1.4 and 1.8 m
    assert (counts[values != 1.6].sum()) < counts[values == 1.6].sum()
    assert (widths >= 1.85).mean() > 0.2  # doors and nooks really open the walls


def test_waypoints_lie_on_the_hallway_centre_line():
    site = ecs.build_site()
    from placement.site import wall_distance

    dist = wall_distance(site.map)
    for x, y in site.waypoints:
        r, c = site.map.world_to_cell(x, y)
        assert dist[r, c] >= 0.7  # at least 0.7 m from any wall: the middle of a 1.6 m hallway


def test_builder_is_deterministic_and_matches_the_bundled_files(tmp_path):
    out = ecs.write(tmp_path)
    for name in ("site.yaml", "site_map.yaml", "site_map.pgm"):
        assert (tmp_path / name).read_bytes() == (BUNDLED.parent / name).read_bytes(), name
    a, b = load_site(out), load_site(BUNDLED)
    assert np.array_equal(a.map.state, b.map.state)
    # Nothing free on the map border: the hallway is closed.
    s = a.map.free
    assert not (s[0].any() or s[-1].any() or s[:, 0].any() or s[:, -1].any())


# --- the bundled placements (§5.4) ---------------------------------------------------------------
def test_bundled_placements_load_by_name_and_keep_their_provenance(tmp_path, monkeypatch):
    import codec
    from placement.commands.score import score_placement
    from placement.placement_file import load_placement

    monkeypatch.chdir(tmp_path)  # by name, from any folder
    scores = {}
    for name, alg in (("cd.yaml", "cd"), ("gh.yaml", "gh"), ("uniform.yaml", "up")):
        pl = load_placement(name)
        prov = pl.provenance
        assert prov["algorithm"] == alg and prov["sample_fraction"] == 0.05
        assert prov["scorer"] == "set" and prov["k"] == ecs.K == len(pl.markers)
        ids = [m.id for m in pl.markers]
        assert len(set(ids)) == len(ids) and all(codec.is_valid_id(i) for i in ids)
        assert pl.site.name == "ecs"
        rescored = score_placement(pl, ["set"])["set"]
        assert rescored == pytest.approx(prov["score"], abs=1e-9)
        scores[alg] = rescored
    cd = load_placement("cd").provenance
    assert cd["runs"] == ecs.CD_RUNS and cd["score"] == min(cd["run_scores"])
    none = load_placement("none.yaml")
    assert none.markers == [] and none.provenance["algorithm"] == "none"
    # the thesis's ordering on its floor: CD best, UP far behind, no markers worst
    nothing = score_placement(none, ["set"])["set"]
    assert scores["cd"] < scores["up"] < nothing
    assert scores["up"] > 2 * scores["cd"]
