"""``robot-place experiment --design``: a declared experiment on tiny numbers (fast engine, two
waypoints, two seeds), its run cache, plan, partial report and bad input."""

from __future__ import annotations

import json

import pytest

from placement.cli import main as place_main
from plumbing.errors import InputError
from runtime.compare.run_cache import RunCache, Task

DESIGN = """\
sites:
  ecs: {site: ecs, k: 20}
placements: [none, uniform, gh-ekf]
filters: [range-bearing]
engines: [fast]
seeds: 2
held_out: {seeds: 2, seed0: 5000, filters: [range-bearing]}
scorers: [set, ekf, sim]
sim: {filter: range-bearing, runs: 1, seed0: 1000}
estimate_s:
  fast: {ecs: 12}
"""
ROW = {
    "seed": 3, "ok": True, "reason": "all waypoints reached", "failed_at": -1, "reached": 2,
    "n_waypoints": 2, "bumps": 0, "legs": 3,
    "waypoints": [{"waypoint": 0, "error_m": 0.0, "bumps": 0, "legs": 0},
                  {"waypoint": 1, "error_m": 0.12, "bumps": 0, "legs": 3}],
}  # fmt: skip


def _run(args, capsys):
    rc = place_main(["experiment", *args])
    out = capsys.readouterr()
    return rc, out.out, out.err


def test_run_cache_round_trip_stale_and_corrupt(tmp_path):
    cache = RunCache(tmp_path)
    task = Task("fast", "ecs", "uniform", "abc123", "range-bearing", 3)
    fp = {"code": "c1", "config": "k1", "commit": "deadbee"}
    assert cache.read(task, fp) is None
    path = cache.write(task, ROW, fp, wall_s=1.5, cpu_s=1.2)
    assert path == tmp_path / "fast/ecs/range-bearing/uniform-abc123/s3.json"
    got = cache.read(task, fp)
    assert not got.stale and got.row["reached"] == 2 and got.cost["cpu_s"] == 1.2
    assert got.cost["filter_s"] is None  # an entry without it (as before it was recorded)
    cache.write(task, ROW, fp, wall_s=1.5, cpu_s=1.2, filter_s=0.61234)
    assert cache.read(task, fp).cost["filter_s"] == 0.6123
    cache.write(task, ROW, fp, wall_s=1.5, cpu_s=1.2)
    assert cache.read(task, dict(fp, code="c2")).stale  # other code: never mixed in
    assert cache.read(task, dict(fp, config="k2")).stale  # other settings
    assert not cache.read(task, dict(fp, commit="other")).stale  # a docs-only commit
    other = Task("fast", "ecs", "uniform", "abc123", "thesis", 3)
    cache.path(other).parent.mkdir(parents=True)
    cache.path(other).write_bytes(path.read_bytes())  # an entry copied to the wrong place
    with pytest.raises(InputError, match="key.filter"):
        cache.read(other, fp)
    text = path.read_text()
    for bad in (text[:100], "[1, 2]", text.replace('"reached": 2', '"reached": 9'),
                text.replace("0.12", "NaN")):  # fmt: skip
        path.write_text(bad)
        with pytest.raises(InputError) as err:
            cache.read(task, fp)
        assert str(path) in str(err.value) and "\n" not in str(err.value)


def test_design_experiment_plans_runs_caches_and_reports(tmp_path, capsys):
    design = tmp_path / "design.yaml"
    design.write_text(DESIGN)
    out = tmp_path / "exp"
    base = ["--design", str(design), "--waypoints", "2", "--jobs", "2", "-o", str(out)]
    rc, stdout, _ = _run([*base, "--dry-run"], capsys)
    assert rc == 0 and "fast" in stdout and "6 runs: 0 cached, 6 to run" in stdout
    assert "h wall" in stdout and not out.exists()  # the plan writes nothing

    rc, stdout, err = _run(base, capsys)
    assert rc == 0, err
    assert "fast 6/6 ecs" in err and "left ~" in err  # progress per finished run
    rep = json.loads((out / "report.json").read_text())
    assert rep["expected"] == 10 and rep["present"] == 10 and rep["missing"] == 0
    assert rep["command"].startswith("robot-place experiment --design")
    assert rep["commit"] and rep["code"] and rep["design"]["engines"] == ["fast"]
    assert set(rep["scores"]["ecs"]["gh-ekf"]) == {"set", "ekf", "sim"}
    # ekf optimized by greedy on ekf scores lower on ekf than uniform, and none worst
    sc = rep["scores"]["ecs"]
    assert sc["gh-ekf"]["ekf"] < sc["uniform"]["ekf"] < sc["none"]["ekf"]
    corr = rep["correlations"]["fast"]["range-bearing"]["ekf"]["mean_waypoint_error_m"]
    assert corr["n"] == 3 and "spearman_ci" in corr
    choice = json.loads((out / "held_out.json").read_text())
    assert choice["per_site"]["ecs"] in ("gh-ekf",)  # the only cheap-optimized placement
    (test,) = rep["held_out"]["tests"].values()
    assert test["runs"] == [2, 2] and test["mean_waypoint_error_m"]["n"] == 2
    md = (out / "report.md").read_text()
    assert "Runs in the cache: 10 of 10" in md and "## Goals" in md
    # the design names the scorer of the ρ goal (default: ekf)
    assert rep["goals"][0]["goal"].startswith("ekf |ρ| with the mean waypoint error")
    assert (out / "scorers.png").read_bytes()[:4] == b"\x89PNG"
    assert (out / "placements" / "ecs" / "gh-ekf.yaml").is_file()
    entries = sorted((out / "runs").rglob("s*.json"))
    assert len(entries) == 10

    # a rerun skips every cached run; the report from a partial cache says what is missing
    rc, stdout, err = _run(base, capsys)
    assert rc == 0 and "6 runs: 6 cached, 0 to run" in err and "fast 1/" not in err
    entries[0].unlink()
    rc, stdout, _ = _run([*base, "--report-only", "-q"], capsys)
    assert rc == 0 and "9 of 10 runs, 1 missing" in stdout
    assert "Runs in the cache: 9 of 10 (1 missing)" in (out / "report.md").read_text()

    # a run from other code is refused in one line, never mixed in
    e = entries[1]
    e.write_text(e.read_text().replace(json.loads(e.read_text())["fingerprint"]["code"], "0" * 16))
    rc, _, err = _run([*base, "-q"], capsys)
    assert rc == 2 and err.count("\n") == 1 and "other code or settings" in err
    assert "Traceback" not in err
    # a corrupt cache file: one line, exit 2
    e.write_text("{not json")
    rc, _, err = _run([*base, "-q"], capsys)
    assert rc == 2 and err.count("\n") == 1 and "corrupt cache file" in err and str(e) in err


@pytest.mark.parametrize(
    ("edit", "field"),
    [
        (("[none, uniform, gh-ekf]", "[none, uniform, warp-set]"), "placements.2"),
        (("[none, uniform, gh-ekf]", "[none, gh-ekf]"), "placements"),
        (("[set, ekf, sim]", "[set, nope]"), "scorers.1"),
        (("[set, ekf, sim]", "[set, ekf, sim]\ngoal_scorer: adjacent"), "goal_scorer"),
        (("site: ecs,", "site: mars,"), "sites.ecs.site"),
        (("filters: [range-bearing]\nengines", "filters: [kalman]\nengines"), "filters.0"),
        (("engines: [fast]", "engines: [warp]"), "engines.0"),
        (("seeds: 2\nheld", "seeds: -1\nheld"), "seeds"),
    ],
)
def test_bad_design_is_one_line_and_exit_2(tmp_path, capsys, edit, field):
    design = tmp_path / "design.yaml"
    design.write_text(DESIGN.replace(*edit))
    rc, _, err = _run(["--design", str(design), "--dry-run", "-o", str(tmp_path / "x")], capsys)
    assert rc == 2 and err.count("\n") == 1 and f"{design}: {field}:" in err


@pytest.mark.parametrize(
    ("argv", "field"),
    [
        (["--engine", "robot-run"], "--engine"),  # the classic mode's flag, not --engines
        (["--runs", "3"], "--runs"),
        (["--seeds", "0"], "--seeds"),
        (["--jobs", "0"], "--jobs"),
    ],
)
def test_bad_design_options_are_one_line_and_exit_2(tmp_path, capsys, argv, field):
    rc, _, err = _run(["--design", *argv, "--dry-run", "-o", str(tmp_path / "x")], capsys)
    assert rc == 2 and err.count("\n") == 1 and f"<arg>: {field}:" in err


def test_code_fingerprint_follows_behaviour_files_not_report_files(tmp_path, monkeypatch):
    from runtime.compare import fingerprint as fpm

    for rel in ("runtime/navigation/procedure.py", "runtime/compare/report.py", "codec/a.npz",
                "docs/x.md", "placement/commands/score.py"):  # fmt: skip
        (tmp_path / rel).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / rel).write_text("v1")
    monkeypatch.setattr(fpm, "ROOT", tmp_path)
    h = fpm.code_hash.__wrapped__
    base = h()
    for rel in ("runtime/compare/report.py", "docs/x.md", "placement/commands/score.py"):
        (tmp_path / rel).write_text("v2")
        assert h() == base, rel  # reporting, docs, CLI: the runs are the same
    for rel in ("runtime/navigation/procedure.py", "codec/a.npz"):
        (tmp_path / rel).write_text("v2")
        assert h() != base, rel  # what a run does, or the data it loads
        base = h()
    settings = fpm.run_settings("fast", "thesis", "ecs (x)", None)
    assert fpm.config_hash(settings) != fpm.config_hash(dict(settings, waypoints=3))
    assert (
        settings["filter_config"]
        != fpm.run_settings("fast", "range-bearing", "e", None)["filter_config"]
    )


def test_code_fingerprint_ignores_comments_and_docstrings(tmp_path, monkeypatch):
    from runtime.compare import fingerprint as fpm

    src = tmp_path / "runtime" / "x.py"
    src.parent.mkdir(parents=True)
    src.write_text('"""Doc."""\n\ndef f():\n    """What f does."""\n    return 1  # one\n')
    monkeypatch.setattr(fpm, "ROOT", tmp_path)
    base = fpm.code_hash.__wrapped__()
    src.write_text('"""Other doc."""\n\ndef f():\n    """Reworded."""\n    return 1  # uno\n')
    assert fpm.code_hash.__wrapped__() == base
    src.write_text('"""Doc."""\n\ndef f():\n    return 2\n')
    assert fpm.code_hash.__wrapped__() != base


def test_a_failed_robot_run_is_named_and_not_cached(tmp_path):
    """robot-run refusing its input (exit 2) is not an outcome: no cache entry, one line."""
    from types import SimpleNamespace

    from placement.placement_file import load_placement
    from runtime.compare.study_runs import RunContext, run_tasks

    pl = load_placement("uniform.yaml")
    broken = SimpleNamespace(path=tmp_path / "missing.yaml", markers=pl.markers)
    fp = {("robot-run", "ecs", "range-bearing"): {"code": "c", "config": "k", "commit": "x"}}
    cache = RunCache(tmp_path / "runs")
    ctx = RunContext(cache, {"ecs": pl.site}, {("ecs", "uniform"): broken}, fp, 2, 1, 0, tmp_path)
    said = []
    task = Task("robot-run", "ecs", "uniform", "k1", "range-bearing", 0)
    errors = run_tasks(ctx, [task], said.append)
    assert len(errors) == 1 and "robot-run exit 2" in errors[0] and "missing.yaml" in errors[0]
    assert not cache.path(task).exists() and not any("trying again" in s for s in said)
    assert "ERROR" in said[-1]


@pytest.mark.slow
def test_design_with_robot_run_caches_its_cost_and_compares_the_engines(tmp_path, capsys):
    """One robot-run (full simulator, two waypoints) and the fast run of the same cell."""
    design = tmp_path / "design.yaml"
    design.write_text(
        "sites:\n  ecs: {site: ecs, k: 20}\nplacements: [uniform]\n"
        "filters: [range-bearing]\nengines: [robot-run, fast]\nseeds: 1\nscorers: [set]\n"
    )
    out = tmp_path / "exp"
    argv = ["--design", str(design), "--waypoints", "2", "--phase", "main", "-o", str(out)]
    rc, _, err = _run([*argv, "-q"], capsys)
    assert rc == 0, err
    (entry,) = (out / "runs" / "robot-run").rglob("s0.json")
    cached = json.loads(entry.read_text())
    assert cached["row"]["reached"] == 2 and cached["key"]["filter"] == "range-bearing"
    assert cached["cost"]["cpu_s"] > 1.0 and cached["cost"]["wall_s"] > 1.0
    assert not list((out / "recordings").rglob("*.mcap"))  # read into the row, then removed
    (fast_entry,) = (out / "runs" / "fast").rglob("s0.json")
    fast_cost = json.loads(fast_entry.read_text())["cost"]
    assert 0.0 < fast_cost["filter_s"] < fast_cost["cpu_s"]  # the filter's part is recorded
    rep = json.loads((out / "report.json").read_text())
    sp = rep["speed"]["ecs"]
    assert sp["cells"] == 1 and sp["ratio_median_cpu"] > 1.0  # the fast engine is faster
    # the bound the shared filter sets: robot-run's CPU over the fast run's filter seconds
    assert sp["fast"]["median_filter_s"] == fast_cost["filter_s"]
    assert sp["ratio_cpu_ceiling"] == pytest.approx(
        sp["robot-run"]["median_cpu_s"] / fast_cost["filter_s"]
    )
    assert sp["ratio_cpu_ceiling"] > sp["ratio_median_cpu"]
    assert "no fast engine running it passes" in (out / "report.md").read_text()
    # one cell: its own ratio is the ratio of the medians
    assert sp["ratio_paired_median_cpu"] == pytest.approx(sp["ratio_median_cpu"])
    assert "the median of each run's own ratio" in rep["goals"][2]["detail"]
    assert "fast engine" in rep["goals"][2]["goal"] and rep["goals"][2]["status"] in (
        "met",
        "missed",
    )
