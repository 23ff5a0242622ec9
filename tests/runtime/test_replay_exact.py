"""robot-replay reproduces the live run (within REPRODUCE_TOL on any CPU), and its outputs agree
with its report."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from runtime.cli.replay import main
from runtime.replay.engine import replay_filter
from runtime.replay.inputs import load_inputs
from runtime.replay.metrics import associate, ate_rmse, read_tum
from runtime.replay.report import REPRODUCE_TOL

SAMPLE = Path(__file__).resolve().parents[2] / "recordings" / "sample" / "ecs-cd-s0.mcap"


@pytest.fixture(scope="module")
def inputs():
    return load_inputs(SAMPLE)


def test_same_filter_same_seed_same_estimates(inputs):
    run = replay_filter(inputs)  # the recording's own filter config and seed
    assert len(run.t) == len(inputs.recording.estimates()[inputs.filter_name]) > 10
    # within the reproduction contract (0 on the recording machine, last-bit rounding elsewhere);
    # any real divergence (another resampling draw, a missed call) is far larger
    assert np.max(np.abs(run.mean - run.live)) <= REPRODUCE_TOL
    live = inputs.recording.estimates()[inputs.filter_name]
    assert np.max(np.abs(run.cov - np.stack([e.cov for e in live]))) <= REPRODUCE_TOL


def test_another_seed_differs(inputs):
    run = replay_filter(inputs, seed=inputs.seed + 1)
    assert np.max(np.abs(run.mean - run.live)) > 1e-6


def test_cli_report_tum_rrd_mcap(tmp_path, capsys):
    tum, rrd, out = tmp_path / "tum", tmp_path / "cmp.rrd", tmp_path / "cmp.mcap"
    argv = [str(SAMPLE), "--filter", "range-bearing", "--filter", "dead-reckoning", "-q", "--json"]
    argv += ["--export-tum", str(tum), "--rerun", str(rrd), "--out", str(out)]
    assert main(argv) == 0
    rep = json.loads(capsys.readouterr().out)
    rows = {r["filter"]: r for r in rep["filters"]}
    assert set(rows) == {"range-bearing (live)", "range-bearing-replay", "dead-reckoning"}
    assert rows["range-bearing-replay"]["max_abs_diff_vs_live"] <= REPRODUCE_TOL
    assert rows["range-bearing-replay"]["reproduces_live"] is True
    assert rows["dead-reckoning"]["reproduces_live"] is None
    for name in ("range-bearing-replay", "dead-reckoning"):
        r = rows[name]
        assert r["runtime_s"] > 0 and len(r["waypoints"]) == 2
        # the TUM files give the reported ATE (evo_ape tum without alignment computes the same)
        est, ref = read_tum(tum / f"{name}.tum"), read_tum(tum / "ground_truth.tum")
        i, j = associate(est[:, 0], ref[:, 0], 0.05)
        assert len(i) == r["ate_pairs"] > 10
        assert math.isclose(ate_rmse(est[i, 1:3], ref[j, 1:3]), r["ate_rmse_m"], abs_tol=1e-4)
    # the .rrd and the new MCAP: every filter under its own name
    assert rrd.stat().st_size > 10_000
    from runtime.recording import read_recording

    rec = read_recording(out, include_images=False)
    assert (
        rec.topic_counts["/filters/dead-reckoning/filter_state"]
        == rows["dead-reckoning"]["estimates"]
    )
    # the live filter kept its name
    assert "/filters/range-bearing/filter_state" in rec.topic_counts
    assert set(rec.estimates()) == {"range-bearing", "range-bearing-replay", "dead-reckoning"}
    # ... and the new MCAP replays to the live run again
    again = load_inputs(out)
    rerun = replay_filter(again)
    assert np.max(np.abs(rerun.mean - rerun.live)) <= REPRODUCE_TOL


def test_redetect_with_the_live_settings_reproduces_the_live_run(capsys):
    assert main([str(SAMPLE), "--redetect", "--json", "-q"]) == 0
    rep = json.loads(capsys.readouterr().out)
    row = next(r for r in rep["filters"] if r["filter"] == "range-bearing-redetect")
    # the same frames read again: the same tags, their corners moved only by the recorder's JPEG
    # re-encode (the live detector read the camera's frame before it), so nearly the live run
    assert row["max_abs_diff_vs_live"] < 0.05
    assert "frames" in rep["redetect"]["note"]
    # the thesis's sector model sees IDs only: re-detected, it gives what it gives on the
    # recorded detections, exactly
    assert main([str(SAMPLE), "--redetect", "--filter", "thesis", "--json", "-q"]) == 0
    redet = json.loads(capsys.readouterr().out)["filters"][-1]
    assert main([str(SAMPLE), "--filter", "thesis", "--json", "-q"]) == 0
    plain = json.loads(capsys.readouterr().out)["filters"][-1]
    assert redet["estimates"] == plain["estimates"] > 10
    assert redet["ate_rmse_m"] == plain["ate_rmse_m"]
    assert main([str(SAMPLE), "--redetect", "--family", "nope", "-q"]) == 2
    assert "unknown family" in capsys.readouterr().err


def test_text_output_says_whether_the_replay_reproduced(capsys):
    assert main([str(SAMPLE), "-q"]) == 0
    text = capsys.readouterr().out
    assert "reproduces the live run" in text and "NOT" not in text
    assert main([str(SAMPLE), "--seed", "99", "--filter", "thesis", "-q"]) == 0
    # another seed is not the live filter's replay: nothing claims to reproduce it
    assert "reproduces the live run" not in capsys.readouterr().out


def test_the_oracle_replays_from_the_recorded_ground_truth(capsys):
    assert main([str(SAMPLE), "--filter", "oracle", "--json", "-q"]) == 0
    row = json.loads(capsys.readouterr().out)["filters"][-1]
    assert row["filter"] == "oracle" and row["ate_rmse_m"] == 0.0
