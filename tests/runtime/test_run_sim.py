"""End-to-end simulated runs of robot-run on a short corridor: the CLI, the MCAP content,
determinism, and the faults (camera unplugged, serial garbage + disconnect, gyro loss).

Everything below is the real pipeline: pyserial on the simulator's ptys, the rendered camera
frames, the real detector, the particle filter, the navigator and the MCAP recorder.
"""

import asyncio
import json

import pytest

from placement.placement_file import load_placement
from runtime.cli.run import main
from runtime.messages import CameraFrame, DriveCommand, NavEvent, TagDetections
from runtime.pipeline.session import RunOptions, run_session
from runtime.pipeline.short_site import write_short_site
from runtime.recording import read_recording
from runtime.robot_config import default_robot_config
from runtime.sim.config import SimConfig


@pytest.fixture(scope="module")
def short_placement(tmp_path_factory):
    return write_short_site(tmp_path_factory.mktemp("site"))


def session(placement_path, seed=0, sim_config=None, **kw):
    opts = RunOptions(
        placement=load_placement(placement_path),
        robot=default_robot_config(),
        seed=seed,
        sim_config=sim_config,
        rerun="off",
        handle_signals=False,
        max_sim_s=300.0,
        **kw,
    )
    return asyncio.run(run_session(opts))


def test_cli_run_writes_a_table_a_summary_and_a_recording_that_reads_back(
    short_placement, tmp_path, capsys
):
    out = tmp_path / "runs"
    summary_path = tmp_path / "summary.json"
    rc = main(
        [
            "--placement",
            str(short_placement),
            "--out",
            str(out),
            "--name",
            "e2e",
            "--summary-json",
            str(summary_path),
            "--rerun",
            "off",
            "--quiet",
            "--seed",
            "1",
        ]
    )
    assert rc == 0
    text = capsys.readouterr().out
    assert "waypoint  to waypoint (m)  estimate error (m)  bumps" in text and "completed" in text
    assert "   start" in text and "\n       1  " in text  # route index: the start is 0
    s = json.loads(summary_path.read_text())
    assert s["ok"] and s["reached"] == 2
    assert [w["waypoint"] for w in s["waypoints"]] == [0, 1]
    assert s["waypoints"][0]["true_distance_to_waypoint_m"] == 0.0
    assert 0.0 < s["waypoints"][1]["true_distance_to_waypoint_m"] < 0.5
    assert s["waypoints"][1]["estimate_error_m"] >= 0.0
    # a rosbag2 bag folder: metadata.yaml + e2e_0.mcap
    assert s["files"]["mcap"] == str(out / "e2e" / "e2e_0.mcap")
    assert s["files"]["bag"] == str(out / "e2e") and (out / "e2e" / "metadata.yaml").is_file()

    rec = read_recording(out / "e2e")
    assert not rec.truncated
    for topic in (
        "/odom",
        "/imu",
        "/tf",
        "/tf_static",
        "/map",
        "/markers",
        "/route",
        "/estimate",
        "/particles",
        "/tag_detections",
        "/nav_events",
        "/ground_truth",
        "/create/drive",
        "/camera_0/image_raw/compressed",
        "/camera_4/camera_info",
    ):
        assert rec.topic_counts.get(topic, 0) > 0, topic
    # Counts agree with what the run logged.
    counters = s["counters"]
    assert rec.topic_counts["/create/state"] == counters["create_frames"]
    assert rec.topic_counts["/gyro/raw"] == counters["gyro_samples"]
    frames = rec.of_type(CameraFrame)
    assert len(frames) == counters["frames"] == 5 * counters["snapshots"]
    assert len(rec.of_type(TagDetections)) == counters["frames"]
    events = rec.of_type(NavEvent)
    kinds = [e.kind for e in events]
    assert kinds[0] == "start" and kinds[-1] == "done"
    assert kinds.count("waypoint") == 2 and "observe" in kinds
    # The markers are really seen: detections from the rendered pixels.
    seen = {d.tag_id for td in rec.of_type(TagDetections) for d in td.detections}
    assert seen & {5, 9}
    # The last motor command is a stop.
    assert rec.of_type(DriveCommand)[-1].velocity_mm_s == 0
    assert {"placement.yaml", "site.yaml", "robot.yaml", "filter.yaml"} <= set(rec.attachments)


def test_bad_inputs_exit_2_before_anything_is_written(short_placement, tmp_path, capsys):
    out = tmp_path / "nothing"
    bad_robot = tmp_path / "robot.yaml"
    bad_robot.write_text(
        "create: {port: /dev/ttyUSB0}\ncameras: [{device: 0, model: C920, mount_yaw_deg: 0}]\n"
    )
    cases = [
        (["--placement", str(tmp_path / "missing.yaml")], "placement not found"),
        (["--placement", str(short_placement), "--filter", "nope"], "not a named filter"),
        (["--placement", str(short_placement), "--robot", str(bad_robot)], "cameras.0.model"),
    ]
    for args, needle in cases:
        rc = main([*args, "--out", str(out), "--quiet"])
        err = capsys.readouterr().err
        assert rc == 2, args
        assert needle in err and "Traceback" not in err
        assert len(err.strip().splitlines()) == 1
    assert not out.exists()


def test_same_seed_same_run_other_seed_other_run(short_placement):
    a = session(short_placement, seed=7, record_frames=False)
    b = session(short_placement, seed=7, record_frames=False)
    c = session(short_placement, seed=8, record_frames=False)
    assert a.estimates == b.estimates  # bit-identical, every estimate of the run
    assert [w.truth for w in a.outcome.waypoints] == [w.truth for w in b.outcome.waypoints]
    assert a.sim_s == b.sim_s
    assert a.estimates != c.estimates


def test_camera_unplugged_mid_run_does_not_stop_it(short_placement):
    rep = session(short_placement, seed=2, camera_unplug={3: (5.0, 10.0)})  # out, back in
    assert rep.outcome.ok, rep.outcome.reason
    assert rep.counters["camera_failures"].get(3, 0) >= 1
    assert rep.counters["camera_reopens"].get(3, 0) == 1  # reopened after the re-plug
    # the four others went on delivering
    assert rep.counters["frames"] < 5 * rep.counters["snapshots"]
    assert rep.counters["frames"] >= 4 * rep.counters["snapshots"]


def test_serial_garbage_and_a_disconnect_are_survived(short_placement):
    cfg = SimConfig().model_copy(deep=True)
    cfg.faults.create.garbage_prob = 0.05
    cfg.faults.create.bad_checksum_prob = 0.05
    # Unplugged while the robot stands still calibrating the gyro: a Create that loses its link
    # mid-leg keeps driving blind (so would the real one), which is not what this test is about.
    cfg.faults.create.disconnect_at_s = 2.0
    cfg.faults.create.reconnect_after_s = 1.0
    rep = session(short_placement, seed=3, sim_config=cfg, record_frames=False)
    assert rep.outcome.ok, rep.outcome.reason
    c = rep.counters
    assert c["create_corrupt_frames"] > 10
    assert c["create_reconnects"] == 1
    assert c["watchdog_trips"] >= 1  # the motors were stopped while the link was down
    assert rep.outcome.waypoints[-1].error_m < 0.6


def test_gyro_loss_falls_back_to_the_create_angle(short_placement):
    cfg = SimConfig().model_copy(deep=True)
    cfg.faults.gyro.disconnect_at_s = 6.0
    rep = session(short_placement, seed=4, sim_config=cfg, record_frames=False)
    assert rep.outcome.ok, rep.outcome.reason
    assert rep.counters["create_polling"] is True  # reporting slowly, for the angle
    assert rep.outcome.waypoints[-1].error_m < 0.8
