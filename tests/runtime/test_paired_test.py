"""``python -m runtime.compare.paired_test``: two placements on the same seeds, paired CIs."""

import json

import pytest

from placement.ecs import PLACEMENTS_DIR
from runtime.compare.paired_test import format_report, main
from runtime.compare.seed_list import parse_seeds


def test_two_placements_on_the_same_seeds_give_paired_differences(tmp_path, capsys):
    a, b = str(PLACEMENTS_DIR / "cd.yaml"), str(PLACEMENTS_DIR / "none.yaml")
    out_file = tmp_path / "t.json"
    argv = [a, b, "--seeds", "7,8", "--engine", "fast", "--jobs", "1", "-o", str(out_file)]
    assert main([*argv, "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert json.loads(out_file.read_text()) == out
    assert [r["seed"] for r in out["runs"]["a"]] == [r["seed"] for r in out["runs"]["b"]] == [7, 8]
    d = out["a_minus_b"]
    assert d["runs"] == [2, 2]
    # markers against none: fewer metres of error, at least as many waypoints
    sa, sb = out["summary"]["a"], out["summary"]["b"]
    assert d["mean_waypoint_error_m"]["diff"] == pytest.approx(
        sa["mean_waypoint_error_m"] - sb["mean_waypoint_error_m"], abs=1e-9
    )
    assert sa["mean_waypoint_error_m"] < sb["mean_waypoint_error_m"]
    assert d["reached"]["diff"] >= 0
    assert "a - b mean_waypoint_error_m" in format_report(out)


@pytest.mark.parametrize(
    "argv, needle",
    [
        (["--seeds", "9-3000"], "--seeds"),
        (["--engine", "warp"], "--engine"),
        (["--jobs", "0"], "--jobs"),
    ],
)
def test_bad_arguments_are_one_line_and_exit_2(tmp_path, capsys, argv, needle):
    a = str(PLACEMENTS_DIR / "cd.yaml")
    out_file = tmp_path / "t.json"
    assert main([a, a, "-o", str(out_file), *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert needle in err and len(err.splitlines()) == 1
    assert not out_file.exists()


def test_a_bad_placement_file_is_named_before_any_run(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("site: bundled:ecs\nmarkers: [{id: 5, x: nan, y: 1, theta: 0}]\n")
    assert main([str(bad), str(PLACEMENTS_DIR / "cd.yaml"), "--engine", "fast"]) == 2
    err = capsys.readouterr().err.strip()
    assert "bad.yaml" in err and len(err.splitlines()) == 1


def test_seed_lists():
    assert parse_seeds("3-5") == [3, 4, 5] and parse_seeds("1,4") == [1, 4]
    for bad in ("", "a", "5-2", "-1", "0-1000"):
        with pytest.raises(Exception, match="seeds"):
            parse_seeds(bad)


def test_an_unwritable_output_is_refused_before_any_run(tmp_path, capsys):
    a = str(PLACEMENTS_DIR / "cd.yaml")
    assert main([a, a, "--engine", "fast", "-o", str(tmp_path)]) == 2  # a directory
    err = capsys.readouterr().err.strip()
    assert "directory" in err and len(err.splitlines()) == 1
    with pytest.raises(Exception, match="twice"):
        parse_seeds("3,3")


@pytest.mark.parametrize("module", ["paired_test", "error_parts"])
def test_usage_errors_are_one_line(capsys, module):
    import importlib

    cmd = importlib.import_module(f"runtime.compare.{module}")
    argv = ["a", "b", "--jobs", "x"] if module == "paired_test" else ["--jobs", "x"]
    with pytest.raises(SystemExit) as e:
        cmd.main(argv)
    assert e.value.code == 2
    err = capsys.readouterr().err.strip()
    assert "--jobs" in err and len(err.splitlines()) == 1
