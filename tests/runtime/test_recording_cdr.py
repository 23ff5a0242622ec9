"""Our compiled CDR codec against mcap_ros2's: byte-identical encoding, identical decoding."""

from __future__ import annotations

import pytest
from mcap_ros2._dynamic import generate_dynamic, serialize_dynamic

from runtime.recording import cdr
from runtime.recording.ros2_msgs import DEFINITIONS, ros_type, schema_text


def _ref(name: str):
    full = ros_type(name)
    text = schema_text(full)
    return serialize_dynamic(full, text)[full], generate_dynamic(full, text)[full]


def _same(a, b) -> bool:
    """mcap_ros2 object vs our SimpleNamespace, field by field."""
    if hasattr(a, "__slots__") and not isinstance(a, bytes | str):
        return all(_same(getattr(a, f), getattr(b, f)) for f in a.__slots__)
    if isinstance(a, list | tuple):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    return a == b


@pytest.mark.parametrize("name", sorted(DEFINITIONS))
def test_defaults_match_mcap_ros2(name):
    enc, dec = _ref(name)
    ours = cdr.encoder(name)({})
    assert ours == enc({})
    assert _same(dec(ours), cdr.decoder(name)(ours))


def test_alignment_after_every_string_length():
    """Runs of doubles after strings of every length mod 8 (the padding changes each time)."""
    enc, dec = _ref("nav_msgs/Odometry")
    ours, our_dec = cdr.encoder("nav_msgs/Odometry"), cdr.decoder("nav_msgs/Odometry")
    for k in range(10):
        msg = {
            "header": {"stamp": {"sec": 3, "nanosec": 7}, "frame_id": "f" * k},
            "child_frame_id": "é" * (k % 3),
            "pose": {
                "pose": {"position": {"x": 1.5, "y": -2.0}, "orientation": {"z": 0.6, "w": 0.8}},
                "covariance": [float(i) for i in range(36)],
            },
            "twist": {"twist": {"linear": {"x": 0.2}}, "covariance": [0.5] * 30},  # padded
        }
        data = ours(msg)
        assert data == enc(msg)
        assert _same(dec(data), our_dec(data))


def test_sequences_bytes_and_nested_arrays():
    msg = {
        "header": {"frame_id": "camera_1_optical"},
        "t": 1.25,
        "camera": 1,
        "frame_seq": 42,
        "snapshot": -1,
        "latency_s": 0.003,
        "detections": [
            {
                "tag_id": 9,
                "family": "rctag",
                "corners": [1.0] * 8,
                "corrected_bytes": 2,
                "quality": 0.5,
            },
            {"tag_id": 11, "family": "", "corners": [2.0] * 5, "quality": 1.0},  # padded
        ],
    }
    enc, dec = _ref("rctag_msgs/TagDetectionArray")
    data = cdr.encoder("rctag_msgs/TagDetectionArray")(msg)
    assert data == enc(msg)
    got = cdr.decoder("rctag_msgs/TagDetectionArray")(data)
    assert _same(dec(data), got) and got.detections[1].corners[5:] == [0.0, 0.0, 0.0]
    img = {"header": {"frame_id": "x"}, "format": "jpeg", "data": b"\xff\xd8\x00\x01\x02"}
    enc, _ = _ref("sensor_msgs/CompressedImage")
    data = cdr.encoder("sensor_msgs/CompressedImage")(img)
    assert data == enc(img) and cdr.decoder("sensor_msgs/CompressedImage")(data).data == img["data"]


def test_cut_short_message_is_an_error():
    data = cdr.encoder("rctag_msgs/NavEvent")({"kind": "observe", "detail_json": "{}"})
    with pytest.raises(cdr.CdrError):
        cdr.decoder("rctag_msgs/NavEvent")(data[:-6])
    with pytest.raises(cdr.CdrError):
        cdr.decoder("rctag_msgs/NavEvent")(b"\x01\x00" + data[2:])  # big-endian header


def test_the_benchmark_baseline_codec_writes_the_same_file(tmp_path, monkeypatch):
    """``python -m runtime.bench --codec`` compares our encoder with mcap_ros2's in a run: the
    comparison is fair only if both write byte-identical recordings."""
    from runtime.recording import McapRecorder, synthetic
    from runtime.recording.mcap_writer import CODEC_ENV

    site, placement = synthetic.make_site(tmp_path / "site")
    files = []
    for codec in ("fast", "mcap_ros2"):
        monkeypatch.setenv(CODEC_ENV, codec)
        path = tmp_path / f"{codec}.mcap"
        rec = McapRecorder(path, site, placement, time_origin_ns=0, compression="none")
        assert rec.codec == codec
        for m in synthetic.messages(1.0, cameras=1, n_particles=10):
            rec.handle(m)
        rec.close()
        files.append(path.read_bytes())
    assert files[0] == files[1]
