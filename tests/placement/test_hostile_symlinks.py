"""Symlink loops where a file names another file: one line, exit 2, never a traceback.

``Path.resolve()`` raises ``RuntimeError: Symlink loop`` on a loop (Python 3.11-3.12), which
used to escape ``robot-place score``, ``candidates`` and ``robot-run --placement`` as a
traceback with exit 1, and ``robot-replay --out``/``--rerun``/``--export-tum`` the same way.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
import yaml

from placement.cli import main as place_main
from placement.occupancy import OccupancyMap
from runtime.cli.replay import main as replay_main
from runtime.cli.run import main as run_main

SAMPLE = Path(__file__).resolve().parents[2] / "recordings" / "sample" / "ecs-cd-s0.mcap"


@pytest.fixture()
def loops(tmp_path: Path) -> Path:
    """A room site and placement, plus files whose ``site:``, ``map:`` or ``image:`` is a loop."""
    free = np.zeros((30, 60), dtype=bool)
    free[3:27, 3:57] = True
    OccupancyMap.from_free_mask(free, 0.1).save(tmp_path / "room_map.yaml")
    os.symlink(tmp_path / "loop_b", tmp_path / "loop_a")
    os.symlink(tmp_path / "loop_a", tmp_path / "loop_b")
    route = [[1.0, 1.5], [5.0, 1.5]]
    site = {"map": "room_map.yaml", "route": route}
    (tmp_path / "site.yaml").write_text(yaml.safe_dump(site))
    (tmp_path / "site_maploop.yaml").write_text(yaml.safe_dump({**site, "map": "loop_a"}))
    meta = yaml.safe_load((tmp_path / "room_map.yaml").read_text())
    (tmp_path / "map_imgloop.yaml").write_text(yaml.safe_dump({**meta, "image": "loop_a"}))
    (tmp_path / "site_imgloop.yaml").write_text(yaml.safe_dump({**site, "map": "map_imgloop.yaml"}))
    for name, site_ref in (
        ("p_siteloop", "loop_a"),
        ("p_maploop", "site_maploop.yaml"),
        ("p_imgloop", "site_imgloop.yaml"),
    ):
        (tmp_path / f"{name}.yaml").write_text(yaml.safe_dump({"site": site_ref, "markers": []}))
    for suffix in (".mcap", ".rrd"):
        os.symlink(tmp_path / f"out{suffix}.b", tmp_path / f"out{suffix}")
        os.symlink(tmp_path / f"out{suffix}", tmp_path / f"out{suffix}.b")
    return tmp_path


def _one_line_exit_2(capsys, rc, *words):
    err = capsys.readouterr().err
    lines = [ln for ln in err.splitlines() if not ln.startswith("reading ")]
    assert rc == 2, err
    assert "Traceback" not in err and len(lines) == 1, err
    for w in words:
        assert w in lines[0], err


@pytest.mark.parametrize(
    ("name", "field"),
    [
        ("p_siteloop", "site: symlink loop"),
        ("p_maploop", "map: symlink loop"),
        ("p_imgloop", "image: symlink loop"),
    ],
)
def test_robot_place_score_and_robot_run_with_a_looped_reference(loops, capsys, name, field):
    placement = str(loops / f"{name}.yaml")
    _one_line_exit_2(capsys, place_main(["score", placement]), field)
    argv = ["--placement", placement, "--out", str(loops / "runs"), "--rerun", "off"]
    _one_line_exit_2(capsys, run_main(argv), field)
    assert not (loops / "runs").exists()


@pytest.mark.parametrize("name", ["site_maploop", "site_imgloop"])
def test_robot_place_candidates_with_a_looped_map(loops, capsys, name):
    _one_line_exit_2(capsys, place_main(["candidates", str(loops / f"{name}.yaml")]), "loop")


@pytest.mark.parametrize(
    "argv",
    [["--out", "out.mcap"], ["--rerun", "out.rrd"], ["--export-tum", "loop_a"]],
)
def test_robot_replay_outputs_that_are_symlink_loops(loops, capsys, argv):
    flag, name = argv
    rc = replay_main([str(SAMPLE), flag, str(loops / name), "--quiet"])
    _one_line_exit_2(capsys, rc, flag)
