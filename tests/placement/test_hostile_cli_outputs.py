"""``robot-place`` and ``python -m placement.ecs`` under hostile arguments and output paths.

Device targets are FIFOs made in tmp_path: the suite may run as root, where an atomic rename
over /dev/null replaces the real device (it did, before outputs were checked).
"""

from __future__ import annotations

import math
import os

import numpy as np
import pytest

from placement import ecs
from placement.cli import main
from placement.occupancy import OccupancyMap
from placement.site import MarkerModel
from placement.visibility import visibility_batch, visibility_cells, visible_mask_for_points

SITE = str(ecs.BUNDLED_DIR / "site.yaml")


@pytest.fixture
def outs(tmp_path):
    (tmp_path / "dir.yaml").mkdir()
    (tmp_path / "dir.png").mkdir()
    os.mkfifo(tmp_path / "fifo.yaml")
    os.mkfifo(tmp_path / "fifo.png")
    os.mkfifo(tmp_path / "g_map.pgm")  # generate writes g.yaml + g_map.yaml + g_map.pgm
    return tmp_path


@pytest.mark.parametrize(
    "argv, words",
    [
        (["optimize", SITE, "-a", "gh", "-k", "3", "-o", "{d}/dir.yaml"], "is a directory"),
        (["optimize", SITE, "-a", "gh", "-k", "3", "-o", "{d}/fifo.yaml"], "not a regular file"),
        (["generate", "--seed", "1", "-o", "{d}/dir.yaml"], "is a directory"),
        (["generate", "--seed", "1", "-o", "{d}/fifo.yaml"], "not a regular file"),
        (["generate", "--seed", "1", "-o", "{d}/g.yaml"], "g_map.pgm: -o: exists and is not"),
        (["render", "cd.yaml", "-o", "{d}/dir.png"], "is a directory"),
        (["render", "cd.yaml", "-o", "{d}/fifo.png"], "not a regular file"),
        (["score", "{d}/fifo.yaml"], "placement"),
        (["optimize", SITE, "-a", "gh", "-k", "0", "-o", "{d}/o.yaml"], "-k"),
        (["optimize", SITE, "-a", "gh", "-k", "3", "--sample", "nan", "-o", "{d}/o.yaml"], "nan"),
        (["optimize", SITE, "-a", "sa", "-k", "3", "--param", "t0=NaN", "-o", "{d}/o.yaml"], "t0"),
        (["optimize", SITE, "-a", "hc", "-k", "3", "--seed", "-1", "-o", "{d}/o.yaml"], "--seed"),
        (["optimize", SITE, "-a", "hc", "-k", "3", "--sample-seed", "-2", "-o", "{d}/o"], "-seed"),
    ],
)
def test_bad_outputs_are_one_line_and_nothing_is_replaced(outs, capsys, argv, words):
    before = sorted(p.name for p in outs.iterdir())
    rc = main([a.format(d=outs) for a in argv] + ["--quiet"] * (argv[0] == "optimize"))
    err = capsys.readouterr().err
    assert rc == 2 and len(err.splitlines()) == 1 and words in err, err
    assert sorted(p.name for p in outs.iterdir()) == before  # no output, no temp file
    for name in ("fifo.yaml", "fifo.png", "g_map.pgm"):
        assert not (outs / name).is_file()  # still the FIFO


@pytest.mark.parametrize("argv", [["--bogus"], ["score"], ["optimize", SITE, "-k", "x"]])
def test_usage_errors_are_one_line(capsys, argv):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1 and "error:" in err and "usage:" not in err


def test_ecs_regenerator_bad_arguments_are_one_line(tmp_path, capsys):
    (tmp_path / "file").write_text("x")
    cases = [
        (["-o", str(tmp_path / "file")], "exists and is not a folder"),
        (["-o", str(tmp_path / "file" / "sub")], "cannot create the folder"),
        (["--placements", "--placements-dir", str(tmp_path / "file")], "--placements-dir"),
    ]
    for argv, words in cases:
        assert ecs.main(argv) == 2
        err = capsys.readouterr().err
        assert len(err.splitlines()) == 1 and words in err, err
    with pytest.raises(SystemExit) as stop:
        ecs.main(["--bogus"])
    err = capsys.readouterr().err
    assert stop.value.code == 2 and len(err.splitlines()) == 1 and "usage:" not in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file"]


def test_marker_a_rounding_error_off_its_cell_centre_sees_the_same_cells():
    """A ray from a cell centre through a wall corner: blocked by the corner rule.  A marker
    1e-12 m beside the centre (what a file round trip does) must give the same grid, or a
    saved placement scores differently from what the optimizer scored."""
    free = np.zeros((40, 40), bool)
    free[1:-1, 1:-1] = True
    free[21, 22] = False  # touches the diagonal from cell (20, 20) to (22, 22) at a corner
    occ = OccupancyMap.from_free_mask(free, 0.05)
    model = MarkerModel(alpha=math.pi, r=0.0, R=1.0)
    x, y = occ.cell_to_world(20, 20)
    exact = visibility_cells(occ, x, y, 0.0, model)
    exact_set = set(zip(*exact))
    assert (22, 22) not in exact_set and (22, 21) in exact_set  # the corner case is real
    for dx, dy in ((1e-12, 0.0), (0.0, -1e-12), (3e-15, 3e-15), (-1e-12, 1e-12)):
        moved = visibility_cells(occ, x + dx, y + dy, 0.0, model)
        assert set(zip(*moved)) == exact_set, (dx, dy)
        ip, br, bc = visibility_batch(occ, np.array([[x + dx, y + dy, 0.0]]), model)
        assert set(zip(br, bc)) == exact_set
        px, py = occ.cell_to_world(22, 22)
        assert not visible_mask_for_points(occ, x + dx, y + dy, 0.0, model, [px], [py])[0]
    # a real off-centre marker (a quarter cell away) is not moved onto the centre
    off = visibility_cells(occ, x + 0.0125, y, 0.0, model)
    assert set(zip(*off)) != exact_set


@pytest.mark.parametrize(
    "argv, words",
    [
        (["--runs", "1000000000"], "--runs"),
        (["--workers", "100000"], "--workers"),
        (["--dask", "tcp://127.0.0.1:1", "--dask-timeout", "nan"], "--dask-timeout"),
        (["--dask", "tcp://127.0.0.1:1", "--dask-timeout", "-1"], "--dask-timeout"),
        (["--dask", "bad addr", "--dask-timeout", "1"], "not a Dask scheduler address"),
        (["--dask", "foo://x", "--dask-timeout", "1"], "not a Dask scheduler address"),
    ],
)
def test_bad_sweep_arguments_are_one_line_and_make_no_folder(tmp_path, capsys, argv, words):
    rc = main(["sweep", "--maps", "0", "-o", str(tmp_path / "sw"), "-q", *argv])
    err = capsys.readouterr().err
    assert rc == 2 and len(err.splitlines()) == 1 and words in err, err
    assert not (tmp_path / "sw").exists()


def test_sweep_result_files_that_are_not_results_are_rerun(tmp_path):
    from placement.sweep import load_result

    (tmp_path / "deep.json").write_text("[" * 100_000 + "]" * 100_000)
    os.mkfifo(tmp_path / "fifo.json")  # reading it would block forever
    (tmp_path / "dir.json").mkdir()
    for name in ("deep.json", "fifo.json", "dir.json", "missing.json"):
        assert load_result(tmp_path / name) is None


def test_a_closed_stdout_is_a_quiet_exit_0(monkeypatch, capsys):
    """``robot-place candidates site.yaml | head -1``: BrokenPipeError is an OSError, but not
    an output failure to report."""
    import sys

    class Closed:
        def write(self, text):
            raise BrokenPipeError(32, "Broken pipe")

        def flush(self):
            pass

    monkeypatch.setattr(sys, "stdout", Closed())
    assert main(["candidates", SITE]) == 0
    assert capsys.readouterr().err == ""
