"""A replayed filter's runtime excludes JIT compilation: the first filter of a fresh process
reports about what an identical second one does (it reported ~15x more before the warm-up)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
SAMPLE = ROOT / "recordings" / "sample" / "ecs-cd-s0.mcap"

SCRIPT = f"""
import json
from runtime.replay.engine import replay_filter
from runtime.replay.inputs import load_inputs
inputs = load_inputs({str(SAMPLE)!r})
print(json.dumps([replay_filter(inputs, "thesis").runtime_s for _ in range(2)]))
"""


def test_the_first_filter_in_a_fresh_process_is_not_charged_for_compilation():
    res = subprocess.run(
        [sys.executable, "-c", SCRIPT], cwd=ROOT, capture_output=True, text=True, timeout=600
    )
    assert res.returncode == 0, res.stderr
    first, second = json.loads(res.stdout.strip().splitlines()[-1])
    # generous bound for a loaded machine; without the warm-up the ratio is 10-20x
    assert first <= 3.0 * second + 0.2, (first, second)


def test_text_report_headers_keep_long_filter_names_whole(capsys):
    from runtime.cli.replay import main

    rc = main([str(SAMPLE), "--filter", "dead-reckoning", "--filter", "amcl-recovery"])
    assert rc == 0
    out = capsys.readouterr().out
    table = out[out.index("estimate error at each waypoint") :].splitlines()
    live = out.split("live filter ", 1)[1].split(" ", 1)[0]  # the recording's own filter
    head = table[1].split()
    assert head == ["waypoint", live, "(live)", "dead-reckoning", "amcl-recovery"]
    assert table[2].split()[0] == "start" and table[3].split()[0] == "1"
