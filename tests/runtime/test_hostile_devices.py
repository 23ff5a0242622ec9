"""``robot-run`` on hardware against hostile devices (the ``hostile_robot`` fixture, conftest).

Every mode must end on its own (the subprocess timeout is the hang detector, not a speed goal)
with the right exit status, the motors never commanded to move without fresh sensor data, and a
recording that reads back closed.  A Create that never answers, answers only noise or bad
checksums, stalls or loses its cable is a runtime error (exit 1, one last line naming it); a
Create that resets and answers again after Start and Stream, or a gyro that is silent or talks
noise, is survived (exit 0, the route completed).
"""

import json
import subprocess
import sys

import pytest
import yaml

from placement.placement_file import load_placement
from runtime.messages import CreateSensors, NavEvent
from runtime.pipeline.short_site import write_short_site
from runtime.recording import read_recording
from runtime.robot_config import default_robot_config

HANG_S = 240  # a run that has not ended by then hangs (the slowest case ends in about 25 s)
AT_S = 5.0  # stall / reset / unplug: seconds after the first command, the robot is driving
FRESH_S = 0.5  # the watchdog's (and the driver's) freshness bound, robot.yaml default


@pytest.fixture(scope="module")
def short_placement(tmp_path_factory):
    return write_short_site(tmp_path_factory.mktemp("site"), route_x=(0.8, 1.8))


@pytest.fixture
def run_against(tmp_path, short_placement, hostile_robot):
    return lambda **kw: _run_against(tmp_path, short_placement, hostile_robot, **kw)


def _run_against(tmp_path, placement_path, make, create="honest", gyro="honest", gyro_enabled=True):
    placement = load_placement(placement_path)
    dev = make(placement.site, placement, create=create, gyro=gyro, at_s=AT_S)
    try:
        d = default_robot_config().model_dump(mode="json")
        d["create"].update(port=dev.create_path, restart_attempts=2, reconnect_attempts=2)
        d["gyro"].update(port=dev.gyro_path, calibration_s=1.0, enabled=gyro_enabled)
        for i, c in enumerate(d["cameras"]):
            c["device"] = str(tmp_path / f"no-such-video{i}")
        robot = tmp_path / "robot.yaml"
        robot.write_text(yaml.safe_dump(d))
        summary = tmp_path / "s.json"
        argv = [sys.executable, "-m", "runtime.cli.run", "--placement", str(placement_path)]
        argv += ["--robot", str(robot), "--out", str(tmp_path / "out"), "--name", "run"]
        argv += ["--rerun", "off", "--quiet", "--summary-json", str(summary)]
        proc = subprocess.run(argv, capture_output=True, text=True, timeout=HANG_S)
    finally:
        dev.close()
    rec = read_recording(tmp_path / "out" / "run", include_images=False)  # the run's bag folder
    s = json.loads(summary.read_text()) if summary.exists() else None
    return proc, dev, rec, s


def assert_never_blind(dev, rec, until=None):
    """No Drive with a non-zero speed reached the Create without a valid frame before it, nor
    later than the freshness bound after the last frame it sent (plus a loaded machine's lag)."""
    moving = [t for t, v in dev.drives() if v != 0]
    if not rec.of_type(CreateSensors):
        assert moving == [], moving
    if until is not None:
        assert all(t <= until for t in moving), (moving, until)


def assert_stopped_and_closed(dev, rec):
    drives = dev.drives()
    assert drives and drives[-1][1] == 0  # the last command on the wire is Drive 0
    assert not rec.truncated  # the recording was closed on the way out


@pytest.mark.parametrize("mode", ["silent", "garbage", "bad_checksum"])
def test_a_create_that_never_answers_ends_the_run_with_exit_1(run_against, mode):
    proc, dev, rec, s = run_against(create=mode)
    assert proc.returncode == 1, proc.stderr
    last = proc.stderr.strip().splitlines()[-1]
    assert last.startswith("robot-run: ") and "no valid sensor data" in last, proc.stderr
    assert "Traceback" not in proc.stderr
    assert not rec.of_type(CreateSensors)  # no frame was ever taken for a valid one
    assert_never_blind(dev, rec)
    assert dev.starts() == 1 + 2  # the first Start, then the two bounded restarts
    assert_stopped_and_closed(dev, rec)
    assert s is not None and s["ok"] is False and s["counters"]["create_restarts"] == 2
    failures = [e for e in rec.of_type(NavEvent) if e.kind == "failure"]
    assert failures and "no valid sensor data" in failures[-1].detail["reason"]


@pytest.mark.parametrize("mode", ["silent", "garbage"])
def test_a_create_that_never_answers_without_a_gyro_never_moves(run_against, mode):
    """The reported case: no gyro (so Query List polling, whose replies carry no checksum), a
    Create that sends nothing or noise.  Before, it drove at 300 mm/s and never ended."""
    proc, dev, rec, s = run_against(create=mode, gyro_enabled=False)
    assert proc.returncode == 1, proc.stderr
    assert "no valid sensor data" in proc.stderr.strip().splitlines()[-1]
    assert [v for _, v in dev.drives() if v != 0] == []
    assert any(cmd[0] == 149 for _, cmd in dev.commands)  # it polled
    assert_stopped_and_closed(dev, rec)


def test_a_create_that_stalls_mid_run_is_restarted_then_the_run_ends(run_against):
    proc, dev, rec, s = run_against(create="stall")
    assert proc.returncode == 1, proc.stderr
    assert "no valid sensor data" in proc.stderr.strip().splitlines()[-1]
    moving = [t for t, v in dev.drives() if v != 0]
    assert moving  # it did drive before the stall ...
    # ... and not blind after: nothing later than the freshness bound (plus a loaded machine's
    # scheduling lag) after the last frame went out
    assert_never_blind(dev, rec, until=dev.fault_wall + FRESH_S + 1.0)
    assert dev.starts() == 1 + 2
    assert_stopped_and_closed(dev, rec)
    assert len(rec.of_type(CreateSensors)) > 50


def test_a_create_that_resets_mid_run_gets_start_and_stream_and_the_run_goes_on(run_against):
    proc, dev, rec, s = run_against(create="reset")
    assert dev.did_reset
    assert proc.returncode == 0, proc.stderr
    assert s["ok"] is True, s["reason"]
    assert s["counters"]["create_restarts"] >= 1 and dev.starts() >= 2
    assert_stopped_and_closed(dev, rec)


def test_a_pulled_cable_ends_with_serial_link_lost_and_exit_1(run_against):
    proc, dev, rec, s = run_against(create="unplug")
    assert dev.did_unplug
    assert proc.returncode == 1, proc.stderr
    last = proc.stderr.strip().splitlines()[-1]
    assert "serial link lost" in last and "gave up reconnecting after 2 attempts" in last
    assert not rec.truncated and s is not None and s["ok"] is False


@pytest.mark.parametrize("mode", ["silent", "garbage"])
def test_a_silent_or_noisy_gyro_is_survived_on_the_creates_angle(run_against, mode):
    proc, dev, rec, s = run_against(gyro=mode)
    assert proc.returncode == 0, proc.stderr
    assert s["ok"] is True, s["reason"]
    assert s["counters"]["gyro_samples"] == 0
    assert_stopped_and_closed(dev, rec)
