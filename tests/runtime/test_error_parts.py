"""``python -m runtime.compare.error_parts``: a waypoint's error split into the filter's error at
arrival and the arrival offset, per placement of a report folder, with the scorers' ρ."""

import json
import math
import shutil

import pytest

from placement.ecs import PLACEMENTS_DIR
from plumbing.errors import InputError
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
    # the correction legs bring the robot within fine_tolerance_m (0.02 m) by its estimate,
    # bar the waypoints whose budget of corrections ran out (0.008 m on average on ECS)
    assert sum(w["arrival"] for w in row["waypoints"]) / len(row["waypoints"]) < 0.015


def test_robot_run_rows_carry_the_estimate_and_truth_of_each_arrival():
    from placement.placement_file import load_placement
    from runtime.simscore.agreement import run_engine

    pl = load_placement(PLACEMENTS_DIR / "uniform.yaml")
    (row,) = run_engine("robot-run", pl, [3], route_limit=2, poses=True)
    assert row["ok"] and row["reason"] and row["failed_at"] == -1
    (w0, w1) = row["waypoints"]
    assert w0["waypoint"] == 0 and w0["error_m"] == 0.0
    tx, ty = w1["truth"][:2]
    wx, wy = pl.site.waypoints[1][:2]
    assert w1["error_m"] == pytest.approx(math.hypot(tx - wx, ty - wy))
    assert len(w1["estimate"]) == 3 and w1["legs"] >= 1
    (plain,) = run_engine("robot-run", pl, [3], route_limit=2)
    assert "estimate" not in plain["waypoints"][1]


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
    assert set(c) == {"error", "localization", "arrival", "reached"} and c["error"]["n"] == 3
    assert set(out["correlations_per_site"]) == {"ecs"}
    assert out["engine"] == "fast" and out["navigation"]["fine_tolerance_m"] == 0.02
    # every run is kept, so a scorer can be correlated later: its parts give the means above
    runs = out["runs"]["ecs/uniform"]
    assert [r["seed"] for r in runs] == [0, 1]
    errs = [sum(w["error"] for w in r["waypoints"]) / len(r["waypoints"]) for r in runs]
    assert sum(errs) / 2 == pytest.approx(out["placements"]["ecs/uniform"]["error_m"])


def test_placements_added_to_the_folder_run_and_get_the_scorers_computed_here(tmp_path, capsys):
    folder = _report(tmp_path, ["cd", "uniform", "gh"])
    shutil.copy(
        folder / "placements" / "ecs" / "cd.yaml", folder / "placements" / "ecs" / "cd-copy.yaml"
    )
    argv = ["--report", str(folder), "--seeds", "0", "--jobs", "1", "--scorer", "set", "--json"]
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out["placements"]) == {"ecs/cd", "ecs/uniform", "ecs/gh", "ecs/cd-copy"}
    # the same markers run the same seeded world
    assert out["placements"]["ecs/cd-copy"] == out["placements"]["ecs/cd"]
    # ekf comes from the report (3 placements), set is computed for all four
    assert out["correlations"]["ekf"]["error"]["n"] == 3
    assert out["correlations"]["set"]["error"]["n"] == 4
    assert out["scorers_computed"] == ["set"]


@pytest.mark.parametrize(
    "setup, argv, needle",
    [
        (None, ["--seeds", "a-b"], "--seeds"),
        (None, ["--seeds", "0-5000"], "--seeds"),
        (None, ["--jobs", "0"], "--jobs"),
        ("no-report", [], "report.json"),
        ("no-placement", [], "placement"),
        ("bad-scores", [], "no mapping"),
        (None, ["--scorer", "no-such-scorer"], "no-such-scorer"),
        (None, ["--scorer", "sim"], "sim score"),
        (None, ["--engine", "warp"], "--engine"),
        (None, ["--filter", "kalman"], "--filter"),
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


def test_stored_runs_are_correlated_again_without_running(tmp_path, capsys, monkeypatch):
    folder = _report(tmp_path, ["cd", "uniform", "gh"])
    first = tmp_path / "first.json"
    argv = ["--report", str(folder), "--seeds", "0,1", "--jobs", "1"]
    assert main([*argv, "--json", "-o", str(first)]) == 0
    capsys.readouterr()
    import runtime.compare.error_parts as ep

    def no_runs(*_a, **_k):
        raise AssertionError("ran a placement")

    monkeypatch.setattr(ep, "run_parts", no_runs)
    argv2 = ["--report", str(folder), "--from", str(first), "--scorer", "set", "--json"]
    assert main(argv2) == 0
    out = json.loads(capsys.readouterr().out)
    old = json.loads(first.read_text())
    assert out["placements"] == old["placements"] and out["seeds"] == [0, 1]
    assert out["correlations"]["ekf"] == old["correlations"]["ekf"]
    assert out["correlations"]["set"]["error"]["n"] == 3 and out["runs_from"].endswith("first.json")
    # the scorers are correlated with the waypoints reached too
    assert "reached" in out["correlations"]["ekf"]


@pytest.mark.parametrize(
    "edit, needle",
    [
        (lambda d: "not json", "not a readable JSON"),
        (lambda d: {**d, "runs": None}, "no runs"),
        (lambda d: {**d, "engine": "warp"}, "engine"),
        (lambda d: {**d, "seeds": [0, "1"]}, "seeds"),
        (lambda d: {**d, "runs": {**d["runs"], "ecs/cd": {"a": 1}}}, "runs.ecs/cd"),
        (lambda d: _bad_part(d, float("nan")), "waypoints.0.error"),
        (lambda d: _bad_part(d, -1.0), "waypoints.0.error"),
        (lambda d: {**d, "runs": {"ecs/cd": d["runs"]["ecs/cd"]}}, "ecs/uniform"),
    ],
)
def test_a_bad_runs_file_is_one_line_and_exit_2(tmp_path, capsys, edit, needle):
    folder = _report(tmp_path, ["cd", "uniform", "gh"])
    good = {
        "engine": "fast",
        "seeds": [0],
        "runs": {
            f"ecs/{lab}": [{"seed": 0, "ok": True, "reached": 2, "waypoints": [
                {"waypoint": 1, "legs": 1, "error": 0.1, "localization": 0.1, "arrival": 0.01}
            ]}]
            for lab in ("cd", "uniform", "gh")
        },
    }  # fmt: skip
    bad = edit(good)
    path = tmp_path / "runs.json"
    path.write_text(bad if isinstance(bad, str) else json.dumps(bad))
    out_file = tmp_path / "out.json"
    assert main(["--report", str(folder), "--from", str(path), "-o", str(out_file)]) == 2
    err = capsys.readouterr().err.strip()
    assert needle in err and str(path) in err and len(err.splitlines()) == 1
    assert not out_file.exists()


def _bad_part(d, value):
    run = json.loads(json.dumps(d["runs"]["ecs/cd"][0]))
    run["waypoints"][0]["error"] = value
    return {**d, "runs": {**d["runs"], "ecs/cd": [run]}}


def test_the_thesis_filter_runs_are_its_own_and_say_so(tmp_path, capsys):
    from placement.placement_file import load_placement
    from runtime.simscore.runs import markers_tuple, run_batch

    folder = _report(tmp_path, ["cd", "uniform", "gh"])
    out_file = tmp_path / "thesis.json"
    argv = ["--report", str(folder), "--seeds", "2", "--jobs", "1", "--filter", "thesis"]
    assert main([*argv, "--json", "-o", str(out_file)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["filter"] == "thesis"
    pl = load_placement(folder / "placements" / "ecs" / "cd.yaml")
    (ref,) = run_batch(pl.site, markers_tuple(pl.markers), [2], "thesis")
    (row,) = out["runs"]["ecs/cd"]
    assert row["reached"] == ref["reached"] and row["ok"] == ref["ok"]
    # stored runs keep their filter
    assert main(["--report", str(folder), "--from", str(out_file), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["filter"] == "thesis"


def test_runs_stored_before_the_filter_was_a_plain_name_still_load(tmp_path):
    from runtime.compare.error_parts import load_runs

    run = {"seed": 0, "ok": True, "reached": 1, "waypoints": []}
    path = tmp_path / "old.json"
    old = {"engine": "fast", "seeds": [0], "filter": "range-bearing (the default)"}
    path.write_text(json.dumps({**old, "runs": {"ecs/cd": [run]}}))
    assert load_runs(path)["filter"] == "range-bearing"
    path.write_text(json.dumps({**old, "filter": "thesis (or so)", "runs": {}}))
    with pytest.raises(InputError, match="filter"):
        load_runs(path)
