"""Replay of recordings cut short by a crash, counterfactual placements, and bad input."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from runtime.cli.replay import main
from runtime.replay.engine import replay_filter
from runtime.replay.inputs import load_inputs
from runtime.replay.report import REPRODUCE_TOL

SAMPLE = Path(__file__).resolve().parents[2] / "recordings" / "sample" / "ecs-cd-s0.mcap"


def _cut(tmp_path: Path, fraction: float) -> Path:
    data = SAMPLE.read_bytes()
    p = tmp_path / "cut.mcap"
    p.write_bytes(data[: int(len(data) * fraction)])
    return p


def test_truncated_recording_replays_its_readable_part(tmp_path, capsys):
    full = load_inputs(SAMPLE)
    cut = _cut(tmp_path, 0.6)
    part = load_inputs(cut)
    assert part.truncated and not full.truncated
    n = sum(1 for s in part.steps if type(s).__name__ == "EstimatePoint")
    n_full = sum(1 for s in full.steps if type(s).__name__ == "EstimatePoint")
    assert 0 < n < n_full
    run = replay_filter(part)
    assert np.max(np.abs(run.mean - run.live)) <= REPRODUCE_TOL  # reproduced on what survived
    assert main([str(cut), "-q"]) == 0
    out = capsys.readouterr().out
    assert "TRUNCATED" in out and "recording ends before the run finished" in out


def test_not_ours_is_one_clear_error(tmp_path, capsys):
    bad = tmp_path / "x.mcap"
    bad.write_bytes(b"not an mcap at all" * 10)
    assert main([str(bad), "-q"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "x.mcap" in err[0] and "MCAP" in err[0]
    from mcap.writer import Writer

    other = tmp_path / "other.mcap"
    with open(other, "wb") as f:
        w = Writer(f)
        w.start(profile="", library="someone-else")
        w.finish()
    assert main([str(other), "-q"]) == 2
    assert "not an rctag-robot recording" in capsys.readouterr().err


def test_counterfactual_placement_is_open_loop(tmp_path, capsys):
    assert main([str(SAMPLE), "--placement", "none.yaml", "--json", "-q"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["counterfactual"]["detections"] == 0 and "open loop" in rep["counterfactual"]["note"]
    none_row = rep["filters"][-1]
    assert none_row["filter"] == "range-bearing-cf"
    # no markers: the filter over the same odometry differs from the live filter
    assert none_row["max_abs_diff_vs_live"] > 0
    assert main([str(SAMPLE), "--placement", "uniform.yaml", "-q"]) == 0
    text = capsys.readouterr().out
    assert "COUNTERFACTUAL, OPEN LOOP" in text
    inp = load_inputs(SAMPLE)
    from placement.placement_file import load_placement
    from runtime.replay.counterfactual import resimulate

    obs, info = resimulate(inp, load_placement("uniform.yaml").markers, seed=0)
    assert info["observations"] == len(obs) > 0 and info["detections"] > 0
    again, _ = resimulate(inp, load_placement("uniform.yaml").markers, seed=0)
    assert again == obs  # seeded
