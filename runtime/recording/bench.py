"""Benchmark the recorder and the reader against a baseline, side by side in one run.

``python -m runtime.recording.bench [--seconds 5] [--repeat 3] [--json]``

Workload: the robot's hardware rates — five cameras at 640×480 and 30 fps (real JPEG
frames), gyro at 100 Hz, Create state and odometry at 67 Hz, one filter estimate with 500
particles at 10 Hz.  Figures are medians over ``--repeat`` runs:

* write: our recorder (compiled CDR encoder, lz4, 1 s chunks) vs the same messages through
  ``mcap_ros2.writer.Writer`` (its dynamic encoder, default zstd, 1 MiB chunks);
* read: :func:`read_recording` on the complete file and on the file cut in half (linear
  scan), vs ``mcap_ros2.reader.read_ros2_messages`` decoding the same topics;
* CDR: µs to encode / decode one ``nav_msgs/Odometry``, our codec vs ``mcap_ros2``'s;
* rerun: our logger (series in columns, poses thinned to ``draw_period_s``, camera views to
  ``camera_period_s``) vs the same logger drawing every sample with one ``log`` call each.

The real-time factor is recorded seconds per wall second: above 1 the recorder keeps up.
"""

from __future__ import annotations

import json
import statistics
import sys
import tempfile
import time
import warnings
from pathlib import Path

import cv2
import numpy as np

from plumbing.cli_parser import OneLineParser
from runtime.messages import (
    CameraFrame,
    CreateSensors,
    FilterEstimate,
    GyroSample,
    Odometry,
    TagDetection,
    TagDetections,
)


def _frame_jpeg(seed: int) -> bytes:
    """A 640×480 frame with webcam-like content (gradients, edges, noise), ~40–60 KB."""
    rng = np.random.default_rng(seed)
    y, x = np.mgrid[0:480, 0:640]
    img = (96 + 60 * np.sin(x / 37.0 + seed) * np.cos(y / 53.0)).astype(np.float32)
    img[100:300, 200:360] = 230
    img[150:250, 240:320] = 20
    img += rng.normal(0, 4, img.shape)
    bgr = np.repeat(np.clip(img, 0, 255).astype(np.uint8)[..., None], 3, axis=2)
    ok, buf = cv2.imencode(".jpg", bgr, [cv2.IMWRITE_JPEG_QUALITY, 80])
    assert ok
    return buf.tobytes()


def workload(seconds: float) -> list:
    frames = [_frame_jpeg(s) for s in range(6)]
    rng = np.random.default_rng(1)
    out = []
    n = int(seconds * 600)  # 600 Hz master tick
    x = 0.0
    for k in range(n):
        t = k / 600.0
        if k % 6 == 0:
            out.append(GyroSample(t, k // 6, 0.01, 12, 30.0))
        if k % 9 == 0:
            x += 0.003
            out.append(CreateSensors(t, False, False, False, 3, 0, 2))
            out.append(Odometry(t, x, 0.0, 0.0, 0.003, 0.0, "gyro"))
        if k % 20 == 0:
            seq = k // 20
            for c in range(5):
                out.append(CameraFrame(t, c, seq, frames[(seq + c) % 6], 640, 480))
                corners = np.array([[10, 10], [60, 10], [60, 60], [10, 60]], np.float32)
                out.append(TagDetections(t, c, seq, (TagDetection(5, "rctag", corners, 0, 1.0),)))
        if k % 60 == 0:
            P = rng.normal(size=(500, 3))
            w = np.full(500, 1 / 500)
            out.append(
                FilterEstimate(t, "thesis", np.array([x, 0, 0]), np.eye(3), 500.0, 0.1, P, w)
            )
    return out


def _write_ours(path: Path, msgs, site, placement) -> float:
    from runtime.recording import McapRecorder

    t0 = time.perf_counter()
    rec = McapRecorder(path, site, placement)
    second = 0.0
    for m in msgs:
        if m.t >= second + 1.0:  # a chunk per recorded second, as on the wall clock live
            rec.flush()
            second += 1.0
        rec.handle(m)
    rec.close()
    return time.perf_counter() - t0


def _listify(obj):
    """mcap_ros2's encoder takes lists, not numpy arrays (converted outside the timing)."""
    if isinstance(obj, dict):
        return {k: _listify(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_listify(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    return obj


def _write_baseline(path: Path, msgs, site, placement) -> float:
    """The same ROS 2 dicts through mcap_ros2's writer and dynamic encoder."""
    from mcap_ros2.writer import Writer

    from runtime.recording.mcap_writer import McapRecorder
    from runtime.recording.ros2_msgs import schema_text

    captured: list[tuple[str, str, dict, int]] = []

    class _Capture(McapRecorder):  # reuse our message → ROS dict mapping, skip our encoder
        def write(self, topic, msg, ns, seq=None, name=None):
            name = topic.template if name is None else name
            captured.append((name, topic.ros_type, _listify(msg), ns))

    cap = _Capture(path.with_suffix(".tmp"), site, placement)
    for m in msgs:
        cap.handle(m)
    cap.close()
    t0 = time.perf_counter()
    with open(path, "wb") as f:
        w = Writer(f)
        schemas = {}
        for topic, type_name, msg, ns in captured:
            s = schemas.get(type_name)
            if s is None:
                s = schemas[type_name] = w.register_msgdef(type_name, schema_text(type_name))
            w.write_message(topic, s, msg, log_time=ns)
        w.finish()
    return time.perf_counter() - t0


def _rerun(path: Path, msgs, site, placement, naive: bool) -> float:
    """Our logger; ``naive``: every sample drawn and logged one call each (the baseline)."""
    from runtime.recording.rerun_logger import RerunLogger

    kw = {"draw_period_s": 0.0, "series_batch": 1, "camera_period_s": 0.0} if naive else {}
    t0 = time.perf_counter()
    logger = RerunLogger(f"save:{path}", site, placement, **kw)
    for m in msgs:
        logger.handle(m)
    logger.close()
    return time.perf_counter() - t0


def _cdr_codec(n: int = 2000) -> dict[str, float]:
    """µs per nav_msgs/Odometry message: our compiled codec vs mcap_ros2's dynamic one."""
    from mcap_ros2._dynamic import generate_dynamic, serialize_dynamic

    from runtime.recording import cdr
    from runtime.recording.kinds.odometry import odometry
    from runtime.recording.ros2_msgs import schema_text

    name = "nav_msgs/msg/Odometry"
    msg = odometry(Odometry(1.0, 1.5, -2.0, 0.3, 0.01, 0.001, "gyro"), 10**18, 0.015)
    ref_enc = serialize_dynamic(name, schema_text(name))[name]
    ref_dec = generate_dynamic(name, schema_text(name))[name]
    enc, dec = cdr.encoder(name), cdr.decoder(name)
    data = enc(msg)
    assert data == ref_enc(msg)
    out = {}
    for key, fn, arg in (
        ("encode_ours", enc, msg),
        ("encode_base", ref_enc, msg),
        ("decode_ours", dec, data),
        ("decode_base", ref_dec, data),
    ):
        t0 = time.perf_counter()
        for _ in range(n):
            fn(arg)
        out[key] = (time.perf_counter() - t0) / n * 1e6
    return out


def _read_ours(path: Path) -> float:
    from runtime.recording import read_recording

    t0 = time.perf_counter()
    read_recording(path)
    return time.perf_counter() - t0


def _read_baseline(path: Path) -> float:
    from runtime.recording.mcap_reader import _wanted

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        from mcap.reader import make_reader
        from mcap_ros2.reader import read_ros2_messages

        with open(path, "rb") as f:
            s = make_reader(f).get_summary()
        topics = [c.topic for c in s.channels.values() if _wanted(c.topic)]
        t0 = time.perf_counter()
        for _ in read_ros2_messages(str(path), topics=topics):
            pass
    return time.perf_counter() - t0


def main(argv: list[str] | None = None) -> int:
    p = OneLineParser(
        prog="python -m runtime.recording.bench",
        description="Recorder/reader throughput: ours vs mcap_ros2, side by side.",
        epilog="example: python -m runtime.recording.bench --seconds 5 --repeat 3 --json",
    )
    p.add_argument("--seconds", type=float, default=5.0, help="recorded seconds of workload")
    p.add_argument("--repeat", type=int, default=3)
    p.add_argument(
        "--no-frames",
        action="store_true",
        help="leave out the camera frames (the per-message cost, as in a fast simulation)",
    )
    p.add_argument("--json", action="store_true", help="print JSON only")
    a = p.parse_args(argv)
    # NaN or 0 s would end in a ZeroDivisionError/ValueError traceback after minutes of work;
    # an hour of five 30 fps cameras would not fit in memory.
    if not 0.1 <= a.seconds <= 600:  # also False for NaN
        p.error(f"--seconds must be 0.1..600, got {a.seconds}")
    if not 1 <= a.repeat <= 100:
        p.error(f"--repeat must be 1..100, got {a.repeat}")
    from runtime.recording import synthetic

    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        site, placement = synthetic.make_site(tmp / "site")
        msgs = workload(a.seconds)
        if a.no_frames:
            msgs = [m for m in msgs if not isinstance(m, CameraFrame)]
        frames = sum(isinstance(m, CameraFrame) for m in msgs)
        keys = ("write_ours", "write_base", "read_ours", "read_linear", "read_base")
        res: dict[str, list[float]] = {k: [] for k in (*keys, "rerun_ours", "rerun_base")}
        codec: dict[str, list[float]] = {}
        for i in range(a.repeat):
            print(f"run {i + 1}/{a.repeat}", file=sys.stderr)
            ours, base = tmp / "ours.mcap", tmp / "base.mcap"
            res["write_ours"].append(_write_ours(ours, msgs, site, placement))
            res["write_base"].append(_write_baseline(base, msgs, site, placement))
            res["read_ours"].append(_read_ours(ours))
            cut = tmp / "cut.mcap"
            cut.write_bytes(ours.read_bytes()[: ours.stat().st_size // 2])
            res["read_linear"].append(_read_ours(cut) * 2)  # per full file
            res["read_base"].append(_read_baseline(ours))
            res["rerun_ours"].append(_rerun(tmp / "o.rrd", msgs, site, placement, naive=False))
            res["rerun_base"].append(_rerun(tmp / "b.rrd", msgs, site, placement, naive=True))
            for k, v in _cdr_codec().items():
                codec.setdefault(k, []).append(v)
        med = {k: statistics.median(v) for k, v in res.items()}
        cmed = {k: statistics.median(v) for k, v in codec.items()}
        out = {
            "recorded_s": a.seconds,
            "messages": len(msgs),
            "camera_frames": frames,
            "file_mb": round(ours.stat().st_size / 1e6, 2),
            "median_s": {k: round(v, 4) for k, v in med.items()},
            "write_realtime_factor_ours": round(a.seconds / med["write_ours"], 2),
            "write_realtime_factor_baseline": round(a.seconds / med["write_base"], 2),
            "write_speedup": round(med["write_base"] / med["write_ours"], 2),
            "read_speedup": round(med["read_base"] / med["read_ours"], 2),
            "read_realtime_factor_ours": round(a.seconds / med["read_ours"], 2),
            "rerun_speedup": round(med["rerun_base"] / med["rerun_ours"], 2),
            "rerun_realtime_factor_ours": round(a.seconds / med["rerun_ours"], 2),
            "cdr_odometry_us": {k: round(v, 1) for k, v in cmed.items()},
            "cdr_encode_speedup": round(cmed["encode_base"] / cmed["encode_ours"], 2),
            "cdr_decode_speedup": round(cmed["decode_base"] / cmed["decode_ours"], 2),
        }
    if a.json:
        print(json.dumps(out, indent=2))
        return 0
    print(f"workload: {a.seconds:g} s, {len(msgs)} messages, {frames} frames (640×480)")
    print(f"file: {out['file_mb']} MB")
    print(f"{'':24}{'ours':>10}{'baseline':>10}{'ratio':>8}")
    rows = (
        ("write", "write", "write_speedup"),
        ("read", "read", "read_speedup"),
        ("rerun log", "rerun", "rerun_speedup"),
    )
    for label, k, r in rows:
        ours_s, base_s = med[f"{k}_ours"], med[f"{k}_base"]
        print(f"{label + ' (s, median)':24}{ours_s:10.3f}{base_s:10.3f}{out[r]:8.2f}")
    print(f"{'read, linear scan':24}{med['read_linear']:10.3f}")
    for k in ("encode", "decode"):
        ours_us, base_us = cmed[f"{k}_ours"], cmed[f"{k}_base"]
        label = f"CDR {k} Odometry (µs)"
        print(f"{label:24}{ours_us:10.1f}{base_us:10.1f}{base_us / ours_us:8.2f}")
    print(
        f"write real-time factor: ours {out['write_realtime_factor_ours']}x, "
        f"baseline {out['write_realtime_factor_baseline']}x (> 1 keeps up with the cameras)"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
