"""``robot-place``: the commands on the bundled ECS site, and one-line errors for bad input."""

import json
import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest
import yaml

import codec
from placement.candidates import candidate_poses
from placement.cli import build_parser, command_modules, main
from placement.ecs import BUNDLED_DIR as ECS_DIR
from placement.placement_file import load_placement
from placement.site import load_site

ECS = ECS_DIR / "site.yaml"


def run(capsys, *argv):
    rc = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return rc, out, err


def one_line_error(capsys, *argv) -> str:
    rc, out, err = run(capsys, *argv)
    assert rc == 2, (out, err)
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, err
    return lines[0]


def test_help_lists_every_command_and_each_has_an_example(capsys):
    names = command_modules()
    assert {"generate", "candidates", "optimize", "score", "render", "sweep", "bench"} <= set(names)
    assert main(["--help"]) == 0
    top = capsys.readouterr().out
    for n in names:
        assert n in top
        assert main([n, "--help"]) == 0
        text = capsys.readouterr().out
        assert "example" in text and f"robot-place {n}" in text, n


def test_optimize_writes_a_loadable_placement_with_provenance(tmp_path, capsys):
    out = tmp_path / "gh.yaml"
    rc, stdout, err = run(
        capsys, "optimize", ECS, "-a", "gh", "-k", 6, "--sample", 0.05, "-o", out, "--json"
    )
    assert rc == 0, err
    summary = json.loads(stdout)
    assert "gh k=6" in err and "100.0%" in err  # progress went to stderr
    pl = load_placement(out)
    assert len(pl.markers) == 6
    assert all(codec.is_valid_id(m.id) for m in pl.markers)
    assert len({m.id for m in pl.markers}) == 6
    prov = pl.provenance
    assert prov["algorithm"] == "gh" and prov["scorer"] == "set"
    assert prov["sample_fraction"] == 0.05 and prov["seed"] == 0 and prov["k"] == 6
    assert prov["score"] == pytest.approx(summary["score"])
    # the markers are the chosen candidates
    cands = candidate_poses(load_site(ECS).map, 0.05)
    np.testing.assert_allclose(pl.poses(), cands[prov["candidate_indices"]], atol=1e-4)
    # and `score` gives back the recorded score exactly
    rc, stdout, _ = run(capsys, "score", out, "--json")
    assert rc == 0
    assert json.loads(stdout)["scores"]["set"] == pytest.approx(prov["score"], abs=1e-9)


def test_optimize_best_of_runs_is_reproducible(tmp_path, capsys):
    a, b = tmp_path / "a.yaml", tmp_path / "b.yaml"
    args = ["optimize", ECS, "-a", "cd", "-k", 5, "--sample", 0.05, "--runs", 3, "--seed", 4, "-q"]
    assert run(capsys, *args, "-o", a)[0] == 0
    assert run(capsys, *args, "-o", b)[0] == 0
    pa, pb = load_placement(a).provenance, load_placement(b).provenance
    assert pa["candidate_indices"] == pb["candidate_indices"]
    assert pa["run_seeds"] == [4, 5, 6]
    assert pa["score"] == min(pa["run_scores"])
    assert pa["seed"] == pa["run_seeds"][pa["run_scores"].index(pa["score"])]


def test_score_all_scorers_on_a_bundled_name_from_any_folder(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    rc, stdout, _ = run(capsys, "score", "uniform.yaml", "--scorer", "all", "--json")
    assert rc == 0
    data = json.loads(stdout)
    assert list(data["scores"]) == ["set", "thesis-count", "adjacent", "max-patch", "ekf"]
    assert 0.0 < data["scores"]["ekf"] < 1.0  # metres of expected position sigma
    assert data["scores"]["set"] == pytest.approx(data["provenance"]["score"])
    rc, stdout, _ = run(capsys, "score", "cd")
    assert rc == 0 and "set" in stdout and "= recorded score" in stdout


def test_candidates_json_matches_the_library(capsys):
    rc, stdout, _ = run(capsys, "candidates", ECS, "--sample", 0.05, "--json")
    assert rc == 0
    data = json.loads(stdout)
    cands = candidate_poses(load_site(ECS).map, 0.05)
    assert data["count"] == len(cands) == len(data["candidates"])
    assert data["candidates"][0]["x"] == pytest.approx(cands[0, 0], abs=1e-4)


def test_render_draws_map_grids_waypoints_and_markers(tmp_path, capsys):
    out = tmp_path / "cd.png"
    rc, _, err = run(capsys, "render", "cd.yaml", "-o", out)
    assert rc == 0, err
    img = cv2.imread(str(out))
    assert img is not None and img.shape[0] > 300 and img.shape[1] > 600
    b, g, r = (img[..., i].astype(int) for i in range(3))
    wall = (abs(b - 73) < 12) & (abs(g - 42) < 12) & (abs(r - 27) < 12)  # WALL colour (BGR)
    waypoint_red = (r > 190) & (g < 70) & (b < 70)
    outline_blue = (b > 180) & (r < 80) & (g > 70) & (g < 120)
    white = (b > 250) & (g > 250) & (r > 250)
    assert wall.mean() > 0.2
    assert waypoint_red.sum() > 14 * 10
    assert outline_blue.sum() > 500
    assert white.sum() > 20 * 10
    # no patches, no outlines, when there are no markers
    rc, _, _ = run(capsys, "render", "none.yaml", "-o", tmp_path / "none.png")
    img = cv2.imread(str(tmp_path / "none.png"))
    b, g, r = (img[..., i].astype(int) for i in range(3))
    assert ((b > 180) & (r < 80) & (g > 70) & (g < 120)).sum() == 0


# --- bad input: one line, exit 2, no output ------------------------------------------------------
@pytest.fixture()
def broken(tmp_path):
    (tmp_path / "bad.yaml").write_text("name: x\nroute: [[1, 2]\n")
    site = yaml.safe_load(ECS.read_text())
    site["map"] = str(ECS.parent / "site_map.yaml")
    (tmp_path / "site.yaml").write_text(yaml.safe_dump(site))
    m = yaml.safe_load((ECS.parent / "site_map.yaml").read_text())
    m["image"] = "missing.pgm"
    (tmp_path / "nomap_map.yaml").write_text(yaml.safe_dump(m))
    site["map"] = "nomap_map.yaml"
    (tmp_path / "nomap.yaml").write_text(yaml.safe_dump(site))
    return tmp_path


@pytest.mark.parametrize(
    "argv, expect",
    [
        (["optimize", "{d}/bad.yaml", "-a", "gh", "-k", "3"], "malformed YAML"),
        (["optimize", "{d}/nomap.yaml", "-a", "gh", "-k", "3"], "image: map image"),
        (["optimize", "{d}/site.yaml", "-a", "gh", "-k", "500", "--sample", "0.05"], "-k: k=500"),
        (["optimize", "{d}/site.yaml", "-a", "gh", "-k", "0"], "-k: must be a positive"),
        (["optimize", "{d}/site.yaml", "-a", "gh", "-k", "-2"], "-k: must be a positive"),
        (["optimize", "{d}/site.yaml", "-a", "annealing", "-k", "3"], "unknown algorithm"),
        (
            ["optimize", "{d}/site.yaml", "-a", "gh", "-k", "3", "--scorer", "nope"],
            "unknown scorer",
        ),
        (["optimize", "{d}/site.yaml", "-a", "gh", "-k", "3", "--sample", "0"], "--sample"),
        (["optimize", "{d}/site.yaml", "-a", "gh", "-k", "x"], "invalid int value"),
        (["optimize", "{d}/site.yaml", "-a", "gh", "-k", "3", "--param", "zz"], "--param"),
    ],
)
def test_bad_optimize_input_is_one_line_and_writes_nothing(broken, capsys, argv, expect):
    out = broken / "out.yaml"
    argv = [a.format(d=broken) for a in argv]
    line = one_line_error(capsys, *argv, "-o", out)
    assert expect in line
    assert not out.exists()
    assert sorted(p.name for p in broken.iterdir()) == [
        "bad.yaml",
        "nomap.yaml",
        "nomap_map.yaml",
        "site.yaml",
    ]


def test_bad_score_and_render_input(broken, capsys):
    (broken / "p.yaml").write_text("site: site.yaml\nmarkers: [{id: 2, x: 99, y: 1, theta: 0}]\n")
    assert "markers.0: marker at (99.00, 1.00) is off the map" in one_line_error(
        capsys, "score", broken / "p.yaml"
    )
    assert "unknown scorer" in one_line_error(capsys, "score", "cd.yaml", "--scorer", "x")
    assert "placement not found" in one_line_error(capsys, "score", broken / "none.yaml")
    assert ".png" in one_line_error(capsys, "render", "cd.yaml", "-o", broken / "x.jpg")
    assert "does not exist" in one_line_error(
        capsys, "render", "cd.yaml", "-o", broken / "no" / "x.png"
    )
    assert not (broken / "x.jpg").exists()


def test_console_script_reports_one_line_and_exit_2(tmp_path):
    exe = Path(sys.executable).with_name("robot-place")
    proc = subprocess.run(
        [str(exe), "optimize", str(ECS), "-a", "gh", "-k", "0", "-o", str(tmp_path / "o.yaml")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 2
    assert proc.stderr.strip().count("\n") == 0 and "-k" in proc.stderr
    assert "Traceback" not in proc.stderr and not (tmp_path / "o.yaml").exists()


def test_parser_structure_leaves_room_for_more_commands():
    p = build_parser()
    sub = next(a for a in p._actions if a.dest == "command")
    assert set(command_modules()) <= set(sub.choices)  # plus entry-point plug-ins, if any


def test_bench_command_prints_the_library_figures(monkeypatch, capsys):
    # The benchmark itself is placement.bench's (slow by nature); here only the command's wiring.
    from placement import bench

    fake = {"greedy": {"median_s": 0.2, "goal_s": 0.35}}
    seen = {}

    def run_bench(json=False, progress=None):
        seen["json"] = json
        progress("warming up")
        return fake

    monkeypatch.setattr(bench, "run_bench", run_bench)
    monkeypatch.setattr(bench, "format_bench", lambda res: f"greedy {res['greedy']['median_s']}")
    rc, out, err = run(capsys, "bench", "--json")
    assert rc == 0 and json.loads(out) == fake and seen["json"] is True
    assert "bench: warming up" in err
    rc, out, _ = run(capsys, "bench", "-q")
    assert rc == 0 and out.strip() == "greedy 0.2"


def test_generate_writes_a_site_that_loads_and_is_reproducible(tmp_path, capsys):
    a, b = tmp_path / "a" / "m.yaml", tmp_path / "b" / "m.yaml"
    a.parent.mkdir()
    b.parent.mkdir()
    assert run(capsys, "generate", "--seed", 5, "-o", a)[0] == 0
    assert run(capsys, "generate", "--seed", 5, "-o", b, "--json")[0] == 0
    for name in ("m.yaml", "m_map.yaml", "m_map.pgm"):
        assert (a.parent / name).read_bytes() == (b.parent / name).read_bytes()
    assert sorted(p.name for p in a.parent.iterdir()) == ["m.yaml", "m_map.pgm", "m_map.yaml"]
    site = load_site(a)
    assert site.map.resolution == pytest.approx(0.1) and len(site.waypoints) >= 2
    assert "--seed" in one_line_error(capsys, "generate", "--seed", -1, "-o", tmp_path / "x.yaml")
    assert "does not exist" in one_line_error(
        capsys, "generate", "--seed", 1, "-o", tmp_path / "nowhere" / "x.yaml"
    )
    assert not (tmp_path / "x.yaml").exists()
