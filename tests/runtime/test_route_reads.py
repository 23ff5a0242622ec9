"""python -m runtime.simscore.route_reads: robot-run's renderer and detector against the fast
sensor along a route."""

from __future__ import annotations

import json

import pytest

from placement.placement_file import load_placement
from runtime.simscore.route_reads import main, route_poses, route_reads


def test_route_poses_step_along_each_leg():
    poses = route_poses([(0.0, 0.0), (1.0, 0.0), (1.0, 0.5)], 0.4)
    xy = [c for p in poses for c in p[:2]]
    assert xy == pytest.approx([0.0, 0.0, 0.4, 0.0, 0.8, 0.0, 1.0, 0.0, 1.0, 0.4])
    assert [p[2] for p in poses] == pytest.approx([0.0, 0.0, 0.0, 1.5708, 1.5708], abs=1e-4)


def test_the_detector_reads_what_the_fast_sensor_predicts_on_the_first_leg():
    out = route_reads(load_placement("cd.yaml"), step=1.0, waypoints=2)
    a = out["predicted"]
    assert out["poses"] == 4 and out["cameras"] == 5
    assert a["sightings"] >= 5  # markers in view of the first leg's cameras
    # the detector reads nearly all sightings the table is sure of, as the table expects
    assert a["read"] >= 0.75 * a["expected"]
    assert len(out["missed_visible_fraction"]) == a["sightings"] - a["read"]


def test_bad_step_and_bad_placement_are_one_line_exit_2(tmp_path, capsys):
    assert main(["cd.yaml", "--step", "nan"]) == 2
    assert main([str(tmp_path / "missing.yaml")]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 2 and "step" in err[0] and "missing.yaml" in err[1]


def test_json_output(capsys):
    assert main(["cd.yaml", "--step", "2.0", "--waypoints", "2", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["sheet_rule"] == "new" and out["poses"] == 2
