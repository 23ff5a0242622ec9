"""The Rerun logger: a real .rrd, verified by the rerun CLI and read back with RrdReader."""

from __future__ import annotations

import functools
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import rerun.chunk as rc

from runtime.bus import Bus
from runtime.messages import FilterEstimate
from runtime.pipeline.sinks import RecordingSinks
from runtime.recording import McapRecorder, read_recording, synthetic
from runtime.recording.rerun_logger import RerunLogger, parse_sink, weight_colors

RERUN = Path(sys.executable).with_name("rerun")


@pytest.fixture(scope="module")
def world(tmp_path_factory):
    return synthetic.make_site(tmp_path_factory.mktemp("site"))


def _entity_paths(rrd: Path) -> set[str]:
    reader = rc.RrdReader(rrd)
    assert len(reader.recordings()) == 1 and len(reader.blueprints()) == 1
    return set(reader.store().schema().entity_paths())


def _verify(rrd: Path) -> None:
    res = subprocess.run(
        [str(RERUN), "rrd", "verify", str(rrd)], capture_output=True, text=True, timeout=60
    )
    assert res.returncode == 0, res.stderr
    assert "verified without error" in res.stdout + res.stderr


def test_live_logger_fed_like_a_run_writes_a_valid_rrd(tmp_path, world):
    """The run's path: a bus tap feeds the logger through the sinks' host."""
    site, placement = world
    rrd = tmp_path / "run.rrd"
    factory = functools.partial(
        RerunLogger, f"save:{rrd}", site, placement, recording_id="test-run"
    )
    sinks = RecordingSinks({"rerun": (factory, ())}, "thread")
    bus = Bus()
    bus.taps.append(sinks.tap)
    for m in synthetic.messages(3.0):
        bus.publish(m)
    stats = sinks.close()["rerun"]
    assert sinks.dropped == 0 and stats["handle_errors"] == 0 and stats["logged"] > 100
    _verify(rrd)
    reader = rc.RrdReader(rrd)
    assert reader.recordings()[0].recording_id == "test-run"
    assert reader.recordings()[0].application_id == "rctag-robot"
    paths = _entity_paths(rrd)
    expected = {
        "/map/grid",
        "/map/route",
        "/map/waypoints",
        "/map/markers",
        "/map/markers/facing",
        "/map/markers/sectors",
        "/map/truth",
        "/map/truth/trajectory",
        "/map/filters/thesis/estimate",
        "/map/filters/thesis/particles",
        "/map/filters/thesis/covariance",
        "/map/filters/thesis/trajectory",
        "/plots/spread/thesis",
        "/plots/ess/thesis",
        "/plots/error/thesis",
        "/plots/gyro/rate_z",
        "/plots/odom/speed",
        "/plots/odom/theta",
        "/events",
    }
    expected |= {f"/map/base_link/camera_{i}/image" for i in range(5)}
    expected |= {f"/map/base_link/camera_{i}/image/tags" for i in range(5)}
    expected |= {"/map", "/map/base_link"} | {f"/map/base_link/camera_{i}" for i in range(5)}
    assert expected <= paths, sorted(expected - paths)
    # the blueprint: map, event log, five cameras and six time series
    bp = set(reader.store(store=reader.blueprints()[0]).schema().entity_paths())
    views = {p for p in bp if p.startswith("/view/") and p.count("/") == 2}
    assert len(views) == 1 + 1 + 5 + 6
    summary = reader.store().summary()
    assert "run_time" in summary  # our timeline
    assert "EncodedImage:blob" in summary and "Scalars:scalars" in summary
    assert "GridMap:data" in summary and "Pinhole:image_from_camera" in summary


def test_replay_feeds_several_filters_from_a_recording(tmp_path, world):
    """Replay's path: messages read back from an MCAP, two filters side by side in one .rrd."""
    site, placement = world
    mcap = tmp_path / "run.mcap"
    rec = McapRecorder(mcap, site, placement)
    for m in synthetic.messages(2.0, cameras=2):
        rec.handle(m)
    rec.close()
    recording = read_recording(mcap)
    rrd = tmp_path / "replay.rrd"
    logger = RerunLogger(f"save:{rrd}", site, placement)
    for m in recording.messages:
        logger.handle(m)
        if isinstance(m, FilterEstimate):  # a second filter, as replay would produce
            alt = FilterEstimate(m.t, "amcl-recovery", m.mean + 0.1, m.cov, m.ess, m.spread)
            logger.handle(alt)
    logger.close()
    _verify(rrd)
    paths = _entity_paths(rrd)
    for name in ("thesis", "amcl-recovery"):
        assert f"/map/filters/{name}/estimate" in paths and f"/plots/error/{name}" in paths
    assert "/map/filters/amcl-recovery/particles" not in paths  # it had none


def test_off_sink_writes_nothing_and_bad_sinks_are_rejected(tmp_path, world):
    site, placement = world
    logger = RerunLogger("off", site, placement)
    for m in synthetic.messages(0.5, cameras=1):
        logger.handle(m)
    assert logger.close()["logged"] == 0
    assert parse_sink("save:/x/y.rrd") == ("save", "/x/y.rrd")
    assert parse_sink("connect") == ("connect", None)
    assert parse_sink("connect:rerun+http://127.0.0.1:9876/proxy")[1].startswith("rerun+http")
    for bad in ("save:", "file.rrd", "", "spawn:now"):
        with pytest.raises(ValueError, match="rerun sink"):
            parse_sink(bad)
    assert not list(tmp_path.iterdir())


def test_particle_colours_follow_weight():
    c = weight_colors(np.array([0.0, 0.5, 1.0]))
    assert c.dtype == np.uint8 and c.shape == (3, 3)
    assert (np.diff(c[:, 0].astype(int)) > 0).all()  # brighter red/green with weight


def test_high_rate_streams_are_thinned(tmp_path, world):
    """100 Hz gyro is drawn at most every draw_period_s (0.05 s) of run time."""
    from runtime.messages import GyroSample

    site, placement = world
    logger = RerunLogger(f"save:{tmp_path / 'gyro.rrd'}", site, placement)
    before = logger.logged
    for k in range(100):
        logger.handle(GyroSample(k * 0.01, k, 0.1, 0, 30.0))
    logger.close()
    assert 15 <= logger.logged - before <= 20


def test_streaming_cameras_are_thinned_with_their_tags(tmp_path, world):
    """30 fps per camera is drawn at 10 fps, and only the drawn frames get tag outlines."""
    from runtime.messages import CameraFrame, TagDetection, TagDetections

    site, placement = world
    logger = RerunLogger(f"save:{tmp_path / 'cams.rrd'}", site, placement)
    jpg = synthetic.jpeg(64, 48)
    corners = np.array([[1, 1], [9, 1], [9, 9], [1, 9]], np.float32)
    before = logger.logged
    for k in range(30):
        t = k / 30.0
        logger.handle(CameraFrame(t, 0, k, jpg, 64, 48))
        logger.handle(TagDetections(t + 0.01, 0, k, (TagDetection(5, "rctag", corners, 0, 1.0),)))
    logger.close()
    drawn = logger.logged - before
    assert 16 <= drawn <= 20  # ~10 frames + their ~10 outlines
    assert drawn % 2 == 0


def test_cut_recording_redrawn_into_a_complete_rrd(tmp_path, world):
    """After a crash the MCAP is redrawn into a .rrd that `rerun rrd verify` accepts."""
    from runtime.recording.to_rrd import main

    site, placement = world
    mcap = tmp_path / "run.mcap"
    rec = McapRecorder(mcap, site, placement, metadata={"run_id": "crashed-run"})
    for m in synthetic.messages(2.0, cameras=2):
        if m.t >= 1.0 and not rec.flushes > 1:
            rec.flush()
        rec.handle(m)
    rec.close()
    data = mcap.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: len(data) * 3 // 4])
    assert read_recording(cut).truncated
    out = tmp_path / "cut.rrd"
    assert main([str(cut), "-o", str(out)]) == 0
    _verify(out)
    reader = rc.RrdReader(out)
    assert reader.recordings()[0].recording_id == "crashed-run"
    assert "/map/filters/thesis/estimate" in _entity_paths(out)
    assert main([str(tmp_path / "nope.mcap")]) == 2
    assert not list(tmp_path.glob("*.tmp"))


def _columns(rrd: Path, entity: str) -> dict:
    """The last chunk's components (``Archetype:field`` -> values) logged at ``entity``."""
    out: dict = {}
    for ch in rc.RrdReader(rrd).store().stream():
        if ch.entity_path == entity:
            rb = ch.to_record_batch()
            out.update({n: rb.column(n).to_pylist() for n in rb.schema.names if ":" in n})
    return out


def test_the_rrd_uses_ros_frames_like_rerun_mcap_convert(tmp_path, world):
    """The map frame unchanged (x right, y up, z up: no y flip), base_link at the estimate,
    the cameras on it, the grid as the importer draws /map; and the same MCAP converted by
    Rerun's own importer puts /map in that frame too."""
    site, placement = world
    rrd = tmp_path / "ros.rrd"
    logger = RerunLogger(f"save:{rrd}", site, placement)
    est = FilterEstimate(1.0, "thesis", np.array([2.0, 3.0, 0.5]), np.eye(3) * 0.01, 10.0, 0.1)
    logger.handle(est)
    logger.close()
    arrow = _columns(rrd, "/map/filters/thesis/estimate")
    assert arrow["Arrows3D:origins"][0][0][:2] == pytest.approx([2.0, 3.0])
    vx, vy, _ = arrow["Arrows3D:vectors"][0][0]
    assert vx > 0 and vy > 0  # heading +0.5 rad points up and right, as in ROS
    base = _columns(rrd, "/map/base_link")
    assert base["Transform3D:translation"][0][0] == pytest.approx([2.0, 3.0, 0.0])
    assert base["Transform3D:quaternion"][0][0][2] == pytest.approx(np.sin(0.25), abs=1e-6)
    assert "Pinhole:image_from_camera" in _columns(rrd, "/map/base_link/camera_0/image")
    grid = _columns(rrd, "/map/grid")
    assert grid["GridMap:translation"][0][0] == pytest.approx([*site.map.origin, 0.0])
    # Rerun's importer on our MCAP: /map in the same frame, at the same origin
    mcap = tmp_path / "ros.mcap"
    rec = McapRecorder(mcap, site, placement)
    rec.handle(est)
    rec.close()
    conv = tmp_path / "conv.rrd"
    res = subprocess.run(
        [str(RERUN), "mcap", "convert", str(mcap), "-o", str(conv)],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert res.returncode == 0, res.stderr
    imported = _columns(conv, "/map")
    assert imported["GridMap:translation"][0][0] == pytest.approx(grid["GridMap:translation"][0][0])
    assert imported["GridMap:cell_size"][0] == pytest.approx(grid["GridMap:cell_size"][0])


def test_rerun_mcap_convert_draws_the_particles_and_trajectories_as_points(tmp_path, world):
    site, placement = world
    mcap = tmp_path / "pc.mcap"
    rec = McapRecorder(mcap, site, placement)
    msgs = list(synthetic.messages(12.0, cameras=1))
    for m in msgs:
        rec.handle(m)
    rec.close()
    conv = tmp_path / "pc.rrd"
    res = subprocess.run(
        [str(RERUN), "mcap", "convert", str(mcap), "-o", str(conv)],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert res.returncode == 0, res.stderr
    parts = _columns(conv, "/particles/points")["Points3D:positions"]
    last = [m for m in msgs if isinstance(m, FilterEstimate) and m.particles is not None][-1]
    assert len(parts[-1]) == 300  # subsampled like /particles
    xy = np.asarray(parts[-1])[:, :2]
    assert np.all(np.abs(xy.mean(axis=0) - last.particles[:, :2].mean(axis=0)) < 0.1)
    traj = _columns(conv, "/trajectory/points")["Points3D:positions"]
    assert len(traj[-1]) > 10
    assert "Points3D:positions" in _columns(conv, "/ground_truth/trajectory/points")
