"""``robot-place compare --simulate`` with the full simulator (robot-run engine) end to end."""

import json

from placement.cli import main
from runtime.recording.mcap_reader import read_recording


def test_simulate_with_robot_run_makes_recordings_and_a_report(tmp_path, capsys):
    out = tmp_path / "cmp"
    args = ["compare", "--simulate", "1", "--placements", "none.yaml", "cd.yaml"]
    args += ["--waypoints", "2", "--sim-runs", "0", "-o", str(out), "--json", "-q"]
    assert main(args) == 0
    report = json.loads(capsys.readouterr().out)
    names = sorted(report["placements"])
    assert names == ["cd", "none"]
    for name in names:
        outcome = report["outcomes"][name]
        assert outcome["runs"] == 1 and outcome["reached"] == [2]
        assert 0.0 <= outcome["mean_waypoint_error_m"] < 1.0
    for name in names:
        rec = read_recording(out / "recordings" / f"{name}-s0", include_images=False)
        assert not rec.truncated and rec.topic_counts.get("/ground_truth", 0) > 0
    for f in ("report.md", "report.json", "reached.png", "errors.png"):
        assert (out / f).stat().st_size > 0
