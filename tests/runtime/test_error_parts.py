"""``python -m runtime.compare.error_parts``: a waypoint's error split into the filter's error at
arrival and the arrival offset, per placement of a report folder, with the scorers' ρ."""

import json
import math
import shutil

import pytest

from placement.ecs import PLACEMENTS_DIR
from runtime.compare.error_parts import main, run_parts, waypoint_parts
from runtime.navigation.procedure import NavParams


def test_the_parts_of_one_waypoint_are_its_three_distances():
    p = waypoint_parts((1.0, 2.0), estimate=(1.3, 2.4, 0.5), truth=(1.0, 2.1, 0.4))
    assert p["error"] == pytest.approx(0.1)
    assert p["localization"] == pytest.approx(math.hypot(0.3, 0.3))
    assert p["arrival"] == pytest.approx(0.5)


def test_runs_give_parts_that_bound_the_error_and_match_the_fast_engine():
    from placement.placement_file import load_placement
    from runtime.simscore.runs import markers_tuple, run_batch

    path = PLACEMENTS_DIR / "uniform.yaml"
    (row,) = run_parts(str(path), [3])
    pl = load_placement(path)
    (ref,) = run_batch(pl.site, markers_tuple(pl.markers), [3])  # the same seeded run
    errors = {w["waypoint"]: w["error_m"] for w in ref["waypoints"] if w["waypoint"] > 0}
    assert row["ok"] == ref["ok"] and len(row["waypoints"]) == len(errors) > 0
    for w in row["waypoints"]:
        assert w["error"] == pytest.approx(errors[w["waypoint"]], abs=1e-4)
        assert w["error"] <= w["localization"] + w["arrival"] + 1e-9  # triangle inequality
        # accepted within reach_tolerance_m of the estimate, unless after max_legs legs
        assert w["arrival"] <= 0.2 + 1e-9 or w["legs"] >= NavParams().max_legs


def _report(tmp_path, labels):
    folder = tmp_path / "rep"
    (folder / "placements" / "ecs").mkdir(parents=True)
    for lab in labels:
        shutil.copy(PLACEMENTS_DIR / f"{lab}.yaml", folder / "placements" / "ecs" / f"{lab}.yaml")
        text = (folder / "placements" / "ecs" / f"{lab}.yaml").read_text()
        text = text.replace("site: ../sites/ecs/site.yaml", "site: bundled:ecs")
        (folder / "placements" / "ecs" / f"{lab}.yaml").write_text(text)
    scores = {"ecs": {lab: {"ekf": float(i)} for i, lab in enumerate(labels)}}
    (folder / "report.json").write_text(json.dumps({"scores": scores}))
    return folder


def test_a_report_folder_gives_parts_per_placement_and_correlations(tmp_path, capsys):
    folder = _report(tmp_path, ["cd", "uniform", "gh"])
    out_file = tmp_path / "parts.json"
    argv = ["--report", str(folder), "--seeds", "0,1", "--jobs", "1", "-o", str(out_file)]
    assert main([*argv, "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert json.loads(out_file.read_text()) == out
    assert set(out["placements"]) == {"ecs/cd", "ecs/uniform", "ecs/gh"}
    for m in out["placements"].values():
        assert m["runs"] == 2 and 0 < m["error_m"] <= m["localization_m"] + m["arrival_m"]
    c = out["correlations"]["ekf"]
    assert set(c) == {"error", "localization", "arrival"} and c["error"]["n"] == 3
    assert set(out["correlations_per_site"]) == {"ecs"}


@pytest.mark.parametrize(
    "setup, argv, needle",
    [
        (None, ["--seeds", "a-b"], "--seeds"),
        (None, ["--seeds", "0-5000"], "--seeds"),
        (None, ["--jobs", "0"], "--jobs"),
        ("no-report", [], "report.json"),
        ("no-placement", [], "placement"),
        ("bad-scores", [], "no mapping"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(tmp_path, capsys, setup, argv, needle):
    folder = _report(tmp_path, ["cd", "uniform", "gh"])
    if setup == "no-report":
        (folder / "report.json").unlink()
    if setup == "bad-scores":
        (folder / "report.json").write_text(json.dumps({"scores": {"ecs": {"cd": 3}}}))
    if setup == "no-placement":
        (folder / "placements" / "ecs" / "gh.yaml").unlink()
    out_file = tmp_path / "parts.json"
    assert main(["--report", str(folder), "-o", str(out_file), *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert needle in err and len(err.splitlines()) == 1
    assert not out_file.exists()
