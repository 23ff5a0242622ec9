"""Tag detections as ``foxglove_msgs/ImageAnnotations``: one per camera image, outline and ID."""

from __future__ import annotations

from collections import defaultdict

import numpy as np
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from runtime.messages import CameraFrame, TagDetections
from runtime.recording import McapRecorder, synthetic
from runtime.recording.ros2_msgs import schema_text


def test_every_camera_image_has_its_annotations_with_outline_and_id(tmp_path):
    site, placement = synthetic.make_site(tmp_path / "site")
    msgs = list(synthetic.messages(3.0, cameras=3))
    rec = McapRecorder(tmp_path / "r.mcap", site, placement, time_origin_ns=0)
    for m in msgs:
        rec.handle(m)
    rec.close()
    dets = {(m.camera, m.frame_seq): m for m in msgs if isinstance(m, TagDetections)}
    frames = [m for m in msgs if isinstance(m, CameraFrame)]
    images, notes = defaultdict(dict), defaultdict(dict)
    with open(tmp_path / "r.mcap", "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for schema, ch, msg, ros in reader.iter_decoded_messages():
            if ch.topic.endswith("/tag_annotations"):
                assert schema.name == "foxglove_msgs/msg/ImageAnnotations"
                assert schema.encoding == "ros2msg" and ch.message_encoding == "cdr"
                assert schema.data == schema_text(schema.name).encode()
                notes[ch.topic.split("/")[1]][msg.sequence] = ros
            elif ch.topic.endswith("/image_raw/compressed"):
                st = ros.header.stamp
                images[ch.topic.split("/")[1]][msg.sequence] = (st.sec, st.nanosec)
    assert sum(len(v) for v in notes.values()) == len(frames) == len(dets)
    drawn = 0
    for (cam, seq), d in dets.items():
        ann = notes[f"camera_{cam}"][seq]
        assert len(ann.points) == len(ann.texts) == len(d.detections)
        for det, loop, text in zip(d.detections, ann.points, ann.texts):
            assert loop.type == 2  # LINE_LOOP
            xy = np.array([[p.x, p.y] for p in loop.points])
            np.testing.assert_allclose(xy, np.asarray(det.corners).reshape(4, 2) + 0.5, atol=1e-5)
            assert text.text == str(det.tag_id)
            # the annotation is stamped like its image, so Foxglove pairs them
            assert (loop.timestamp.sec, loop.timestamp.nanosec) == images[f"camera_{cam}"][seq]
            drawn += 1
    assert drawn > 0
