"""The MCAP recorder and reader: round trip, ROS 2 validity, crash truncation, rejection."""

from __future__ import annotations

import functools
import os
import signal
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
import yaml
from mcap.reader import make_reader
from mcap_ros2._dynamic import serialize_dynamic
from mcap_ros2.decoder import DecoderFactory
from mcap_ros2.writer import Writer as Ros2Writer

from plumbing.errors import InputError
from runtime.bus import Bus
from runtime.messages import (
    CameraFrame,
    CreateSensors,
    FilterEstimate,
    GroundTruth,
    GyroSample,
    LogLine,
    NavEvent,
    Odometry,
    TagDetections,
)
from runtime.pipeline.sinks import RecordingSinks
from runtime.recording import McapRecorder, load_run_context, read_recording, synthetic
from runtime.recording.ros2_msgs import schema_text

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def world(tmp_path_factory):
    return synthetic.make_site(tmp_path_factory.mktemp("site"))


def record(path, world, msgs, mode="thread", **kw) -> dict:
    """Publish ``msgs`` on a bus whose tap feeds the recorder through the sinks' host, as
    ``robot-run`` does (``mode``: where the host runs); returns the recorder's stats and the
    host's drops."""
    site, placement = world
    factory = functools.partial(
        McapRecorder,
        path,
        site,
        placement,
        attachments={
            "robot.yaml": b"ports: {create: /dev/ttyUSB0}\n",
            "filter.yaml": b"n: 500\n",
        },
        metadata={"run_id": "test-1", "seed": 7},
        **kw,
    )
    sinks = RecordingSinks({"mcap": (factory, ())}, mode)
    bus = Bus()
    bus.taps.append(sinks.tap)
    for m in msgs:
        bus.publish(m)
    stats = sinks.close()["mcap"]
    assert stats["handle_errors"] == 0
    return {**stats, "dropped": sinks.dropped}


@pytest.fixture(scope="module")
def recorded(tmp_path_factory, world):
    path = tmp_path_factory.mktemp("rec") / "run.mcap"
    msgs = list(synthetic.messages(6.0))
    # the run's default: the recorder in its own process
    rec = record(path, world, msgs, "process", time_origin_ns=1_700_000_000_000_000_000)
    return path, msgs, rec


def test_round_trip_values_and_counts(recorded):
    path, sent, rec = recorded
    r = read_recording(path)
    assert not r.truncated and r.complete_chunks >= 1
    assert rec["dropped"] == 0
    got = Counter(type(m).__name__ for m in r.messages)
    assert got == Counter(type(m).__name__ for m in sent)
    assert r.metadata["producer"] == "rctag-robot" and r.metadata["seed"] == "7"
    assert r.seed == 7 and r.metadata["run_id"] == "test-1"
    # exact round trip of what replay consumes
    for cls in (GyroSample, Odometry, CreateSensors, NavEvent, LogLine):
        a = [m for m in sent if isinstance(m, cls)]
        b = r.of_type(cls)
        if cls is LogLine:  # t comes from the ns stamp
            assert [(m.level, m.name, m.text) for m in a] == [(m.level, m.name, m.text) for m in b]
            assert np.allclose([m.t for m in a], [m.t for m in b], atol=1e-9)
        else:
            assert a == b, cls.__name__
    sd = [m for m in sent if isinstance(m, TagDetections)]
    rd = r.of_type(TagDetections)
    assert [(m.t, m.camera, m.frame_seq, m.snapshot, m.latency_s) for m in sd] == [
        (m.t, m.camera, m.frame_seq, m.snapshot, m.latency_s) for m in rd
    ]
    for a, b in zip(sd, rd):
        assert len(a.detections) == len(b.detections)
        for da, db in zip(a.detections, b.detections):
            assert (da.tag_id, da.family, da.corrected_bytes, da.quality) == (
                db.tag_id,
                db.family,
                db.corrected_bytes,
                db.quality,
            )
            assert np.array_equal(da.corners, db.corners)
    sf = [m for m in sent if isinstance(m, CameraFrame)]
    rf = r.of_type(CameraFrame)
    key = lambda m: (m.camera, m.seq)  # noqa: E731
    assert sorted(map(key, sf)) == sorted(map(key, rf))
    by = {key(m): m for m in rf}
    for m in sf:
        g = by[key(m)]
        assert g.jpeg == m.jpeg and (g.width, g.height, g.snapshot) == (
            m.width,
            m.height,
            m.snapshot,
        )
        assert abs(g.t - m.t) < 1e-9
    se = [m for m in sent if isinstance(m, FilterEstimate)]
    re_ = r.of_type(FilterEstimate)
    assert len(se) == len(re_)
    for a, b in zip(se, re_):
        assert a.t == b.t and a.filter == b.filter and a.ess == b.ess and a.spread == b.spread
        assert np.array_equal(a.mean, b.mean) and np.array_equal(a.cov, b.cov)
        assert b.timing_ms == a.timing_ms
    with_p = [m for m in re_ if m.particles is not None]
    assert with_p, "particles are recorded (rate-limited)"
    assert all(len(m.particles) == 300 and len(m.weights) == 300 for m in with_p)
    st = [m for m in sent if isinstance(m, GroundTruth)]
    gt = r.of_type(GroundTruth)
    assert np.allclose(
        [(m.x, m.y, m.theta) for m in st], [(m.x, m.y, m.theta) for m in gt], atol=1e-12
    )
    # the order they were published (what the live filter saw), not re-sorted by time
    assert [(type(m).__name__, round(m.t, 6)) for m in r.messages] == [
        (type(m).__name__, round(m.t, 6)) for m in sent
    ]
    bt = r.by_time()
    assert all(b.t >= a.t for a, b in zip(bt, bt[1:]))


def test_topics_and_counts(recorded):
    path, sent, rec = recorded
    r = read_recording(path)
    n_frames = sum(isinstance(m, CameraFrame) for m in sent)
    n_est = sum(isinstance(m, FilterEstimate) for m in sent)
    n_odom = sum(isinstance(m, Odometry) for m in sent)
    c = r.topic_counts
    for i in range(5):
        assert c[f"/camera_{i}/image_raw/compressed"] == n_frames // 5
        assert c[f"/camera_{i}/camera_info"] == n_frames // 5
    assert c["/imu"] == c["/gyro/raw"] == sum(isinstance(m, GyroSample) for m in sent)
    assert c["/odom"] == c["/odom/delta"] == n_odom
    assert c["/tf"] == n_odom + n_est  # odom→base_link per odometry, map→odom per estimate
    assert c["/estimate"] == c["/filter_state"] == n_est
    assert 1 <= c["/particles"] < n_est
    for topic in ("/tf_static", "/map", "/markers", "/route"):
        assert c[topic] == 1
    for topic in ("/trajectory", "/ground_truth/trajectory", "/tag_detections", "/create/state"):
        assert c[topic] >= 1
    assert c["/nav_events"] == sum(isinstance(m, NavEvent) for m in sent)
    assert c["/rosout"] == sum(isinstance(m, LogLine) for m in sent)
    assert c == rec["topics"]


def test_independent_reader_sees_valid_ros2_mcap(recorded):
    path, _, rec = recorded
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        assert reader.get_header().profile == "ros2"
        summary = reader.get_summary()
        types = {}
        for ch in summary.channels.values():
            s = summary.schemas[ch.schema_id]
            assert ch.message_encoding == "cdr" and s.encoding == "ros2msg"
            types[ch.topic] = s.name
            qos = yaml.safe_load(ch.metadata["offered_qos_profiles"])  # as rosbag2 writes it
            assert qos[0]["durability"] == (1 if ch.topic in ("/tf_static", "/map") else 2) or (
                ch.topic in ("/markers", "/route")
            )
            text = s.data.decode()
            assert text == schema_text(s.name)
            if "Header header" in text.split("\n=")[0]:
                assert "MSG: std_msgs/Header" in text and "MSG: builtin_interfaces/Time" in text
        assert types["/camera_0/image_raw/compressed"] == "sensor_msgs/msg/CompressedImage"
        assert types["/camera_0/camera_info"] == "sensor_msgs/msg/CameraInfo"
        assert types["/imu"] == "sensor_msgs/msg/Imu"
        assert types["/odom"] == "nav_msgs/msg/Odometry"
        assert types["/particles"] == "geometry_msgs/msg/PoseArray"
        assert types["/estimate"] == "geometry_msgs/msg/PoseWithCovarianceStamped"
        assert types["/tf"] == types["/tf_static"] == "tf2_msgs/msg/TFMessage"
        assert types["/map"] == "nav_msgs/msg/OccupancyGrid"
        assert types["/markers"] == "visualization_msgs/msg/MarkerArray"
        assert types["/route"] == types["/trajectory"] == "nav_msgs/msg/Path"
        assert types["/rosout"] == "rcl_interfaces/msg/Log"
        assert types["/ground_truth"] == "geometry_msgs/msg/PoseStamped"
        assert types["/create/state"] == "rctag_msgs/msg/CreateState"
        n = Counter()
        tf_frames = set()
        encoders = {}
        for schema, ch, msg, ros in reader.iter_decoded_messages():
            n[ch.topic] += 1
            # our CDR bytes are exactly what mcap_ros2's own encoder makes of the decoded message
            if schema.name not in encoders:
                encoders[schema.name] = serialize_dynamic(schema.name, schema.data.decode())[
                    schema.name
                ]
            assert encoders[schema.name](ros) == msg.data, ch.topic
            if ch.topic in ("/tf", "/tf_static"):
                tf_frames |= {(t.header.frame_id, t.child_frame_id) for t in ros.transforms}
            if ch.topic == "/map":
                assert (ros.info.width, ros.info.height) == (120, 100)
                assert set(ros.data) <= {-1, 0, 100} and ros.data[0] == 100
            if ch.topic == "/markers":
                kinds = Counter(m.ns for m in ros.markers)
                assert kinds == {"markers": 2, "marker_ids": 2, "visibility_sectors": 2}
                assert all(
                    m.type == 4 and len(m.points) > 10
                    for m in ros.markers
                    if m.ns == "visibility_sectors"
                )
            if ch.topic == "/camera_0/image_raw/compressed":
                assert ros.format == "jpeg" and ros.data[:2] == b"\xff\xd8"
        assert dict(n) == rec["topics"]
        for i in range(5):
            assert ("base_link", f"camera_{i}") in tf_frames
        assert {("map", "odom"), ("odom", "base_link")} <= tf_frames
        names = {a.name for a in reader.iter_attachments()}
        assert {
            "placement.yaml",
            "site.yaml",
            "map.yaml",
            "map.pgm",
            "robot.yaml",
            "filter.yaml",
        } <= names
        meta = {m.name: m.metadata for m in reader.iter_metadata()}
        assert meta["rctag"]["producer"] == "rctag-robot"


def test_run_context_from_attachments(recorded, world, tmp_path):
    path, _, _ = recorded
    site, placement = world
    r = read_recording(path, include_images=False)
    assert not r.of_type(CameraFrame) and r.of_type(TagDetections)
    s2, p2, robot, filt = load_run_context(r, tmp_path)
    assert np.array_equal(s2.map.state, site.map.state)
    assert np.array_equal(s2.waypoints, site.waypoints) and s2.start == site.start
    assert s2.marker_model == site.marker_model
    assert [(m.id, m.x, m.y, m.theta) for m in p2.markers] == [
        (m.id, m.x, m.y, m.theta) for m in placement.markers
    ]
    assert robot == {"ports": {"create": "/dev/ttyUSB0"}} and filt == {"n": 500}


def test_several_filters_under_their_own_topics(tmp_path, world):
    msgs = list(synthetic.messages(2.0, filters=("thesis", "kld"), cameras=1))
    record(tmp_path / "multi.mcap", world, msgs, estimate_prefix="/filters/{filter}")
    r = read_recording(tmp_path / "multi.mcap")
    for name in ("thesis", "kld"):
        assert (
            r.topic_counts[f"/filters/{name}/estimate"]
            == r.topic_counts[f"/filters/{name}/filter_state"]
        )
    assert "/estimate" not in r.topic_counts and "/tf" in r.topic_counts
    est = r.estimates()
    assert set(est) == {"thesis", "kld"} and len(est["thesis"]) == len(est["kld"]) > 2


def _chunk_ends(path: Path) -> list[int]:
    with open(path, "rb") as f:
        s = make_reader(f).get_summary()
    return sorted(
        c.chunk_start_offset + c.chunk_length + c.message_index_length for c in s.chunk_indexes
    )


def test_truncated_files_keep_every_complete_chunk(tmp_path, world):
    """Cut the bytes at several points: everything in the chunks before the cut is read."""
    site, placement = world
    path = tmp_path / "full.mcap"
    rec = McapRecorder(path, site, placement, time_origin_ns=0)
    sent = list(synthetic.messages(5.0))
    second = 0
    for m in sent:  # flush once per simulated second, as the wall-clock timer would
        if m.t >= second + 1:
            rec.flush()
            second += 1
        rec.handle(m)
    rec.close()
    full = read_recording(path)
    ends = _chunk_ends(path)
    assert len(ends) >= 6  # the scene chunk plus one per second
    data = path.read_bytes()
    for k, end in enumerate(ends[:-1]):
        for extra in (0, 1, 9, (ends[k + 1] - end) // 2):
            cut = tmp_path / "cut.mcap"
            cut.write_bytes(data[: end + extra])
            r = read_recording(cut)
            assert r.truncated and r.complete_chunks == k + 1
            assert r.metadata["producer"] == "rctag-robot" and "site.yaml" in r.attachments
            # exactly the full recording's messages before second k (chunk k+1 holds second k)
            expect = Counter((type(m).__name__, m.t) for m in full.messages if m.t < k)
            assert Counter((type(m).__name__, m.t) for m in r.messages) == expect
    cut.write_bytes(data[:-1])  # only the final magic byte missing: everything readable
    r = read_recording(cut)
    assert r.truncated and len(r.messages) == len(full.messages)


def test_recorder_flushes_on_wall_clock_timer(tmp_path, world):
    """An open file holds what was published more than ~1 s ago, without close()."""
    site, placement = world
    path = tmp_path / "live.mcap"

    factory = functools.partial(McapRecorder, path, site, placement)
    sinks = RecordingSinks({"mcap": (factory, ())}, "thread", flush_s=0.3)
    bus = Bus()
    bus.taps.append(sinks.tap)
    bus.publish(GyroSample(0.5, 1, 0.25, 10, 30.0))
    time.sleep(0.8)
    r = read_recording(path)  # no footer yet
    sinks.close()
    assert r.truncated and r.of_type(GyroSample) == [GyroSample(0.5, 1, 0.25, 10, 30.0)]


# the recorder on the run's sink host, in the process that is killed (thread mode)
KILL_SCRIPT = """
import functools, sys, time
from runtime.bus import Bus
from runtime.messages import GyroSample, CameraFrame
from runtime.pipeline.sinks import RecordingSinks
from runtime.recording import McapRecorder, synthetic
site, placement = synthetic.make_site(sys.argv[2])
frame = synthetic.jpeg(320, 240)
rec = functools.partial(McapRecorder, sys.argv[1], site, placement)
sinks = RecordingSinks({"mcap": (rec, ())}, "thread")
bus = Bus()
bus.taps.append(sinks.tap)
t0 = time.monotonic()
k = 0
while True:
    t = time.monotonic() - t0
    bus.publish(GyroSample(t, k, 0.1, 5, 30.0))
    if k % 5 == 0:
        bus.publish(CameraFrame(t, 0, k, frame, 320, 240))
    if k % 10 == 0:
        print(f"t={t:.3f}", flush=True)
    k += 1
    time.sleep(0.01)
"""


def test_kill_9_loses_at_most_about_a_second(tmp_path):
    path = tmp_path / "killed.mcap"
    proc = subprocess.Popen(
        [sys.executable, "-c", KILL_SCRIPT, str(path), str(tmp_path / "site")],
        stdout=subprocess.PIPE,
        text=True,
        cwd=ROOT,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
    )
    last = 0.0
    deadline = time.monotonic() + 40
    try:
        for line in proc.stdout:
            last = float(line.strip()[2:])
            if last >= 3.0 or time.monotonic() > deadline:
                break
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    assert last >= 3.0, "the writer subprocess did not run"
    r = read_recording(path)
    assert r.truncated
    gyro = r.of_type(GyroSample)
    assert gyro and [g.seq for g in gyro] == list(range(len(gyro))), "no gaps"
    assert r.end_t >= last - 1.5, f"lost {last - r.end_t:.2f} s"
    assert r.of_type(CameraFrame)


def test_rejects_non_mcap_and_foreign_mcap(tmp_path):
    bad = tmp_path / "notes.mcap"
    bad.write_bytes(b"this is not an mcap file at all" * 4)
    with pytest.raises(InputError) as e:
        read_recording(bad)
    assert str(e.value) == f"{bad}: not an MCAP file (bad magic bytes)"
    empty = tmp_path / "empty.mcap"
    empty.write_bytes(b"")
    with pytest.raises(InputError, match="not an MCAP file"):
        read_recording(empty)
    with pytest.raises(InputError, match="not found"):
        read_recording(tmp_path / "missing.mcap")

    foreign = tmp_path / "foreign.mcap"
    with open(foreign, "wb") as f:
        w = Ros2Writer(f)
        s = w.register_msgdef("std_msgs/msg/String", "string data")
        for i in range(3):
            w.write_message("/chatter", s, {"data": f"hi {i}"}, log_time=i)
        w.finish()
    with pytest.raises(InputError) as e:
        read_recording(foreign)
    msg = str(e.value)
    assert msg.startswith(f"{foreign}: not an rctag-robot recording") and "\n" not in msg


def test_rejects_our_topic_with_a_foreign_type(tmp_path):
    path = tmp_path / "impostor.mcap"
    with open(path, "wb") as f:
        w = Ros2Writer(f)
        w.add_metadata("rctag", {"producer": "rctag-robot", "time_origin_ns": "0"})
        s = w.register_msgdef("std_msgs/msg/String", "string data")
        w.write_message("/odom", s, {"data": "x"}, log_time=1)
        w.finish()
    with pytest.raises(InputError, match=r"/odom: topic has type 'std_msgs/msg/String'"):
        read_recording(path)


def test_rerun_imports_the_recording_as_ros2(recorded, tmp_path):
    """`rerun rec.mcap` decodes our ROS 2 messages (images, camera info) with its importer."""
    import rerun.chunk as rc

    path, _, _ = recorded
    rrd = tmp_path / "imported.rrd"
    rerun_cli = Path(sys.executable).with_name("rerun")
    res = subprocess.run(
        [str(rerun_cli), "mcap", "convert", str(path), "-o", str(rrd)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert res.returncode == 0, res.stderr
    summary = rc.RrdReader(rrd).store().summary()
    lines = {ln.split()[0]: ln for ln in summary.splitlines() if ln.startswith("/")}
    assert "EncodedImage:blob" in lines["/camera_0/image_raw/compressed"]
    assert "Pinhole:image_from_camera" in summary


def test_run_context_needs_the_site_attachments(recorded, tmp_path):
    path, _, _ = recorded
    r = read_recording(path, include_images=False)
    del r.attachments["map.pgm"]
    with pytest.raises(InputError, match="no 'map.pgm' attachment"):
        load_run_context(r, tmp_path)


def test_a_chunk_whose_records_length_is_past_2_63_is_damage_not_a_crash(tmp_path, world):
    """A chunk's records length field near 2**64 (seen on a fresh clone's fuzz run) made the
    stream's read raise OverflowError; the chunk is damaged, and the file still reads."""
    import struct

    site, placement = world
    path = tmp_path / "ok.mcap"
    rec = McapRecorder(path, site, placement)
    for m in synthetic.messages(1.0, cameras=1, n_particles=20):
        rec.handle(m)
    rec.close()
    data = bytearray(path.read_bytes())
    pos, patched = 8, False  # after the magic: opcode (1 byte), length (u64), body
    while pos + 9 <= len(data):
        op, length = data[pos], struct.unpack_from("<Q", data, pos + 1)[0]
        if op == 0x06:  # Chunk: 3 u64 times/size, u32 crc, compression string, records length
            comp_len = struct.unpack_from("<I", data, pos + 9 + 28)[0]
            at = pos + 9 + 28 + 4 + comp_len
            struct.pack_into("<Q", data, at, 9871890383196149790)
            patched = True
            break
        pos += 9 + length
    assert patched
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(bytes(data))
    try:  # a (truncated) recording or one InputError naming the file, never another error
        read_recording(bad)
    except InputError as err:
        assert "bad.mcap" in str(err)


def test_damaged_bytes_never_crash_the_reader(tmp_path, world):
    """Untrusted input: flipped bytes, absurd record lengths and cuts give a (possibly
    truncated) recording or one InputError — never another exception."""
    import random
    import struct

    site, placement = world
    path = tmp_path / "ok.mcap"
    rec = McapRecorder(path, site, placement)
    second = 0
    for m in synthetic.messages(3.0, cameras=2, n_particles=50):
        if m.t >= second + 1:
            rec.flush()
            second += 1
        rec.handle(m)
    rec.close()
    data = path.read_bytes()
    n_full = len(read_recording(path).messages)
    rng = random.Random(3)
    outcomes = Counter()
    for trial in range(120):
        b = bytearray(data)
        for _ in range(rng.choice([1, 3, 10])):
            b[rng.randrange(len(b))] = rng.randrange(256)
        if trial % 4 == 0:
            i = rng.randrange(8, len(b) - 9)
            b[i + 1 : i + 9] = struct.pack("<Q", rng.choice([2**63, 2**40, 10**9]))
        if trial % 3 == 0:
            b = b[: rng.randrange(len(b))]
        bad = tmp_path / "bad.mcap"
        bad.write_bytes(bytes(b))
        try:
            r = read_recording(bad)
            outcomes["read"] += 1
            assert len(r.messages) <= n_full
        except InputError as err:
            outcomes["InputError"] += 1
            assert "\n" not in str(err) and str(err).startswith(str(bad))
    assert outcomes["read"] > 0


def test_summary_command(recorded, tmp_path, capsys):
    import json

    from runtime.recording.summary import main

    path, _, rec = recorded
    assert main([str(path), "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["complete"] and s["topics"] == rec["topics"] and s["filters"] == {"thesis": 12}
    bad = tmp_path / "x.mcap"
    bad.write_text("hello")
    assert main([str(bad)]) == 2
    err = capsys.readouterr().err
    assert err.strip() == f"{bad}: not an MCAP file (bad magic bytes)"


def test_a_geometric_filter_recorded_before_a_sheet_rule_replays_with_the_rule_of_its_day():
    from runtime.recording.context import _recorded_before_sheet_rules

    old = {"observation_model": "range-bearing", "observation_params": {"bearing_sigma_deg": 0.1}}
    _recorded_before_sheet_rules(old)
    assert old["observation_params"]["sheet_rays"] == 1  # the rules of its day
    assert old["observation_params"]["sheet_clear"] is False
    rays = {"observation_params": {"bearing_sigma_deg": 0.1, "sheet_rays": 5}}
    _recorded_before_sheet_rules(rays)
    assert rays["observation_params"] == {
        "bearing_sigma_deg": 0.1, "sheet_rays": 5, "sheet_clear": False
    }  # fmt: skip
    new = {"observation_params": {"bearing_sigma_deg": 0.1, "sheet_rays": 5, "sheet_clear": True}}
    _recorded_before_sheet_rules(new)
    assert new["observation_params"]["sheet_clear"] is True
    thesis = {"observation_model": "sector", "observation_params": {"r_max": 4.0}}
    _recorded_before_sheet_rules(thesis)
    assert "sheet_rays" not in thesis["observation_params"]
    _recorded_before_sheet_rules({})  # no filter attachment: nothing to do
