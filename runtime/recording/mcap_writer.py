"""The MCAP recorder: writes the run's bus messages as ROS 2 messages, rosbag2-style.

What it writes for each message type is the message table's
(:mod:`runtime.recording.message_table`): :meth:`McapRecorder.handle` looks the message's kind
up and calls its ``to_ros``, which writes through the recorder's services (:meth:`write`,
:meth:`write_tf`, :meth:`append_traj`, :meth:`send_trajectories`).  Live, the recorder is fed
by the sinks' host (:mod:`runtime.pipeline.sinks`: a bus tap, then the recorder's own process
or thread); replay calls :meth:`handle` directly.

Layout: ``ros2`` profile, ``ros2msg`` schemas holding the
full concatenated definitions (:mod:`runtime.recording.ros2_msgs`), ``cdr`` message encoding,
chunked, lz4 (default) or uncompressed chunks — zstd buys nothing on JPEG frames.

Time: ``log_time``/``header.stamp`` are ``time_origin_ns + round(t * 1e9)`` where ``t`` is the
run clock; the origin is stored in the ``rctag`` metadata record so the reader gives back ``t``.
Default origin: the wall clock when the recorder starts (tools then show real dates).  Pass
``time_origin_ns=0`` for byte-identical recordings of identical simulated runs.

Crash safety ("kill -9 loses at most about the last second"): the Python ``mcap``
writer closes a chunk only when it outgrows ``chunk_size``.  ``mcap`` ≥ 1.3 has the supported
``Writer.flush()`` — finish the open chunk (with its message indexes), write it out and flush
the stream — which the sinks' host calls through :meth:`McapRecorder.flush` at most a second of
*wall* time after the oldest unflushed message (its :class:`FlushPolicy`).  A simulated run
goes faster than the wall clock, so :meth:`McapRecorder.handle` also closes the chunk before a
message that is ``flush_period_s`` of *run* time past the chunk's first one (the same policy
on the run clock).  Chunks therefore hold at most about one second of data, in either time;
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

import logging
import math
import os
import re
import time
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

import numpy as np
from mcap.writer import CompressionType, Writer

from runtime.recording import cdr, message_table, rosbag2
from runtime.recording.cdr_template import CdrTemplate
from runtime.recording.context import build_attachments, media_type
from runtime.recording.flush_policy import FlushPolicy
from runtime.recording.kinds import scene
from runtime.recording.kinds.base import Topic
from runtime.recording.kinds.odometry import TF
from runtime.recording.kinds.ros import path as ros_path
from runtime.recording.kinds.ros import point_cloud
from runtime.recording.rig import camera_geometry
from runtime.recording.ros2_msgs import schema_text
from runtime.recording.rosbag2 import is_bag_storage

CODEC_ENV = "RCTAG_CDR_CODEC"  # "fast" (ours, default) or "mcap_ros2", for the run benchmark
PRODUCER = "rctag-robot"
METADATA_NAME = "rctag"
FORMAT_VERSION = "1"
log = logging.getLogger(__name__)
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
    """Record bus messages into one MCAP file.

    Construct it before the run starts (it writes the header, metadata, attachments and the
    static scene immediately), feed it with :meth:`handle`, :meth:`flush` it now and then (the
    sinks' host does both), and :meth:`close` it at the end: the final trajectories, the
    summary and the footer.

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
        writer=None,
        rosbag2: bool | None = None,
    ) -> None:
        self.path = Path(path)
        self.codec = os.environ.get(CODEC_ENV, "fast") or "fast"
        self.site = site
        self.placement = placement
        self.cameras = {c.index: c for c in camera_geometry(rig)}
        self.estimate_prefix = estimate_prefix
        self.drives_tf = "{filter}" not in estimate_prefix  # the run's own filter: map→odom
        self.fsync = fsync
        self.particles_period_s = float(particles_period_s)
        self.particles_max = int(particles_max)
        self.trajectory_period_s = float(trajectory_period_s)
        self.trajectory_step_m = float(trajectory_step_m)
        self.trajectory_step_rad = float(trajectory_step_rad)
        self.origin_ns = time.time_ns() if time_origin_ns is None else int(time_origin_ns)
        self.counts: dict[str, int] = {}
        self.flushes = 0
        self.skipped = 0
        self.closed = False
        self.memo: dict = {}  # what the kinds remember between messages (message_table)
        self._dirty = False
        self._chunks = FlushPolicy(flush_period_s)  # on the run clock: a chunk spans ≤ 1 s
        self._schemas: dict[str, int] = {}
        self._encoders: dict[str, object] = {}
        self._templates: dict[str, object] = {}  # topic -> (channel, CdrTemplate) or False
        self._channels: dict[str, tuple[int, object]] = {}
        self._seq: dict[str, int] = {}
        # topic -> (Path topic, points topic, its poses); see append_traj
        self._traj: dict[str, tuple[Topic, Topic, str, list[tuple[int, float, float, float]]]] = {}
        self._traj_sent_t: dict[str, float] = {}
        self._last_t = 0.0
        self._tf_pending: dict[tuple[str, str], tuple[int, dict]] = {}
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
        scene.write_scene(self, site, placement, self.ns(0.0))
        self.flush(force=True)  # header, metadata and attachments reach the disk first
        self._write_bag_metadata()

    @property
    def flush_period_s(self) -> float:
        return self._chunks.period_s

    # --- low-level writing --------------------------------------------------------------------
    def ns(self, t: float) -> int:
        return max(0, self.origin_ns + int(round(float(t) * 1e9)))

    def declare(self, topic: Topic, name: str | None = None):
        """Register ``topic``'s channel (and its schema) if new; returns (channel id, encoder)."""
        name = topic.template if name is None else name
        ch = self._channels.get(name)
        if ch is None:
            full = topic.ros_type
            sid = self._schemas.get(full)
            if sid is None:
                text = schema_text(full)
                sid = self._w.register_schema(full, "ros2msg", text.encode())
                self._schemas[full] = sid
                self._encoders[full] = message_encoder(full, self.codec)
            qos = {"offered_qos_profiles": message_table.offered_qos_profiles(name)}
            cid = self._w.register_channel(name, "cdr", sid, qos)
            ch = (cid, self._encoders[full])
            self._channels[name] = ch
            self._types[name] = full
        return ch

    def write(
        self, topic: Topic, msg: dict, ns: int, seq: int | None = None, name: str | None = None
    ) -> None:
        """Write one ROS message on ``topic`` (``name``: its concrete name, for a template)."""
        name = topic.template if name is None else name
        ch = self._channels.get(name)
        cid, enc = ch if ch is not None else self.declare(topic, name)
        self._add(name, cid, enc(msg), ns, seq)

    def write_fixed(
        self, topic: Topic, build, formats: tuple, values: tuple, ns: int, seq: int | None = None
    ) -> None:
        """``write(topic, build(*values), ns, seq)``, by patching the values into the topic's
        :class:`~runtime.recording.cdr_template.CdrTemplate` when its bytes allow it (the
        same bytes; the ``mcap_ros2`` codec, a benchmark's baseline, always encodes)."""
        name = topic.template
        tpl = self._templates.get(name)
        if tpl is None:
            cid, enc = self._channels.get(name) or self.declare(topic, name)
            tpl = False
            if self.codec == "fast":
                try:
                    tpl = (cid, CdrTemplate(enc, build, formats))
                except ValueError:
                    log.warning("%s: no CDR template, encoding each message", name)
            self._templates[name] = tpl
        if tpl is False:
            self.write(topic, build(*values), ns, seq)
        else:
            self._add(name, tpl[0], tpl[1].encode(*values), ns, seq)

    def _add(self, name: str, cid: int, data: bytes, ns: int, seq: int | None) -> None:
        if seq is None:
            seq = self._seq.get(name, 0)
            self._seq[name] = seq + 1
        self._w.add_message(cid, ns, data, ns, int(seq) & 0xFFFFFFFF)
        self.counts[name] = self.counts.get(name, 0) + 1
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
        self._chunks.flushed()
        self.flushes += 1

    # --- bus messages ---------------------------------------------------------------------------
    def prefix_for(self, filter_name: str) -> str:
        if "{filter}" in self.estimate_prefix:
            return self.estimate_prefix.format(filter=sanitize_filter_name(filter_name))
        return self.estimate_prefix

    def handle(self, m) -> None:
        """Write one bus message: its kind's ``to_ros`` (:mod:`runtime.recording.message_table`)."""
        t = float(m.t)
        if not math.isfinite(t):
            self.skipped += 1  # no timestamp to file it under
            return
        if self._dirty and self._chunks.due(t):
            self.flush()  # a chunk spans at most flush_period_s of run time (module doc)
        self._chunks.wrote(t)
        ns = self.ns(t)
        self._last_t = max(self._last_t, t)
        kind = message_table.kind_of(type(m))
        if kind is not None:
            kind.to_ros(self, m, ns)
        self.send_trajectories(ns)

    def write_tf(self, tf: dict, ns: int) -> None:
        """Write a /tf transform one step late, keeping only the last one per stamp.

        The pipeline can publish two odometries (or estimates) at the same run time, e.g. the
        fuser's catch-up before a filter call at a bump; tf2 rejects a second transform with
        the same frame pair and stamp (``TF_REPEATED_DATA``), so the latest value at a stamp
        replaces the earlier one before either is written."""
        key = (tf["header"]["frame_id"], tf["child_frame_id"])
        pending = self._tf_pending.get(key)
        if pending is not None and pending[0] != ns:
            self.write(TF, {"transforms": [pending[1]]}, pending[0])
        self._tf_pending[key] = (ns, tf)

    def _flush_tf(self) -> None:
        for ns, tf in self._tf_pending.values():
            self.write(TF, {"transforms": [tf]}, ns)
        self._tf_pending.clear()

    def append_traj(
        self, path: Topic, points: Topic, prefix: str, ns: int, x: float, y: float, th: float
    ) -> None:
        """Grow the trajectory on ``path`` (under ``prefix``), thinned to one pose per
        ``trajectory_step_m`` or ``trajectory_step_rad``; it goes out as a ``nav_msgs/Path``
        and again as points on ``points`` (:meth:`send_trajectories`)."""
        name = path.name(prefix=prefix)
        entry = self._traj.get(name)
        if entry is None:
            entry = self._traj[name] = (path, points, points.name(prefix=prefix), [])
        pts = entry[3]
        if pts:
            _, px, py, pth = pts[-1]
            dth = abs(math.remainder(th - pth, math.tau))
            if (
                math.hypot(x - px, y - py) < self.trajectory_step_m
                and dth < self.trajectory_step_rad
            ):
                return
        pts.append((ns, x, y, th))

    def send_trajectories(self, ns: int, force: bool = False) -> None:
        """Re-send every trajectory every ``trajectory_period_s`` of run time (or now)."""
        for name, (path, points, points_name, pts) in self._traj.items():
            sent = self._traj_sent_t.get(name)
            if not force and sent is not None and self._last_t - sent < self.trajectory_period_s:
                continue
            if sent is None and not force:
                self._traj_sent_t[name] = self._last_t  # first one after a full period
                continue
            self.write(path, ros_path(ns, pts), ns, None, name)
            xyz = np.zeros((len(pts), 3))
            xyz[:, :2] = [(x, y) for _, x, y, _ in pts]
            self.write(points, point_cloud(ns, xyz), ns, None, points_name)
            self._traj_sent_t[name] = self._last_t

    def close(self) -> dict:
        """Write the final trajectories, the summary and the footer; returns stats."""
        if self.closed:
            return self.stats()
        self.send_trajectories(self.ns(self._last_t), force=True)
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
        qos = message_table.offered_qos_profiles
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
            "flushes": self.flushes,
            "skipped": self.skipped,
        }

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()
