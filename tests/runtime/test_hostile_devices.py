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
from concurrent.futures import ThreadPoolExecutor

import pytest
import yaml

from placement.placement_file import load_placement
from runtime.messages import CreateSensors, NavEvent
from runtime.pipeline.short_site import write_short_site
from runtime.protocols.create_oi import Opcode
from runtime.recording import read_recording
from runtime.robot_config import default_robot_config

HANG_S = 240  # a run that has not ended by then hangs (the slowest case ends in about 25 s)
AT_S = 5.0  # stall / reset / unplug: seconds after the first command, the robot is driving
FRESH_S = 0.5  # the watchdog's (and the driver's) freshness bound, robot.yaml default


# Every case is a real-time hardware run that mostly waits (on the watchdog, restarts and
# reconnects), so the cases run together, a few at a time, before the first test reads its
# own: the suite pays for the slowest wave, not for the sum of ten runs.
CASES = {
    "never-silent": dict(create="silent"),
    "never-garbage": dict(create="garbage"),
    "never-bad_checksum": dict(create="bad_checksum"),
    "no-gyro-silent": dict(create="silent", gyro_enabled=False),
    "no-gyro-garbage": dict(create="garbage", gyro_enabled=False),
    "stall": dict(create="stall"),
    "reset": dict(create="reset"),
    "unplug": dict(create="unplug"),
    "gyro-silent": dict(gyro="silent"),
    "gyro-garbage": dict(gyro="garbage"),
}
AT_ONCE = 5  # runs at a time: each is mostly asleep, but a start-up takes a core for seconds


@pytest.fixture(scope="module")
def short_placement(tmp_path_factory):
    return write_short_site(tmp_path_factory.mktemp("site"), route_x=(0.8, 1.8))


@pytest.fixture(scope="module")
def runs(tmp_path_factory, short_placement, hostile_robot_module):
    """Case name -> (proc, dev, rec, summary), or the exception its run raised."""

    def one(name):
        tmp = tmp_path_factory.mktemp(name)
        try:
            return _run_against(tmp, short_placement, hostile_robot_module, **CASES[name])
        except Exception as e:  # reported by the case's own test, not by the others
            return e

    with ThreadPoolExecutor(AT_ONCE) as pool:
        return dict(zip(CASES, pool.map(one, CASES)))


@pytest.fixture
def run_against(runs):
    def get(name):
        r = runs[name]
        if isinstance(r, Exception):
            raise r
        return r

    return get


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
    proc, dev, rec, s = run_against(f"never-{mode}")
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
    proc, dev, rec, s = run_against(f"no-gyro-{mode}")
    assert proc.returncode == 1, proc.stderr
    assert "no valid sensor data" in proc.stderr.strip().splitlines()[-1]
    assert [v for _, v in dev.drives() if v != 0] == []
    assert any(cmd[0] == 149 for _, cmd in dev.commands)  # it polled
    assert_stopped_and_closed(dev, rec)


def test_a_create_that_stalls_mid_run_is_restarted_then_the_run_ends(run_against):
    proc, dev, rec, s = run_against("stall")
    assert proc.returncode == 1, proc.stderr
    assert "no valid sensor data" in proc.stderr.strip().splitlines()[-1]
    moving = [t for t, v in dev.drives() if v != 0]
    assert moving  # it did drive before the stall ...
    # ... and not blind after: nothing later than the freshness bound (plus a loaded machine's
    # scheduling lag) after the last frame went out
    assert_never_blind(dev, rec, until=dev.fault_wall + FRESH_S + 1.0)
    # after the stall, the two bounded restarts; before it, the first Start (and on a loaded
    # machine perhaps a restart that a late frame caused and that frames then answered: the
    # budget is per outage, so it does not count against the stall's)
    after = [t for t, cmd in dev.commands if cmd[0] == Opcode.START and t >= dev.fault_wall]
    assert len(after) == 2 and dev.starts() - len(after) >= 1
    assert_stopped_and_closed(dev, rec)
    assert len(rec.of_type(CreateSensors)) > 50


def test_a_create_that_resets_mid_run_gets_start_and_stream_and_the_run_goes_on(run_against):
    proc, dev, rec, s = run_against("reset")
    assert dev.did_reset
    assert proc.returncode == 0, proc.stderr
    assert s["ok"] is True, s["reason"]
    assert s["counters"]["create_restarts"] >= 1 and dev.starts() >= 2
    assert_stopped_and_closed(dev, rec)


def test_a_pulled_cable_ends_with_serial_link_lost_and_exit_1(run_against):
    proc, dev, rec, s = run_against("unplug")
    assert dev.did_unplug
    assert proc.returncode == 1, proc.stderr
    last = proc.stderr.strip().splitlines()[-1]
    assert "serial link lost" in last and "gave up reconnecting after 2 attempts" in last
    assert not rec.truncated and s is not None and s["ok"] is False


@pytest.mark.parametrize("mode", ["silent", "garbage"])
def test_a_silent_or_noisy_gyro_is_survived_on_the_creates_angle(run_against, mode):
    proc, dev, rec, s = run_against(f"gyro-{mode}")
    assert proc.returncode == 0, proc.stderr
    assert s["ok"] is True, s["reason"]
    assert s["counters"]["gyro_samples"] == 0
    assert_stopped_and_closed(dev, rec)
