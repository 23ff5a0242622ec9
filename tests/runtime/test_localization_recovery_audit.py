"""python -m runtime.localization.recovery_audit: injections of a replayed filter, and bad input."""

from pathlib import Path

from runtime.localization.recovery_audit import audit, main

SAMPLE = Path(__file__).resolve().parents[2] / "recordings" / "sample" / "ecs-cd-s0.mcap"


def test_the_sample_route_is_tracked_without_injections():
    row = audit(str(SAMPLE), "amcl-recovery")
    assert row["marker_updates"] > 0
    assert row["injected_particles"] == 0
    assert row["error_max_m"] < 0.5


def test_a_missing_recording_is_one_line_and_exit_2(tmp_path, capsys):
    assert main([str(tmp_path / "nope.mcap")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "nope.mcap" in err
