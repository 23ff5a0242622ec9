"""Smoke test: robot-run drives the simulated robot on a site made by ``robot-place site`` from a
real SLAM map (the bundled ACES map), with markers placed by ``robot-place optimize``.

The whole chain a user with their own map goes through: map + route CSV -> site -> placement
-> a simulated run (rendered frames, the real detector, the default filter) that reaches its
waypoint."""

from __future__ import annotations

import json

import pytest

from placement.bundled_maps import bundled_map
from placement.cli import main as place_main
from runtime.cli.run import main as run_main

ROUTE = "x,y\n11.0,31.1\n14.5,31.1\n18.0,31.05\n"  # the ACES west hallway, eastward


@pytest.mark.slow
def test_robot_run_on_a_site_made_from_the_aces_map(tmp_path, capsys):
    (tmp_path / "route.csv").write_text(ROUTE)
    site = tmp_path / "aces-west.yaml"
    argv = ["site", str(bundled_map("aces")), "--route", str(tmp_path / "route.csv")]
    assert place_main([*argv, "-o", str(site)]) == 0
    placement = tmp_path / "gh.yaml"
    argv = ["optimize", str(site), "-a", "gh", "-k", "4", "--sample", "0.05", "--scorer", "ekf"]
    assert place_main([*argv, "-o", str(placement), "-q"]) == 0
    capsys.readouterr()
    summary = tmp_path / "s.json"
    rc = run_main(
        ["--placement", str(placement), "--waypoints", "2", "--rerun", "off", "--quiet",
         "--no-frames", "--out", str(tmp_path / "runs"), "--summary-json", str(summary)]
    )  # fmt: skip
    assert rc == 0, capsys.readouterr().err
    s = json.loads(summary.read_text())
    assert s["ok"] and s["reached"] == 2, s["reason"]
    assert s["waypoints"][1]["true_distance_to_waypoint_m"] < 0.5
    assert s["counters"]["snapshots"] > 0


@pytest.mark.parametrize("map_name", ["warehouse", "depot"])
def test_the_fast_engine_completes_an_auto_route(tmp_path, capsys, map_name):
    """``--route auto`` makes a route the robot can drive, not one that merely passes the
    geometric check: the fast engine (robot-run's robot, the default filter) completes it
    with no bump, on two seeds.  The first version's routes passed 1-4 cm beyond the radius
    by its own measure (less, to the walls' squares), and every such run ended in 10 bumps
    within the first few waypoints."""
    from placement.placement_file import load_placement
    from runtime.simscore.runs import markers_tuple, run_batch

    site = tmp_path / f"{map_name}.yaml"
    argv = ["site", str(bundled_map(map_name)), "--route", "auto", "--waypoints", "8"]
    assert place_main([*argv, "-o", str(site)]) == 0
    placement = tmp_path / "gh.yaml"
    argv = ["optimize", str(site), "-a", "gh", "-k", "12", "--scorer", "ekf-measured-waypoints"]
    assert place_main([*argv, "-o", str(placement), "-q"]) == 0
    capsys.readouterr()
    pl = load_placement(placement)
    rows = run_batch(pl.site, markers_tuple(pl.markers), [910, 911], "range-bearing", {})
    for r in rows:
        assert r["ok"] and r["reached"] == r["n_waypoints"] == len(pl.site.waypoints), r["reason"]
        assert r["bumps"] == 0, r["bumps"]
