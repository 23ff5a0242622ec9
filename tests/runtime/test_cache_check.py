"""python -m runtime.compare.cache_check: cached runs made again and compared, field for field."""

import json

import pytest

from placement.placement_file import load_placement
from runtime.compare import cache_check
from runtime.compare.outcomes import marker_key
from runtime.compare.run_cache import RunCache, Task
from runtime.simscore.runs import markers_tuple, run_batch


@pytest.fixture(scope="module")
def experiment(tmp_path_factory):
    """An experiment folder as robot-place experiment leaves it: a placement and two cached
    fast runs on a 3-point route (made by 'other code': the fingerprint is not this one)."""
    d = tmp_path_factory.mktemp("exp")
    bundled = load_placement("uniform.yaml")
    (d / "placements" / "ecs").mkdir(parents=True)
    lines = ["site: bundled:ecs", "markers:"]
    for m in bundled.markers:
        lines += [f"- id: {m.id}", f"  x: {m.x}", f"  y: {m.y}", f"  theta: {m.theta}"]
    (d / "placements" / "ecs" / "uniform.yaml").write_text("\n".join(lines) + "\n")
    pl = load_placement(d / "placements" / "ecs" / "uniform.yaml")
    cache = RunCache(d / "runs")
    fp = {"code": "0123456789abcdef", "config": "c", "commit": "old"}
    for seed in (0, 1):
        (row,) = run_batch(
            pl.site, markers_tuple(pl.markers), [seed], "range-bearing", {"route_limit": 3}
        )
        task = Task("fast", "ecs", "uniform", marker_key(pl.markers), "range-bearing", seed)
        cache.write(task, row, fp, 1.0, 1.0)
    return d


def _run(args, capsys):
    rc = cache_check.main(args)
    return rc, capsys.readouterr()


def test_runs_made_again_identically(experiment, capsys):
    rc, out = _run([str(experiment), "--fast", "2", "--robot-run", "0", "--json"], capsys)
    res = json.loads(out.out)
    assert rc == 0 and res["all_identical"]
    assert res["engines"]["fast"] == {"checked": 2, "identical": 2, "different": []}
    assert res["cached_code"] == {"0123456789abcdef": 2}


def test_a_run_that_differs_is_named_and_the_exit_is_1(experiment, tmp_path, capsys):
    import shutil

    d = tmp_path / "copy"
    shutil.copytree(experiment, d)
    (entry,) = (d / "runs").glob("fast/ecs/range-bearing/*/s1.json")
    data = json.loads(entry.read_text())
    data["row"]["waypoints"][-1]["error_m"] += 0.001  # what other code would have made
    entry.write_text(json.dumps(data))
    rc, out = _run([str(d), "--fast", "2", "--robot-run", "0"], capsys)
    assert rc == 1
    assert "1 of 2 made again identically" in out.out
    assert "different: fast/ecs/range-bearing/" in out.out and "/s1.json" in out.out


def test_bad_input_is_one_line_and_exit_2(experiment, tmp_path, capsys):
    rc, out = _run([str(tmp_path), "--fast", "1"], capsys)
    assert rc == 2 and "no run cache here" in out.err and len(out.err.strip().splitlines()) == 1
    import shutil

    d = tmp_path / "moved"
    shutil.copytree(experiment, d)
    pl = d / "placements" / "ecs" / "uniform.yaml"
    pl.write_text(pl.read_text().replace("- id: 2\n  x: ", "- id: 2\n  x: 1", 1))
    rc, out = _run([str(d), "--fast", "1", "--robot-run", "0"], capsys)
    assert rc == 2 and "uniform.yaml" in out.err and "markers" in out.err
    assert len(out.err.strip().splitlines()) == 1


def test_a_run_that_cannot_be_made_again_counts_as_different(experiment, monkeypatch, capsys):
    def broken(*a, **k):
        raise RuntimeError("lock-step pump stalled")

    monkeypatch.setattr(cache_check, "_remake", broken)
    rc, out = _run([str(experiment), "--fast", "1", "--robot-run", "0"], capsys)
    assert rc == 1
    assert "RuntimeError: lock-step pump stalled" in out.out


def test_odd_entry_names_are_skipped_and_a_dangling_entry_is_one_line(experiment, tmp_path, capsys):
    import shutil

    d = tmp_path / "odd"
    shutil.copytree(experiment, d)
    (folder,) = (d / "runs" / "fast" / "ecs" / "range-bearing").iterdir()
    for name in ("s007.json", "s\u00b2.json", "s\u0663.json", "notes.json"):
        (folder / name).write_text("not an entry")
    rc, out = _run([str(d), "--fast", "9", "--robot-run", "0", "--json"], capsys)
    assert rc == 0 and json.loads(out.out)["engines"]["fast"]["checked"] == 2
    (folder / "s5.json").symlink_to(folder / "gone.json")
    rc, out = _run([str(d), "--fast", "9", "--robot-run", "0"], capsys)
    assert rc == 2 and "s5.json" in out.err and len(out.err.strip().splitlines()) == 1


def test_bad_arguments_are_one_line(experiment, capsys):
    rc, out = _run([str(experiment), "--fast", "-1"], capsys)
    assert rc == 2 and "fast" in out.err and len(out.err.strip().splitlines()) == 1
    with pytest.raises(SystemExit) as e:
        cache_check.main([str(experiment), "--fast", "many"])
    assert e.value.code == 2 and len(capsys.readouterr().err.strip().splitlines()) == 1
