"""``robot-place bench --ekf``: every EKF scorer the optimizers use is timed, and each timed
swap is the score a recompute gives (the speed figures themselves are the bench's to print,
not a test's to assert)."""

from __future__ import annotations

import json

from placement.cli import main
from placement.ekf_bench import SCORERS, run_ekf_bench


def test_the_bench_times_the_scorer_the_experiment_optimizes_with():
    assert "ekf-measured-waypoints" in SCORERS
    r = run_ekf_bench(repeats=20)
    assert set(r["scorers"]) == set(SCORERS)
    for name, x in r["scorers"].items():
        assert x["swap_max_abs_diff"] < 1e-12, name  # incremental = recomputed
        assert x["full_ms"] > 0.0 and x["swap_ms"] > 0.0 and x["add_one_ms"] > 0.0
        assert x["stops"] > 0 and x["info_rows"] > 0


def test_the_command_prints_json(capsys):
    assert main(["bench", "--ekf", "--json", "-q"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["goal_full_ms"] == 5.0 and set(out["scorers"]) == set(SCORERS)
