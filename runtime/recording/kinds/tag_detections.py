"""TagDetections: ``/tag_detections`` (rctag_msgs/TagDetectionArray, one per frame, what
replay reads back) and ``/camera_<i>/tag_annotations`` (foxglove_msgs/ImageAnnotations,
stamped like the image so Foxglove's Image panel draws the outlines on it); Rerun outlines the
tags on the frames it draws."""

from __future__ import annotations

import numpy as np

from runtime.messages import TagDetection, TagDetections
from runtime.recording.kinds.base import MessageKind, Topic
from runtime.recording.kinds.camera_frame import DRAWN, FRAME_STAMPS, SNAPSHOTS
from runtime.recording.kinds.ros import header, stamp

TAG_DETECTIONS = Topic("/tag_detections", "rctag_msgs/msg/TagDetectionArray")
CAMERA_ANNOTATIONS = Topic("/camera_{i}/tag_annotations", "foxglove_msgs/msg/ImageAnnotations")
TAG_OUTLINE = {"r": 0.1, "g": 1.0, "b": 0.2, "a": 1.0}
_CLEAR = {"r": 0.0, "g": 0.0, "b": 0.0, "a": 0.0}


def tag_detections(m: TagDetections, ns: int) -> dict:
    return {
        "header": header(ns, f"camera_{m.camera}_optical"),
        "t": float(m.t),
        "camera": int(m.camera),
        "frame_seq": int(m.frame_seq) & 0xFFFFFFFF,
        "snapshot": int(m.snapshot),
        "latency_s": float(m.latency_s),
        "detections": [
            {
                "tag_id": int(d.tag_id),
                "family": str(d.family),
                "corners": np.asarray(d.corners, dtype=np.float32).reshape(-1)[:8].tolist(),
                "corrected_bytes": int(d.corrected_bytes),
                "quality": float(d.quality),
            }
            for d in m.detections
        ],
    }


def image_annotations(m: TagDetections, ns: int) -> dict:
    """``foxglove_msgs/ImageAnnotations`` of one camera image: each tag's outline (a closed
    loop through its corners, the tag's own top-left first), a dot on that first corner (so the
    tag's orientation shows) and its ID as text there.

    OpenCV's corners are pixel-centre coordinates (0 = the first pixel's centre); Foxglove's
    are from the top-left corner of the first pixel, hence the half pixel."""
    ts = stamp(ns)
    points, circles, texts = [], [], []
    for d in m.detections:
        c = np.asarray(d.corners, dtype=float).reshape(-1, 2)[:4] + 0.5
        pts = [{"x": float(x), "y": float(y)} for x, y in c]
        points.append(
            {
                "timestamp": ts,
                "type": 2,  # LINE_LOOP
                "points": pts,
                "outline_color": TAG_OUTLINE,
                "outline_colors": [],
                "fill_color": _CLEAR,
                "thickness": 2.0,
            }
        )
        circles.append(
            {
                "timestamp": ts,
                "position": pts[0],
                "diameter": 6.0,
                "thickness": 1.0,
                "fill_color": TAG_OUTLINE,
                "outline_color": TAG_OUTLINE,
            }
        )
        texts.append(
            {
                "timestamp": ts,
                "position": {"x": pts[0]["x"], "y": pts[0]["y"] - 6.0},
                "text": str(int(d.tag_id)),
                "font_size": 16.0,
                "text_color": {"r": 1.0, "g": 1.0, "b": 1.0, "a": 1.0},
                "background_color": {"r": 0.0, "g": 0.4, "b": 0.0, "a": 0.7},
            }
        )
    return {"circles": circles, "points": points, "texts": texts}


def to_ros(out, m: TagDetections, ns: int) -> None:
    out.write(TAG_DETECTIONS, tag_detections(m, ns), ns)
    # stamped like the image it annotates, so Foxglove draws it on that image
    seq, img_ns = out.memo.get(FRAME_STAMPS, {}).get(m.camera, (None, ns))
    ann_ns = img_ns if seq == m.frame_seq else ns
    out.write(
        CAMERA_ANNOTATIONS,
        image_annotations(m, ann_ns),
        ann_ns,
        m.frame_seq,
        CAMERA_ANNOTATIONS.name(m.camera),
    )


def from_ros(ctx, topic, params, record, r) -> TagDetections:
    dets = tuple(
        TagDetection(
            tag_id=int(d.tag_id),
            family=str(d.family),
            corners=np.asarray(d.corners, dtype=np.float32).reshape(4, 2),
            corrected_bytes=int(d.corrected_bytes),
            quality=float(d.quality),
        )
        for d in r.detections
    )
    m = TagDetections(
        float(r.t), int(r.camera), int(r.frame_seq), dets, int(r.snapshot), float(r.latency_s)
    )
    ctx.memo.setdefault(SNAPSHOTS, {})[(m.camera, m.frame_seq)] = m.snapshot
    return m


def rerun(lg, m: TagDetections, t: float) -> None:
    """Outline the tags of the frames drawn (or, without frames, at the same thinned rate)."""
    import rerun as rr

    from runtime.recording.rerun_draw import camera_path

    drawn = lg.memo.get(DRAWN, {}).get(m.camera)
    if not (
        drawn == m.frame_seq
        or (drawn is None and lg.due(f"tags_{m.camera}", t, period=lg.camera_period_s))
    ):
        return
    # OpenCV's corners are pixel centres; Rerun's image space starts at the first pixel's
    # top-left corner: half a pixel
    strips = [
        np.vstack([c, c[:1]]) + 0.5
        for c in (np.asarray(d.corners, float).reshape(4, 2) for d in m.detections)
    ]
    labels = [f"{d.tag_id}" for d in m.detections]
    lg.log(
        f"{camera_path(m.camera)}/tags",
        rr.LineStrips2D(strips, labels=labels, colors=[(0, 255, 0)], radii=1.5),
    )


KIND = MessageKind(
    TagDetections,
    (TAG_DETECTIONS, CAMERA_ANNOTATIONS),
    to_ros,
    (TAG_DETECTIONS,),
    from_ros,
    rerun,
)
