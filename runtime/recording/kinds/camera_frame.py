"""CameraFrame: ``/camera_<i>/camera_info`` (sensor_msgs/CameraInfo, one per frame, from the
rig) and ``/camera_<i>/image_raw/compressed`` (sensor_msgs/CompressedImage, the JPEG as it
came); read back from the image, with the size from the same frame's ``camera_info`` and the
snapshot index from its tag detections.  Rerun shows streaming cameras at most every
``camera_period_s``, each JPEG forwarded undecoded."""

from __future__ import annotations

import math

from runtime.messages import CameraFrame
from runtime.recording.kinds.base import Later, MessageKind, Topic
from runtime.recording.kinds.ros import header
from runtime.recording.rig import CameraGeometry

CAMERA_INFO = Topic("/camera_{i}/camera_info", "sensor_msgs/msg/CameraInfo")
CAMERA_IMAGE = Topic("/camera_{i}/image_raw/compressed", "sensor_msgs/msg/CompressedImage")
# memo keys
FRAME_STAMPS = "camera.stamps"  # recorder: camera -> (last frame seq, its stamp)
FRAME_SIZES = "camera.sizes"  # reader: (camera, seq) -> (width, height)
SNAPSHOTS = "camera.snapshots"  # reader: (camera, frame seq) -> snapshot, from the detections
DRAWN = "camera.drawn"  # logger: camera -> seq of the last frame drawn


def compressed_image(m: CameraFrame, ns: int) -> dict:
    return {
        "header": header(ns, f"camera_{m.camera}_optical"),
        "format": "jpeg",
        "data": bytes(m.jpeg),
    }


def camera_info(cam: CameraGeometry | None, m: CameraFrame, ns: int) -> dict:
    if cam is not None:
        K = list(cam.K)
        sx, sy = m.width / cam.width, m.height / cam.height  # frames may be scaled
        K = [K[0] * sx, 0.0, K[2] * sx, 0.0, K[4] * sy, K[5] * sy, 0.0, 0.0, 1.0]
        d = list(cam.dist)
    else:
        f = m.width / (2.0 * math.tan(math.radians(28.5)))
        K = [f, 0.0, (m.width - 1) / 2.0, 0.0, f, (m.height - 1) / 2.0, 0.0, 0.0, 1.0]
        d = [0.0] * 5
    P = [K[0], K[1], K[2], 0.0, K[3], K[4], K[5], 0.0, 0.0, 0.0, 1.0, 0.0]
    return {
        "header": header(ns, f"camera_{m.camera}_optical"),
        "height": int(m.height),
        "width": int(m.width),
        "distortion_model": "plumb_bob",
        "d": d,
        "k": K,
        "r": [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
        "p": P,
        "binning_x": 0,
        "binning_y": 0,
        "roi": {"x_offset": 0, "y_offset": 0, "height": 0, "width": 0, "do_rectify": False},
    }


def to_ros(out, m: CameraFrame, ns: int) -> None:
    cam = out.cameras.get(m.camera)
    out.write(CAMERA_INFO, camera_info(cam, m, ns), ns, m.seq, CAMERA_INFO.name(m.camera))
    out.write(CAMERA_IMAGE, compressed_image(m, ns), ns, m.seq, CAMERA_IMAGE.name(m.camera))
    out.memo.setdefault(FRAME_STAMPS, {})[m.camera] = (m.seq, ns)


def from_ros(ctx, topic, params, record, r):
    cam = params["i"]
    if topic is CAMERA_INFO:
        ctx.memo.setdefault(FRAME_SIZES, {})[(cam, record.sequence)] = (int(r.width), int(r.height))
        return None

    def make() -> CameraFrame:
        w, h = ctx.memo.get(FRAME_SIZES, {}).get((cam, record.sequence), (0, 0))
        return CameraFrame(
            t=ctx.t_of(record.log_time),
            camera=cam,
            seq=record.sequence,
            jpeg=bytes(r.data),
            width=w,
            height=h,
            snapshot=ctx.memo.get(SNAPSHOTS, {}).get((cam, record.sequence), -1),
        )

    return Later(make)


def rerun(lg, m: CameraFrame, t: float) -> None:
    # streaming cameras (hardware, 30 fps) are thinned to one frame per camera_period_s; the
    # simulator's observation snapshots are always far apart
    import rerun as rr

    from runtime.recording.rerun_draw import camera_path

    if lg.due(f"camera_{m.camera}", t, period=lg.camera_period_s):
        lg.memo.setdefault(DRAWN, {})[m.camera] = m.seq
        lg.log(
            f"{camera_path(m.camera)}/image",
            rr.EncodedImage(contents=bytes(m.jpeg), media_type="image/jpeg"),
        )


KIND = MessageKind(
    CameraFrame,
    (CAMERA_INFO, CAMERA_IMAGE),
    to_ros,
    (CAMERA_IMAGE, CAMERA_INFO),
    from_ros,
    rerun,
    images=True,
)
