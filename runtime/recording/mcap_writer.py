"""The MCAP recorder: a bus subscriber that writes the run as ROS 2 messages, rosbag2-style.

Layout (see :mod:`runtime.recording.topics`): ``ros2`` profile, ``ros2msg`` schemas holding the
full concatenated definitions (:mod:`runtime.recording.ros2_msgs`), ``cdr`` message encoding,
chunked, lz4 (default) or uncompressed chunks — zstd buys nothing on JPEG frames.

Time: ``log_time``/``header.stamp`` are ``time_origin_ns + round(t * 1e9)`` where ``t`` is the
run clock; the origin is stored in the ``rctag`` metadata record so the reader gives back ``t``.
Default origin: the wall clock when the recorder starts (tools then show real dates).  Pass
``time_origin_ns=0`` for byte-identical recordings of identical simulated runs.

Crash safety (issue 6 §4, "kill -9 loses at most about the last second"): the Python ``mcap``
writer closes a chunk only when it outgrows ``chunk_size``.  ``mcap`` ≥ 1.3 has the supported
``Writer.flush()`` — finish the open chunk (with its message indexes), write it out and flush
the stream — so :meth:`McapRecorder.run` calls it from a timer every ``flush_period_s`` of
*wall* time (default 1 s), and also from the message path when the timer is starved by a busy
event loop.  A simulated run goes faster than the wall clock, so :meth:`McapRecorder.handle`
also closes the chunk before a message that is ``flush_period_s`` of *run* time past the
chunk's first one.  Chunks therefore hold at most about one second of data, in either time;
a file cut anywhere (no summary, no footer) keeps every chunk before the cut, which
:func:`runtime.recording.mcap_reader.read_recording` reads by a linear scan.  The header,
metadata and attachments are written and flushed before the first message, so even a run killed
in its first second stays identifiable and replayable.  ``fsync=True`` adds an ``os.fsync`` per
flush, for power loss rather than process death.

rosbag2: a file named ``<dir>/<dir>_0.mcap`` is the storage of a bag folder
(:mod:`runtime.recording.rosbag2`), and the recorder keeps ``<dir>/metadata.yaml`` beside it:
written once the header is on disk, rewritten with the final counts at :meth:`close`.

We use ``mcap.writer.Writer`` directly (it has ``flush()``; the ``mcap_ros2`` writer wraps one
but does not expose it) with our compiled CDR encoders (:mod:`runtime.recording.cdr`), which
write exactly the bytes ``mcap_ros2``'s encoder writes, 20–50× faster.
"""

from __future__ import annotations

import asyncio
import math
import os
import re
import time
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

import numpy as np
from mcap.writer import CompressionType, Writer

from runtime.messages import (
    MESSAGE_TYPES,
    CameraFrame,
    CreateSensors,
    DriveCommand,
    FilterEstimate,
    GroundTruth,
    GyroSample,
    LogLine,
    NavEvent,
    Odometry,
    TagDetections,
)
from runtime.recording import cdr, rosbag2, to_ros, topics
from runtime.recording.context import build_attachments, media_type
from runtime.recording.geometry import compose, inverse, yaw_to_quat
from runtime.recording.rig import camera_geometry
from runtime.recording.ros2_msgs import ros_type, schema_text
from runtime.recording.rosbag2 import is_bag_storage

CODEC_ENV = "RCTAG_CDR_CODEC"  # "fast" (ours, default) or "mcap_ros2", for the run benchmark
PRODUCER = "rctag-robot"
METADATA_NAME = "rctag"
FORMAT_VERSION = "1"
_NAME_RE = re.compile(r"[^A-Za-z0-9_\-.]")


def software_version() -> str:
    try:
        return version("rctag-robot")
    except PackageNotFoundError:
        return "0+unknown"


def _listify(obj):
    """mcap_ros2's encoder takes lists, not numpy arrays."""
    if isinstance(obj, dict):
        return {k: _listify(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_listify(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    return obj


def message_encoder(full_type: str, codec: str = "fast"):
    """``dict -> CDR bytes`` for ``full_type``: our compiled codec (:mod:`runtime.recording.cdr`)
    or, ``codec="mcap_ros2"``, mcap_ros2's dynamic encoder (the same bytes; the baseline of
    ``python -m runtime.bench --codec``)."""
    if codec == "mcap_ros2":
        from mcap_ros2._dynamic import serialize_dynamic

        enc = serialize_dynamic(full_type, schema_text(full_type))[full_type]
        return lambda msg: enc(_listify(msg))
    if codec != "fast":
        raise ValueError(f"codec must be 'fast' or 'mcap_ros2', got {codec!r}")
    return cdr.encoder(full_type)


def sanitize_filter_name(name: str) -> str:
    return _NAME_RE.sub("_", str(name))[:64] or "filter"


class McapRecorder:
    """Record every bus message into one MCAP file.

    Construct it before the run starts (it subscribes and writes the header, metadata,
    attachments and the static scene immediately), ``task = asyncio.create_task(rec.run())``,
    and at the end ``task.cancel()`` then ``rec.close()`` — ``close()`` drains what is still
    queued, writes the final trajectories and the summary.

    ``estimate_prefix``: topic prefix of filter estimates; ``""`` gives ``/estimate``,
    ``/particles``, ``/filter_state``, ``/trajectory``; a template with ``{filter}`` (e.g.
    ``"/filters/{filter}"``, for replay) puts each filter under its own name.  Only the
    untemplated prefix drives ``/tf`` map→odom (one tree, one map→odom).

    ``particles_period_s`` / ``particles_max``: particles are written at most once per that much
    *run* time, subsampled evenly to at most that many (they dominate the file otherwise).
    ``trajectory_period_s``: how often the growing ``nav_msgs/Path`` trajectories are re-sent
    (also on every waypoint/failure/done event and at close); their poses are thinned to one per
    ``trajectory_step_m`` or ``trajectory_step_rad``.
    """

    def __init__(
        self,
        path: str | Path,
        bus,
        site,
        placement=None,
        rig=None,
        attachments: dict[str, bytes] | None = None,
        metadata: dict | None = None,
        *,
        estimate_prefix: str = "",
        compression: str = "lz4",
        chunk_size: int = 4 * 1024 * 1024,
        flush_period_s: float = 1.0,
        fsync: bool = False,
        time_origin_ns: int | None = None,
        particles_period_s: float = 1.0,
        particles_max: int = 300,
        trajectory_period_s: float = 10.0,
        trajectory_step_m: float = 0.05,
        trajectory_step_rad: float = math.radians(10.0),
        queue_size: int = 200_000,
        types: tuple[type, ...] = MESSAGE_TYPES,
        writer=None,
        rosbag2: bool | None = None,
    ) -> None:
        self.path = Path(path)
        self.codec = os.environ.get(CODEC_ENV, "fast") or "fast"
        self.site = site
        self.placement = placement
        self.cameras = {c.index: c for c in camera_geometry(rig)}
        self.estimate_prefix = estimate_prefix
        self.flush_period_s = float(flush_period_s)
        self.fsync = fsync
        self.particles_period_s = float(particles_period_s)
        self.particles_max = int(particles_max)
        self.trajectory_period_s = float(trajectory_period_s)
        self.trajectory_step_m = float(trajectory_step_m)
        self.trajectory_step_rad = float(trajectory_step_rad)
        self.origin_ns = time.time_ns() if time_origin_ns is None else int(time_origin_ns)
        # bus=None: no subscription; feed handle() directly (replay, tests)
        self.sub = bus.subscribe("mcap", types, maxsize=queue_size) if bus is not None else None
        self.counts: dict[str, int] = {}
        self.flushes = 0
        self.skipped = 0
        self.closed = False
        self._dirty = False
        self._last_flush = time.monotonic()
        self._schemas: dict[str, int] = {}
        self._encoders: dict[str, object] = {}
        self._channels: dict[str, tuple[int, object]] = {}
        self._seq: dict[str, int] = {}
        self._last_odom: Odometry | None = None
        self._last_particles_t: dict[str, float] = {}
        self._traj: dict[str, list[tuple[int, float, float, float]]] = {}
        self._traj_sent_t: dict[str, float] = {}
        self._last_t = 0.0
        self._tf_pending: dict[tuple[str, str], tuple[int, dict]] = {}
        self._frame_ns: dict[int, tuple[int, int]] = {}  # camera -> (last frame seq, its stamp)
        self._chunk_t0 = 0.0  # run time of the open chunk's first message
        self._types: dict[str, str] = {}  # topic -> full ROS 2 type, for the bag metadata
        self._first_ns: int | None = None
        self._last_ns: int | None = None
        self.bag_dir = (
            self.path.parent
            if (is_bag_storage(self.path) if rosbag2 is None else rosbag2)
            else None
        )

        comp = {
            "lz4": CompressionType.LZ4,
            "none": CompressionType.NONE,
            "zstd": CompressionType.ZSTD,
        }
        if compression not in comp:
            raise ValueError(f"compression must be one of {sorted(comp)}, got {compression!r}")
        # writer: anything with mcap.writer.Writer's methods instead of a file (the live
        # Foxglove server, runtime.recording.foxglove_live), so both carry the same topics
        self._file = None
        if writer is None:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._file = open(self.path, "wb")  # noqa: SIM115 - closed in close()
            writer = Writer(self._file, chunk_size=chunk_size, compression=comp[compression])
        self._w = writer
        self._w.start(profile="ros2", library=f"{PRODUCER}/{software_version()}")
        meta = {str(k): "" if v is None else str(v) for k, v in (metadata or {}).items()}
        meta.update(  # ours win: the reader relies on them
            {
                "producer": PRODUCER,
                "software_version": software_version(),
                "format_version": FORMAT_VERSION,
                "time_origin_ns": str(self.origin_ns),
                "estimate_prefix": estimate_prefix,
                "cameras": str(len(self.cameras)),
            }
        )
        self._w.add_metadata(METADATA_NAME, meta)
        files = build_attachments(site, placement) if site is not None else {}
        files.update(attachments or {})
        now = self.origin_ns
        for name, data in files.items():
            self._w.add_attachment(now, now, name, media_type(name), bytes(data))
        self._write_scene()
        self.flush(force=True)  # header, metadata and attachments reach the disk first
        self._write_bag_metadata()

    # --- low-level writing --------------------------------------------------------------------
    def ns(self, t: float) -> int:
        return max(0, self.origin_ns + int(round(float(t) * 1e9)))

    def _channel(self, topic: str, type_name: str):
        ch = self._channels.get(topic)
        if ch is None:
            full = ros_type(type_name)
            sid = self._schemas.get(full)
            if sid is None:
                text = schema_text(full)
                sid = self._w.register_schema(full, "ros2msg", text.encode())
                self._schemas[full] = sid
                self._encoders[full] = message_encoder(full, self.codec)
            qos = {"offered_qos_profiles": topics.offered_qos_profiles(topic)}
            cid = self._w.register_channel(topic, "cdr", sid, qos)
            ch = (cid, self._encoders[full])
            self._channels[topic] = ch
            self._types[topic] = full
        return ch

    def write(self, topic: str, type_name: str, msg: dict, ns: int, seq: int | None = None) -> None:
        cid, enc = self._channel(topic, type_name)
        if seq is None:
            seq = self._seq.get(topic, 0)
            self._seq[topic] = seq + 1
        self._w.add_message(cid, ns, enc(msg), ns, int(seq) & 0xFFFFFFFF)
        self.counts[topic] = self.counts.get(topic, 0) + 1
        if self._first_ns is None or ns < self._first_ns:
            self._first_ns = ns
        if self._last_ns is None or ns > self._last_ns:
            self._last_ns = ns
        self._dirty = True

    def flush(self, force: bool = False) -> None:
        """Close the open chunk and flush the file (see the module doc: crash safety).

        A no-op when nothing was written since the last flush, unless ``force``."""
        if self.closed or not (self._dirty or force):
            return
        self._w.flush()
        if self.fsync and self._file is not None:
            os.fsync(self._file.fileno())
        self._dirty = False
        self._last_flush = time.monotonic()
        self.flushes += 1

    # --- the static scene ---------------------------------------------------------------------
    def _write_scene(self) -> None:
        ns = self.ns(0.0)
        cams = list(self.cameras.values())
        if cams:
            self.write(topics.TF_STATIC, "tf2_msgs/TFMessage", to_ros.tf_static(cams, ns), ns)
        if self.site is None:
            return
        self.write(
            topics.MAP, "nav_msgs/OccupancyGrid", to_ros.occupancy_grid(self.site.map, ns), ns
        )
        self.write(topics.ROUTE, "nav_msgs/Path", to_ros.route(self.site, ns), ns)
        if self.placement is not None:
            arr = to_ros.marker_array(self.placement, self.site.marker_model, ns)
            self.write(topics.MARKERS, "visualization_msgs/MarkerArray", arr, ns)

    # --- bus messages ---------------------------------------------------------------------------
    def prefix_for(self, filter_name: str) -> str:
        if "{filter}" in self.estimate_prefix:
            return self.estimate_prefix.format(filter=sanitize_filter_name(filter_name))
        return self.estimate_prefix

    def handle(self, m) -> None:
        """Write one bus message (synchronous; also usable without a bus, e.g. by replay)."""
        t = float(m.t)
        if not math.isfinite(t):
            self.skipped += 1  # no timestamp to file it under
            return
        if self._dirty and t - self._chunk_t0 >= self.flush_period_s:
            self.flush()  # a chunk spans at most flush_period_s of run time (module doc)
        if not self._dirty:
            self._chunk_t0 = t
        ns = self.ns(t)
        self._last_t = max(self._last_t, t)
        if isinstance(m, CameraFrame):
            cam = self.cameras.get(m.camera)
            self.write(
                topics.CAMERA_INFO.format(i=m.camera),
                "sensor_msgs/CameraInfo",
                to_ros.camera_info(cam, m, ns),
                ns,
                m.seq,
            )
            self.write(
                topics.CAMERA_IMAGE.format(i=m.camera),
                "sensor_msgs/CompressedImage",
                to_ros.compressed_image(m, ns),
                ns,
                m.seq,
            )
            self._frame_ns[m.camera] = (m.seq, ns)
        elif isinstance(m, GyroSample):
            self.write(topics.IMU, "sensor_msgs/Imu", to_ros.imu(m, ns), ns, m.seq)
            self.write(topics.GYRO_RAW, "rctag_msgs/GyroRaw", to_ros.gyro_raw(m, ns), ns, m.seq)
        elif isinstance(m, Odometry):
            dt = t - self._last_odom.t if self._last_odom is not None else 0.0
            self.write(topics.ODOM, "nav_msgs/Odometry", to_ros.odometry(m, ns, dt), ns)
            self.write(
                topics.ODOM_DELTA, "rctag_msgs/OdometryDelta", to_ros.odometry_delta(m, ns), ns
            )
            tf = to_ros.transform(
                ns, to_ros.ODOM_FRAME, to_ros.BASE_FRAME, m.x, m.y, 0.0, yaw_to_quat(m.theta)
            )
            self._write_tf(tf, ns)
            self._last_odom = m
        elif isinstance(m, CreateSensors):
            self.write(
                topics.CREATE_STATE, "rctag_msgs/CreateState", to_ros.create_state(m, ns), ns
            )
        elif isinstance(m, DriveCommand):
            self.write(topics.DRIVE, "rctag_msgs/DriveCommand", to_ros.drive_command(m, ns), ns)
        elif isinstance(m, TagDetections):
            msg = to_ros.tag_detections(m, ns)
            self.write(topics.TAG_DETECTIONS, "rctag_msgs/TagDetectionArray", msg, ns)
            # stamped like the image it annotates, so Foxglove draws it on that image
            seq, img_ns = self._frame_ns.get(m.camera, (None, ns))
            ann_ns = img_ns if seq == m.frame_seq else ns
            self.write(
                topics.CAMERA_ANNOTATIONS.format(i=m.camera),
                "foxglove_msgs/ImageAnnotations",
                to_ros.image_annotations(m, ann_ns),
                ann_ns,
                m.frame_seq,
            )
        elif isinstance(m, FilterEstimate):
            self._estimate(m, t, ns)
        elif isinstance(m, GroundTruth):
            self.write(
                topics.GROUND_TRUTH, "geometry_msgs/PoseStamped", to_ros.ground_truth(m, ns), ns
            )
            self._append_traj(topics.GROUND_TRUTH_PATH, ns, m.x, m.y, m.theta)
        elif isinstance(m, NavEvent):
            self.write(topics.NAV_EVENTS, "rctag_msgs/NavEvent", to_ros.nav_event(m, ns), ns)
            if m.kind in ("waypoint", "failure", "done"):
                self._send_trajectories(ns, force=True)
        elif isinstance(m, LogLine):
            self.write(topics.ROSOUT, "rcl_interfaces/Log", to_ros.log(m, ns), ns)
        self._send_trajectories(ns)
        if self._dirty and time.monotonic() - self._last_flush >= self.flush_period_s:
            self.flush()

    def _estimate(self, m: FilterEstimate, t: float, ns: int) -> None:
        prefix = self.prefix_for(m.filter)
        self.write(
            topics.ESTIMATE.format(prefix=prefix),
            "geometry_msgs/PoseWithCovarianceStamped",
            to_ros.estimate(m, ns),
            ns,
        )
        weights = None
        last = self._last_particles_t.get(prefix)
        if (
            m.particles is not None
            and len(m.particles)
            and (last is None or t - last >= self.particles_period_s)
        ):
            arr, keep = to_ros.particles(m, ns, self.particles_max)
            self.write(topics.PARTICLES.format(prefix=prefix), "geometry_msgs/PoseArray", arr, ns)
            w = np.ones(len(m.particles)) if m.weights is None else np.asarray(m.weights, float)
            weights = w[keep]
            self._last_particles_t[prefix] = t
            pts = np.asarray(m.particles, dtype=float)[keep, :3].copy()
            pts[:, 2] = 0.0  # theta is no height
            self.write(
                topics.PARTICLES_POINTS.format(prefix=prefix),
                "sensor_msgs/PointCloud2",
                to_ros.point_cloud(ns, pts, weights),
                ns,
            )
        self.write(
            topics.FILTER_STATE.format(prefix=prefix),
            "rctag_msgs/FilterState",
            to_ros.filter_state(m, ns, weights),
            ns,
        )
        x, y, th = (float(v) for v in np.asarray(m.mean, dtype=float)[:3])
        self._append_traj(topics.TRAJECTORY.format(prefix=prefix), ns, x, y, th)
        if "{filter}" not in self.estimate_prefix:
            odom = (0.0, 0.0, 0.0)
            if self._last_odom is not None:
                odom = (self._last_odom.x, self._last_odom.y, self._last_odom.theta)
            mx, my, mth = compose((x, y, th), inverse(odom))
            tf = to_ros.transform(
                ns, to_ros.MAP_FRAME, to_ros.ODOM_FRAME, mx, my, 0.0, yaw_to_quat(mth)
            )
            self._write_tf(tf, ns)

    def _write_tf(self, tf: dict, ns: int) -> None:
        """Write a /tf transform one step late, keeping only the last one per stamp.

        The pipeline can publish two odometries (or estimates) at the same run time, e.g. the
        fuser's catch-up before a filter call at a bump; tf2 rejects a second transform with
        the same frame pair and stamp (``TF_REPEATED_DATA``), so the latest value at a stamp
        replaces the earlier one before either is written."""
        key = (tf["header"]["frame_id"], tf["child_frame_id"])
        pending = self._tf_pending.get(key)
        if pending is not None and pending[0] != ns:
            self.write(topics.TF, "tf2_msgs/TFMessage", {"transforms": [pending[1]]}, pending[0])
        self._tf_pending[key] = (ns, tf)

    def _flush_tf(self) -> None:
        for ns, tf in self._tf_pending.values():
            self.write(topics.TF, "tf2_msgs/TFMessage", {"transforms": [tf]}, ns)
        self._tf_pending.clear()

    def _append_traj(self, topic: str, ns: int, x: float, y: float, th: float) -> None:
        pts = self._traj.setdefault(topic, [])
        if pts:
            _, px, py, pth = pts[-1]
            dth = abs(math.remainder(th - pth, math.tau))
            if (
                math.hypot(x - px, y - py) < self.trajectory_step_m
                and dth < self.trajectory_step_rad
            ):
                return
        pts.append((ns, x, y, th))

    def _send_trajectories(self, ns: int, force: bool = False) -> None:
        for topic, pts in self._traj.items():
            sent = self._traj_sent_t.get(topic)
            if not force and sent is not None and self._last_t - sent < self.trajectory_period_s:
                continue
            if sent is None and not force:
                self._traj_sent_t[topic] = self._last_t  # first one after a full period
                continue
            self.write(topic, "nav_msgs/Path", to_ros.path(ns, pts), ns)
            xyz = np.zeros((len(pts), 3))
            xyz[:, :2] = [(x, y) for _, x, y, _ in pts]
            cloud = to_ros.point_cloud(ns, xyz)
            self.write(f"{topic}/points", "sensor_msgs/PointCloud2", cloud, ns)
            self._traj_sent_t[topic] = self._last_t

    # --- the bus loop ---------------------------------------------------------------------------
    async def _flush_timer(self) -> None:
        while True:
            await asyncio.sleep(self.flush_period_s / 2)
            if self._dirty and time.monotonic() - self._last_flush >= self.flush_period_s:
                self.flush()

    async def run(self) -> None:
        """Consume the subscription until cancelled, flushing at least once per second."""
        if self.sub is None:
            raise RuntimeError("McapRecorder.run() needs a bus; without one call handle()")
        timer = asyncio.create_task(self._flush_timer())
        try:
            while True:
                m = await self.sub.get()
                try:
                    self.handle(m)
                finally:
                    self.sub.done()
        finally:
            timer.cancel()

    def drain(self) -> int:
        """Write everything still queued (synchronously); returns how many messages."""
        n = 0
        if self.sub is None:
            return n
        while not self.sub.queue.empty():
            self.handle(self.sub.queue.get_nowait())
            n += 1
        self.sub.done()
        return n

    def close(self) -> dict:
        """Drain the queue, write final trajectories, summary and footer; returns stats."""
        if self.closed:
            return self.stats()
        self.drain()
        self._send_trajectories(self.ns(self._last_t), force=True)
        self._flush_tf()
        self._w.finish()
        if self._file is not None:
            self._file.flush()
            if self.fsync:
                os.fsync(self._file.fileno())
            self._file.close()
        self.closed = True
        self._write_bag_metadata()
        return self.stats()

    def _write_bag_metadata(self) -> None:
        if self.bag_dir is None or self._file is None:  # no file of ours (a live writer)
            return
        qos = topics.offered_qos_profiles
        rows = [(t, self._types[t], qos(t), n) for t, n in self.counts.items()]
        first = self._first_ns or 0
        meta = rosbag2.metadata_dict(self.path.name, rows, first, self._last_ns or first)
        rosbag2.write_metadata(self.bag_dir, meta)

    def stats(self) -> dict:
        return {
            "path": str(self.path),
            "bag": None if self.bag_dir is None else str(self.bag_dir),
            "messages": sum(self.counts.values()),
            "topics": dict(sorted(self.counts.items())),
            "dropped": self.sub.dropped if self.sub is not None else 0,
            "flushes": self.flushes,
            "skipped": self.skipped,
        }

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()
