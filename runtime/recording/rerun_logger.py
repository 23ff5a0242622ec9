"""The Rerun logger: draws the run live (rerun-sdk 0.41 to 0.46 API).

How each message type is drawn is the message table's (:mod:`runtime.recording.message_table`):
:meth:`RerunLogger.handle` looks the message's kind up and calls its ``rerun``, which draws
through the logger's helpers (:meth:`~RerunLogger.log`, :meth:`~RerunLogger.scalar`,
:meth:`~RerunLogger.due`, :meth:`~RerunLogger.append_traj`).  Live, it is fed by the sinks'
host (:mod:`runtime.pipeline.sinks`); replay and ``to_rrd`` call :meth:`handle` directly.

Sinks: ``save:PATH`` (an ``.rrd`` file; the runtime's default is the ``.mcap`` path with the
suffix ``.rrd``), ``spawn`` (start a viewer), ``connect:URL`` (a running viewer's gRPC URL,
``connect`` alone for the default), ``off``.

Timeline ``run_time``: the run clock as a duration in seconds (``rr.set_time(...,
duration=t)``), the same in the simulator (simulated seconds) and on hardware.

The map is 3-D in ROS's conventions (REP 103), as ``rerun mcap convert`` of the MCAP shows
it: ``map`` is right-handed with z up (x right, y up seen from above), in metres, the same
numbers as the MCAP's map frame; the occupancy grid is a ``GridMap`` with ROS's cell values
and RViz's map colours, as Rerun's importer draws ``/map``.  ``map/base_link`` follows the
run's filter estimate (map→odom→base_link in the MCAP's ``/tf``); each camera hangs under it
at its mount (``camera_<i>``: x forward, z up, like the MCAP's ``camera_i`` frame) with its
pinhole, so the frames show as frustums on the robot and in their own 2-D views.

Entity paths::

    map/grid, map/markers, map/markers/facing, map/markers/sectors, map/route, map/waypoints
    map/truth (arrow: position + heading), map/truth/trajectory
    map/filters/<name>/{estimate (arrow), covariance (2σ ellipse), particles, trajectory}
    map/base_link/camera_<i>/image (pinhole + frames), map/base_link/camera_<i>/image/tags
    plots/spread/<name>, plots/ess/<name>, plots/error/<name>, plots/gyro/rate_z,
    plots/odom/{speed, theta}
    events (navigation events and log lines)

Cheap by design so it never slows the pipeline: time series and the true pose's arrow are
buffered and sent in columns
(``send_columns``, at the latest when the sinks' host calls :meth:`RerunLogger.flush`); poses
and series are drawn at most every ``draw_period_s`` of run time;
particles at most every ``particles_period_s`` of run time and subsampled to
``particles_max``; trajectories re-sent every ``trajectory_period_s`` with thinned points;
streaming cameras drawn at most every ``camera_period_s`` (10 fps), each JPEG forwarded as it is
(``EncodedImage``, no decode) with its frame's tags; a slow sink only makes the host drop
(and count) messages, never the robot wait.  Replaying a 31 s simulated
run into a ``.rrd`` takes ~0.15 s (it took 1.9 s with one ``log`` per sample).
"""

from __future__ import annotations

import logging
import math
import os
import shutil
import sys
from pathlib import Path

import numpy as np
import rerun as rr

from runtime.recording import message_table
from runtime.recording.blueprint import CAMERAS, MAP, camera_path, make_blueprint
from runtime.recording.geometry import sector_outline
from runtime.recording.rerun_draw import (
    FLOOR_Z,
    TRUTH_COLOR,
    entity_name,
    heading,
    weight_colors,
    xyz,
    yaw_quat,
)
from runtime.recording.rig import camera_geometry

log = logging.getLogger(__name__)
TIMELINE = "run_time"
FILTER_COLORS = [
    (230, 80, 40),
    (40, 160, 230),
    (60, 200, 90),
    (220, 60, 200),
    (240, 200, 40),
    (130, 100, 240),
    (40, 220, 210),
    (250, 140, 160),
]


def parse_sink(sink: str) -> tuple[str, str | None]:
    if sink == "off" or sink == "spawn":
        return sink, None
    if sink.startswith("save:") and len(sink) > 5:
        return "save", sink[5:]
    if sink == "connect":
        return "connect", None
    if sink.startswith("connect:") and len(sink) > 8:
        return "connect", sink[8:]
    raise ValueError(f"rerun sink must be save:PATH, spawn, connect[:URL] or off, got {sink!r}")


SPAWN_URL = "rerun+http://127.0.0.1:9876/proxy"  # where rr.spawn's viewer listens


def viewer_executable() -> str | None:
    """The ``rerun`` viewer binary: on ``PATH``, or beside this Python (a venv's ``bin/`` that
    is not on ``PATH`` when the tool is started as ``.venv/bin/robot-run``)."""
    found = shutil.which("rerun")
    if found:
        return found
    beside = Path(sys.executable).parent / ("rerun.exe" if os.name == "nt" else "rerun")
    return str(beside) if beside.is_file() and os.access(beside, os.X_OK) else None


def spawn_problem(env: dict | None = None) -> str | None:
    """Why ``spawn`` cannot open a viewer window here, or None.

    Checked up front: without a display the viewer process dies, and the SDK then waits for it
    and for every flush until its timeouts (about 25 s) and keeps nothing."""
    env = os.environ if env is None else env
    if sys.platform.startswith(("linux", "freebsd", "openbsd", "netbsd")) and not (
        env.get("DISPLAY") or env.get("WAYLAND_DISPLAY")
    ):
        return "no display (DISPLAY and WAYLAND_DISPLAY are unset)"
    if viewer_executable() is None:
        return "no rerun viewer found (the 'rerun' command of rerun-sdk is not on PATH)"
    return None


class RerunLogger:
    """Draw bus messages into a Rerun recording.  Use like :class:`McapRecorder`: construct,
    :meth:`handle` each message (:meth:`flush` now and then sends the buffered series), then
    :meth:`close`.

    ``save_path`` with ``spawn``/``connect``: also write the ``.rrd`` there (both sinks get
    every message), so a run watched live still leaves its file."""

    def __init__(
        self,
        sink: str,
        site,
        placement=None,
        rig=None,
        application_id: str = "rctag-robot",
        recording_id: str | None = None,
        *,
        particles_period_s: float = 0.5,
        particles_max: int = 400,
        trajectory_period_s: float = 2.0,
        trajectory_step_m: float = 0.05,
        draw_period_s: float = 0.05,
        camera_period_s: float = 0.1,
        series_batch: int = 200,
        save_path: str | Path | None = None,
    ) -> None:
        self.kind, self.target = parse_sink(sink)
        self.site = site
        self.placement = placement
        self.cameras = {c.index: c for c in camera_geometry(rig)}
        self.particles_period_s = float(particles_period_s)
        self.particles_max = int(particles_max)
        self.trajectory_period_s = float(trajectory_period_s)
        self.trajectory_step_m = float(trajectory_step_m)
        self.draw_period_s = float(draw_period_s)
        self.camera_period_s = float(camera_period_s)
        self._frames_drawn: dict[int, int] = {}
        self.series_batch = int(series_batch)
        self._series: dict[str, tuple[list[float], list[float]]] = {}
        # pose arrows sent in columns like the series: path -> (times, vectors, origins)
        self._arrows: dict[str, tuple[list[float], list, list]] = {}
        self._t = 0.0  # the time of the message being drawn
        self._time_set: float | None = None  # the time last given to the stream
        self._drawn: dict[str, float] = {}
        self.closed = False
        self.error: str | None = None
        self.logged = 0
        self.memo: dict = {}  # what the kinds remember between messages (message_table)
        self._filters: dict[str, int] = {}
        self._traj: dict[str, list[tuple[float, float]]] = {}
        self._traj_sent: dict[str, float] = {}
        self._last_t = 0.0
        self.rec: rr.RecordingStream | None = None
        self.save_path: str | None = self.target if self.kind == "save" else None
        if self.kind == "off":
            return
        self.rec = rr.RecordingStream(application_id, recording_id=recording_id)
        bounds = None
        if site is not None:
            occ = site.map
            x0, y0 = float(occ.origin[0]), float(occ.origin[1])
            rows, cols = occ.state.shape
            bounds = (x0, y0, x0 + cols * occ.resolution, y0 + rows * occ.resolution)
        blueprint = make_blueprint(sorted(self.cameras), bounds)
        if self.kind == "save":
            Path(self.target).parent.mkdir(parents=True, exist_ok=True)
            self.rec.save(self.target)
        else:
            url = self.target
            if self.kind == "spawn":
                problem = spawn_problem()
                if problem is not None:
                    raise RuntimeError(f"rerun spawn: {problem}")
                rr.spawn(connect=False, executable_path=viewer_executable())
                url = SPAWN_URL
            self.save_path = None if save_path is None else str(save_path)
            if self.save_path is not None:
                Path(self.save_path).parent.mkdir(parents=True, exist_ok=True)
                self.rec.set_sinks(rr.GrpcSink(url), rr.FileSink(self.save_path))
            else:
                self.rec.connect_grpc(url)
        self.rec.send_blueprint(blueprint, make_active=True, make_default=True)
        self._log_scene()

    # --- what the kinds draw with ---------------------------------------------------------------
    def log(self, path: str, arch, static: bool = False) -> None:
        # The timeline is set only when something is logged at a new time: most messages
        # draw nothing (rate limits, columns) and ``set_time`` is a cost of its own.
        if not static and self._time_set != self._t:
            self.rec.set_time(TIMELINE, duration=self._t)
            self._time_set = self._t
        self.rec.log(path, arch, static=static)
        self.logged += 1

    def arrow(self, path: str, t: float, vector, origin, color, label: str) -> None:
        """A pose arrow at run time ``t`` (position + heading), buffered and sent in columns
        like :meth:`scalar`; its colour and label are logged once, as static."""
        buf = self._arrows.get(path)
        if buf is None:
            buf = self._arrows[path] = ([], [], [])
            self.log(path, rr.Arrows3D.from_fields(colors=[color], labels=[label]), static=True)
        buf[0].append(t)
        buf[1].append(vector)
        buf[2].append(origin)
        self.logged += 1
        if len(buf[0]) >= self.series_batch:
            self._flush_arrows(path)

    def _flush_arrows(self, path: str | None = None) -> None:
        for p in [path] if path is not None else list(self._arrows):
            ts, vs, os_ = self._arrows[p]
            if ts:
                self.rec.send_columns(
                    p,
                    indexes=[rr.TimeColumn(TIMELINE, duration=np.asarray(ts))],
                    columns=rr.Arrows3D.columns(
                        vectors=np.asarray(vs, dtype=np.float32),
                        origins=np.asarray(os_, dtype=np.float32),
                    ),
                )
                ts.clear()
                vs.clear()
                os_.clear()

    def due(self, key: str, t: float, force: bool = False, period: float | None = None) -> bool:
        """Rate limit for high-rate streams (gyro, odometry, poses): one draw per
        ``draw_period_s`` of run time per ``key`` — plots need no more, and it keeps the
        logger cheap at the Create's 67 Hz."""
        last = self._drawn.get(key)
        period = self.draw_period_s if period is None else period
        if force or last is None or t - last >= period or t < last:
            self._drawn[key] = t
            return True
        return False

    def scalar(self, path: str, t: float, value: float) -> None:
        """Time-series samples are buffered and sent in columns (``send_columns``): one call
        per ``series_batch`` samples or per :meth:`flush` instead of one ``log`` per sample —
        the single largest cost of the logger otherwise."""
        ts, vs = self._series.setdefault(path, ([], []))
        ts.append(t)
        vs.append(value)
        self.logged += 1
        if len(ts) >= self.series_batch:
            self._flush_series(path)

    def _flush_series(self, path: str | None = None) -> None:
        for p in [path] if path is not None else list(self._series):
            ts, vs = self._series[p]
            if ts:
                self.rec.send_columns(
                    p,
                    indexes=[rr.TimeColumn(TIMELINE, duration=np.asarray(ts))],
                    columns=rr.Scalars.columns(scalars=np.asarray(vs)),
                )
                ts.clear()
                vs.clear()

    def filter_color(self, name: str):
        if name not in self._filters:
            self._filters[name] = len(self._filters)
        return FILTER_COLORS[self._filters[name] % len(FILTER_COLORS)]

    # --- the static scene -----------------------------------------------------------------------
    def _log_scene(self) -> None:
        from placement.occupancy import FREE, OCCUPIED

        self.log(MAP, rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        self._log_rig()
        if self.site is not None:
            occ = self.site.map
            state = np.asarray(occ.state)  # row 0 = bottom, like nav_msgs/OccupancyGrid
            cells = np.full(state.shape, -1, dtype=np.int8)  # ROS: -1 unknown, 0 free, 100 wall
            cells[state == FREE] = 0
            cells[state == OCCUPIED] = 100
            rows, cols = state.shape
            self.log(
                f"{MAP}/grid",
                rr.GridMap(
                    data=cells.tobytes(),
                    format=rr.components.ImageFormat(
                        width=cols, height=rows, color_model="L", channel_datatype="U8"
                    ),
                    cell_size=float(occ.resolution),
                    translation=[float(occ.origin[0]), float(occ.origin[1]), 0.0],
                    colormap=rr.components.Colormap.RvizMap,
                ),
                static=True,
            )
            w = np.asarray(self.site.waypoints, dtype=float)
            self.log(
                f"{MAP}/route",
                rr.LineStrips3D(
                    [xyz(w[:, 0], w[:, 1], FLOOR_Z)], colors=[(120, 120, 255)], radii=0.01
                ),
                static=True,
            )
            # waypoint numbers as everywhere: the start is 0, the waypoints 1..N-1
            self.log(
                f"{MAP}/waypoints",
                rr.Points3D(
                    xyz(w[:, 0], w[:, 1], FLOOR_Z),
                    radii=0.08,
                    colors=[(90, 90, 255)],
                    labels=["start"] + [str(i) for i in range(1, len(w))],
                ),
                static=True,
            )
        if self.placement is not None and self.placement.markers:
            mm = self.site.marker_model
            ms = self.placement.markers
            z = float(mm.mount_height)  # the tags hang at the lenses' height, as in /markers
            pos = xyz([m.x for m in ms], [m.y for m in ms], z)
            self.log(
                f"{MAP}/markers",
                rr.Points3D(
                    pos, radii=0.06, colors=[(230, 40, 30)], labels=[str(m.id) for m in ms]
                ),
                static=True,
            )
            vec = np.array([heading(m.theta)[0] for m in ms])
            self.log(
                f"{MAP}/markers/facing",
                rr.Arrows3D(vectors=vec, origins=pos, colors=[(230, 40, 30)]),
                static=True,
            )
            strips = []
            for m in ms:
                o = sector_outline(m.x, m.y, m.theta, mm.alpha, mm.r, mm.R)
                strips.append(xyz(o[:, 0], o[:, 1], FLOOR_Z))
            self.log(
                f"{MAP}/markers/sectors",
                rr.LineStrips3D(strips, colors=[(60, 150, 255, 120)], radii=0.01),
                static=True,
            )

    def _log_rig(self) -> None:
        """Each camera under ``map/base_link`` at its mount (the MCAP's ``/tf_static``), with
        its pinhole: the frames are drawn on the robot in 3-D and in their own 2-D views."""
        for cam in self.cameras.values():
            mount = f"{MAP}/base_link/camera_{cam.index}"
            self.log(
                mount,
                rr.Transform3D(
                    translation=[
                        cam.offset * math.cos(cam.yaw),
                        cam.offset * math.sin(cam.yaw),
                        cam.mount_height,
                    ],
                    quaternion=yaw_quat(cam.yaw),
                ),
                static=True,
            )
            self.log(
                camera_path(cam.index),
                rr.Pinhole(
                    image_from_camera=np.asarray(cam.K, dtype=float).reshape(3, 3),
                    resolution=[cam.width, cam.height],
                    camera_xyz=rr.ViewCoordinates.FLU,  # the camera_i frame: x forward, z up
                    image_plane_distance=0.25,
                ),
                static=True,
            )

    # --- bus messages ---------------------------------------------------------------------------
    def handle(self, m) -> None:
        """Draw one bus message: its kind's ``rerun`` (:mod:`runtime.recording.message_table`)."""
        if self.rec is None:
            return
        t = float(m.t)
        self._last_t = max(self._last_t, t)
        self._t = t  # set on the stream by the first log() at this time
        kind = message_table.kind_of(type(m))
        if kind is not None and kind.rerun is not None:
            kind.rerun(self, m, t)
        self._send_trajectories()

    def flush(self) -> None:
        """Send the buffered time series (the sinks' host calls it about once a second)."""
        if self.rec is not None:
            self._flush_series()
            self._flush_arrows()

    def append_traj(self, path: str, x: float, y: float) -> None:
        """Grow the trajectory drawn at ``path`` (thinned to ``trajectory_step_m``)."""
        pts = self._traj.setdefault(path, [])
        if pts and math.hypot(x - pts[-1][0], y - pts[-1][1]) < self.trajectory_step_m:
            return
        pts.append((x, y))

    def _send_trajectories(self, force: bool = False) -> None:
        for path, pts in self._traj.items():
            sent = self._traj_sent.get(path)
            if len(pts) < 2 or (
                not force and sent is not None and self._last_t - sent < self.trajectory_period_s
            ):
                continue
            a = np.asarray(pts)
            color = TRUTH_COLOR if "/truth/" in path else self.filter_color(path.split("/")[2])
            strip = xyz(a[:, 0], a[:, 1], FLOOR_Z)
            self.log(path, rr.LineStrips3D([strip], colors=[color], radii=0.015))
            self._traj_sent[path] = self._last_t

    def close(self) -> dict:
        """Draw the final trajectories, then flush and disconnect."""
        if not self.closed:
            if self.rec is not None:
                self._t = self._last_t
                self._send_trajectories(force=True)
                self._flush_series()
                self._flush_arrows()
                # A viewer that went away (or never came) must not fail the run's shutdown.
                try:
                    self.rec.flush(timeout_sec=30.0 if self.kind == "save" else 5.0)
                except RuntimeError as err:
                    self.error = str(err).splitlines()[0]
                    log.warning("rerun sink %s: %s", self.kind, self.error)
                self.rec.disconnect()
            self.closed = True
        return {
            "sink": self.kind,
            "target": self.target,
            "save_path": self.save_path,
            "logged": self.logged,
            "error": self.error,
        }


__all__ = [
    "CAMERAS",
    "RerunLogger",
    "TIMELINE",
    "entity_name",
    "parse_sink",
    "spawn_problem",
    "weight_colors",
]
