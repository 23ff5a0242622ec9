"""``robot-place sweep``: tables, the thesis check, resuming, and the Dask executor."""

import csv
import json
import os

import pytest

from placement.cli import main
from placement.executors import InlineExecutor, make_executor
from placement.sweep import SweepConfig, result_path, run_sweep, summarize, tasks

TINY = SweepConfig(maps=(0,), runs=2, sample_fraction=0.05, k_override=3)


def _scores(results):
    return {(r["map_id"], r["algorithm"], r["run"]): r["score"] for r in results}


def test_tasks_run_deterministic_algorithms_once():
    t = tasks(SweepConfig(maps=(0, 1), runs=3))
    per = {a: sum(1 for x in t if x.algorithm == a) for a in ("up", "hc", "sa", "cd", "gh")}
    assert per == {"up": 2, "hc": 6, "sa": 6, "cd": 6, "gh": 2}
    assert len({x.seed for x in t if x.algorithm == "hc"}) == 6


def test_tiny_sweep_writes_tables_plot_and_the_check(tmp_path, capsys):
    out = tmp_path / "sw"
    rc = main(
        [
            "sweep",
            "--maps",
            "0",
            "--runs",
            "2",
            "--sample",
            "0.05",
            "-k",
            "3",
            "--workers",
            "0",
            "-o",
            str(out),
        ]
    )
    stdout = capsys.readouterr().out
    assert rc == 0
    for name in (
        "scores.md",
        "scores.csv",
        "seconds.md",
        "seconds.csv",
        "sweep.png",
        "summary.json",
    ):
        assert (out / name).stat().st_size > 0, name
    md = (out / "scores.md").read_text()
    assert "| Map ID | # of Markers | UP | HC | SA | CD | GH |" in md
    assert "| 000 | 3 |" in md and "| ALL |" in md and "±" in md
    rows = list(csv.DictReader((out / "scores.csv").open()))
    assert [r["map_id"] for r in rows] == ["0", "ALL"]
    assert rows[0]["hc_n"] == "2" and rows[0]["gh_n"] == "1"
    summary = json.loads((out / "summary.json").read_text())
    assert summary["ran"] == 8 and summary["skipped"] == 0
    f = summary["finding"]
    assert set(f["ratios"]) == {"up/gh", "hc/gh", "sa/gh", "cd/gh"}
    assert isinstance(f["holds"], bool)
    assert "thesis finding" in stdout
    assert (out / "sweep.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_summary_ratios_and_check_from_known_numbers():
    # Table 4.1's ALL row: UP 6.79e3, HC 2.15e3, SA 3.47e3, CD 2.16e3, GH 2.09e3.
    table = {"up": 6790.0, "hc": 2150.0, "sa": 3470.0, "cd": 2160.0, "gh": 2090.0}
    res = [
        {"map_id": 0, "algorithm": a, "run": 0, "k": 19, "score": s, "seconds": 1.0}
        for a, s in table.items()
    ]
    s = summarize(res)
    assert s["finding"]["ratios"]["up/gh"] == pytest.approx(6790 / 2090)
    assert s["finding"]["holds"] is True
    bad = [dict(r, score=2000.0) if r["algorithm"] == "up" else r for r in res]
    assert summarize(bad)["finding"]["holds"] is False


def test_an_interrupted_sweep_keeps_its_results_and_a_rerun_skips_them(tmp_path):
    out = tmp_path / "sw"
    n_all = len(tasks(TINY))

    def interrupt_after_three(done, total):
        if done >= 3:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_sweep(TINY, out, InlineExecutor(), progress=interrupt_after_three)
    kept = sorted((out / "results").glob("*.json"))
    assert len(kept) == 3
    stamps = {p.name: p.stat().st_mtime_ns for p in kept}
    assert not list((out / "results").glob("*.tmp"))  # atomic writes: no half files

    res = run_sweep(TINY, out, InlineExecutor())
    assert res.skipped == 3 and res.ran == n_all - 3
    assert {p.name: p.stat().st_mtime_ns for p in kept} == stamps  # untouched
    assert len(res.results) == n_all

    # a corrupt result is rerun, the others are not
    victim = result_path(out, tasks(TINY)[0])
    victim.write_text("{not json")
    res2 = run_sweep(TINY, out, InlineExecutor())
    assert res2.ran == 1 and res2.skipped == n_all - 1
    assert _scores(res2.results) == _scores(res.results)

    # so is one made with another k (the k rule changed since)
    stale = result_path(out, tasks(TINY)[1])
    rec = json.loads(stale.read_text())
    stale.write_text(json.dumps(dict(rec, k_requested=rec["k_requested"] + 1)))
    res3 = run_sweep(TINY, out, InlineExecutor())
    redone = json.loads(stale.read_text())
    assert res3.ran == 1 and redone["k_requested"] == rec["k_requested"]
    assert redone["score"] == rec["score"] and redone["indices"] == rec["indices"]


def test_resuming_with_other_settings_is_refused(tmp_path, capsys):
    out = tmp_path / "sw"
    run_sweep(
        SweepConfig(maps=(0,), runs=1, algorithms=("gh",), sample_fraction=0.05, k_override=3), out
    )
    rc = main(
        [
            "sweep",
            "--maps",
            "0",
            "--runs",
            "1",
            "--algorithms",
            "gh",
            "--sample",
            "0.1",
            "-k",
            "3",
            "--workers",
            "0",
            "-o",
            str(out),
            "-q",
        ]
    )
    err = capsys.readouterr().err
    assert rc == 2 and "config.json" in err and "other settings" in err
    assert len(err.strip().splitlines()) == 1


@pytest.mark.parametrize(
    "argv, expect",
    [
        (["--maps", "3-1"], "--maps"),
        (["--maps", "x"], "--maps"),
        (["--runs", "0"], "--runs"),
        (["--algorithms", "gh,zz"], "unknown algorithm"),
        (["--scorer", "nope"], "unknown scorer"),
        (["-k", "0"], "-k"),
        (["--dask", "tcp://127.0.0.1:1", "--dask-timeout", "0.5"], "--dask"),
    ],
)
def test_bad_sweep_arguments(tmp_path, capsys, argv, expect):
    rc = main(["sweep", "-o", str(tmp_path / "sw"), "--workers", "0", "-q", *argv])
    err = capsys.readouterr().err
    assert rc == 2 and expect in err and len(err.strip().splitlines()) == 1


def test_same_results_on_local_processes_and_on_a_dask_cluster(tmp_path, capsys):
    from distributed import LocalCluster

    cfg = SweepConfig(
        maps=(0,), runs=1, algorithms=("gh", "cd", "up"), sample_fraction=0.05, k_override=3
    )
    inline = run_sweep(cfg, tmp_path / "inline")
    with make_executor(workers=1) as ex:
        local = run_sweep(cfg, tmp_path / "local", ex)
    with LocalCluster(
        n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None
    ) as cluster:
        rc = main(
            [
                "sweep",
                "--maps",
                "0",
                "--runs",
                "1",
                "--algorithms",
                "gh,cd,up",
                "--sample",
                "0.05",
                "-k",
                "3",
                "--dask",
                cluster.scheduler_address,
                "-o",
                str(tmp_path / "dask"),
                "--json",
                "-q",
            ]
        )
    out = json.loads(capsys.readouterr().out)
    assert rc == 0 and out["executor"].startswith("dask ")
    dask_scores = {
        (r["map_id"], r["algorithm"], r["run"]): r["score"]
        for r in (json.loads(p.read_text()) for p in (tmp_path / "dask" / "results").glob("*.json"))
    }
    assert _scores(inline.results) == _scores(local.results) == dask_scores
    assert len(dask_scores) == 3
    assert os.listdir(tmp_path / "dask" / "results")
