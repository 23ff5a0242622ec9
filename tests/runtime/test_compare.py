"""robot-place compare / experiment on small sets (registered from runtime by entry points)."""

from __future__ import annotations

import json
from pathlib import Path

from placement.cli import main as place_main
from runtime.replay.metrics import whisker_stats

SAMPLE = Path(__file__).resolve().parents[2] / "recordings" / "sample" / "ecs-cd-s0.mcap"
SCORERS = {"set", "thesis-count", "adjacent", "max-patch", "sim"}


def test_compare_simulated_small_set(tmp_path, capsys):
    out = tmp_path / "rep"
    argv = ["compare", "--simulate", "3", "--engine", "fast", "--waypoints", "4"]
    argv += ["--placements", "none.yaml", "uniform.yaml", "--sim-runs", "1", "--workers", "0"]
    argv += ["-o", str(out), "-q", "--json"]
    assert place_main(argv) == 0
    rep = json.loads(capsys.readouterr().out)
    assert set(rep["outcomes"]) == {"none", "uniform"}
    for lab, o in rep["outcomes"].items():
        assert set(rep["scores"][lab]) == SCORERS
        assert o["runs"] == 3 and len(o["per_waypoint"]) == 4
        w = whisker_stats(o["reached"])
        assert o["reached_whiskers"]["q1"] == w.q1 and o["reached_whiskers"]["median"] == w.median
        assert [r["seed"] for r in rep["runs"][lab]] == [0, 1, 2]  # same worlds per placement
    # g' of no markers is the whole free area at every waypoint: far worse than uniform
    assert rep["scores"]["none"]["set"] > rep["scores"]["uniform"]["set"]
    assert set(rep["correlations"]) == SCORERS
    for f in ("report.md", "report.json", "reached.png", "errors.png"):
        assert (out / f).stat().st_size > 200
    assert (out / "reached.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    md = (out / "report.md").read_text()
    assert "| uniform | ecs | 20 |" in md and "Tables E.1" in md
    assert rep["placements"]["uniform"]["site"] == "ecs"
    assert "\n| start | " in md and "\n| 1 | " in md  # Table E rows by route index


def test_compare_recordings_grouped_by_placement(tmp_path, capsys):
    """The committed sample and a copy cut short by a crash: one placement, two runs."""
    cut = tmp_path / "cut.mcap"
    data = SAMPLE.read_bytes()
    cut.write_bytes(data[: int(len(data) * 0.6)])
    out = tmp_path / "rep"
    argv = ["compare", str(SAMPLE), str(cut), "--sim-runs", "0", "-o", str(out), "-q", "--json"]
    assert place_main(argv) == 0
    rep = json.loads(capsys.readouterr().out)
    assert len(rep["outcomes"]) == 1
    (lab,) = rep["outcomes"]
    runs = rep["runs"][lab]
    assert sorted(r["ok"] for r in runs) == [False, True]
    cut_row = next(r for r in runs if not r["ok"])
    assert cut_row["truncated"] and cut_row["reached"] < 2
    o = rep["outcomes"][lab]
    assert o["completed"] == 1 and o["runs"] == 2
    assert set(rep["scores"][lab]) == SCORERS - {"sim"}
    assert place_main(["compare", "-o", str(tmp_path / "r3"), "-q"]) == 2  # nothing to compare
    assert "give recordings" in capsys.readouterr().err


def test_experiment_smoke(tmp_path, capsys):
    out = tmp_path / "exp"
    argv = ["experiment", "--runs", "1", "--goal-runs", "2", "--opt-runs", "1", "--sim-runs", "1"]
    argv += ["--opt-evals", "2", "--workers", "0", "--waypoints", "3", "-o", str(out), "-q"]
    assert place_main(argv) == 0
    text = capsys.readouterr().out
    assert "thesis ordering reproduced" in text
    md = (out / "report.md").read_text()
    assert "## The thesis's ordering" in md and "## Goal test" in md
    rep = json.loads((out / "report.json").read_text())
    assert {"none", "uniform", "cd", "up-sim", "hc-sim"} <= set(rep["outcomes"])
    assert (out / "placements" / "up-sim.yaml").is_file()
    g = rep["experiment"]["goal"]
    assert g["runs"] == 2 and "ci_completed_rate" in g


def test_compare_refuses_placements_from_different_sites(tmp_path, capsys):
    from runtime.pipeline.short_site import write_short_site

    other = write_short_site(tmp_path / "short")
    argv = ["compare", "--simulate", "1", "--engine", "fast", "--placements", "cd.yaml"]
    argv += [str(other), "--sim-runs", "0", "-o", str(tmp_path / "rep"), "-q"]
    assert place_main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--allow-mixed-sites" in err and "different sites" in err
    assert not (tmp_path / "rep").exists()  # refused before any run


def test_compare_is_a_library_call_with_typed_options(tmp_path):
    """No argparse namespace: the options dataclass in, the report, groups and sites out; bad
    options are the same one-line InputError the command prints."""
    import pytest

    from plumbing.errors import InputError
    from runtime.compare.comparison import compare
    from runtime.compare.options import CompareOptions, ExperimentOptions

    said = []
    res = compare(
        CompareOptions(recordings=[SAMPLE], sim_runs=0, output=tmp_path / "rep"), said.append
    )
    (lab,) = res.groups
    assert res.report["outcomes"][lab]["runs"] == 1 and res.sites[lab].startswith("ecs (")
    assert Path(res.report["files"]["markdown"]).is_file()
    for bad, field in ((CompareOptions(), "compare"),
                       (CompareOptions(simulate=0), "--simulate"),
                       (CompareOptions(simulate=1, engine="warp"), "--engine"),
                       (ExperimentOptions(goal_runs=1), "--goal-runs")):  # fmt: skip
        with pytest.raises(InputError) as err:
            bad.check()
        assert err.value.field == field
