"""The recording benchmark command runs and reports every figure (no timing is asserted)."""

from __future__ import annotations

import json

from runtime.recording.bench import main


def test_bench_json_smoke(capsys):
    assert main(["--seconds", "0.5", "--repeat", "1", "--no-frames", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    for key in ("write_speedup", "read_speedup", "rerun_speedup", "cdr_encode_speedup"):
        assert out[key] > 0
    assert set(out["median_s"]) >= {"write_ours", "write_base", "read_ours", "read_base"}
    assert out["camera_frames"] == 0 and out["messages"] > 100
