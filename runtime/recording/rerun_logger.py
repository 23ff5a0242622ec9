"""The Rerun logger: a bus subscriber drawing the run live (rerun-sdk 0.41 to 0.46 API).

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

Cheap by design so it never slows the pipeline: time series are buffered and sent in columns
(``send_columns``); poses and series are drawn at most every ``draw_period_s`` of run time;
particles at most every ``particles_period_s`` of run time and subsampled to
``particles_max``; trajectories re-sent every ``trajectory_period_s`` with thinned points;
streaming cameras drawn at most every ``camera_period_s`` (10 fps), each JPEG forwarded as it is
(``EncodedImage``, no decode) with its frame's tags; a slow sink only makes the bus
drop this subscriber's oldest messages (``Subscription.dropped``).  Replaying a 31 s simulated
run into a ``.rrd`` takes ~0.15 s (it took 1.9 s with one ``log`` per sample).
"""

from __future__ import annotations

import logging
import math
import os
import re
import shutil
import sys
import time
from pathlib import Path

import numpy as np
import rerun as rr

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
from runtime.recording.blueprint import CAMERAS, EVENTS, MAP, PLOTS, camera_path, make_blueprint
from runtime.recording.geometry import sector_outline, subsample_indices
from runtime.recording.rig import camera_geometry

log = logging.getLogger(__name__)
TIMELINE = "run_time"
_NAME_RE = re.compile(r"[^A-Za-z0-9_\-]")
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
TRUTH_COLOR = (255, 255, 255)
LEVELS = {"debug": "DEBUG", "info": "INFO", "warn": "WARN", "warning": "WARN", "error": "ERROR"}


def entity_name(name: str) -> str:
    return _NAME_RE.sub("_", str(name)) or "filter"


def xyz(x, y, z: float = 0.0) -> np.ndarray:
    """Map-frame metres as 3-D points (the map frame unchanged; ``z`` lifts a layer above the
    grid so lines drawn on the floor stay visible)."""
    x = np.asarray(x, dtype=np.float32)
    return np.stack(
        [x, np.asarray(y, dtype=np.float32), np.full_like(x, float(z), dtype=np.float32)], axis=-1
    )


def yaw_quat(theta: float) -> rr.Quaternion:
    return rr.Quaternion(xyzw=[0.0, 0.0, math.sin(0.5 * theta), math.cos(0.5 * theta)])


def heading(theta: float, length: float = 0.3) -> list[list[float]]:
    return [[length * math.cos(theta), length * math.sin(theta), 0.0]]


FLOOR_Z = 0.01  # route, trajectories, particles: just above the grid


def weight_colors(w: np.ndarray) -> np.ndarray:
    """Low weight dark blue → high weight yellow (relative to the largest weight)."""
    w = np.asarray(w, dtype=float)
    top = float(w.max()) if len(w) else 1.0
    s = np.clip(w / top, 0.0, 1.0) if top > 0 else np.zeros_like(w)
    lo, hi = np.array([40, 30, 120]), np.array([255, 230, 40])
    return (lo + s[:, None] * (hi - lo)).astype(np.uint8)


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
    """Draw bus messages into a Rerun recording.  Use like :class:`McapRecorder`:
    construct, ``asyncio.create_task(logger.run())``, then cancel and ``close()``.
    Without a bus, call :meth:`handle` directly (replay).

    ``save_path`` with ``spawn``/``connect``: also write the ``.rrd`` there (both sinks get
    every message), so a run watched live still leaves its file."""

    def __init__(
        self,
        bus,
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
        series_flush_s: float = 0.5,
        queue_size: int = 2_000,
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
        self.series_flush_s = float(series_flush_s)
        self._series: dict[str, tuple[list[float], list[float]]] = {}
        self._series_flushed = time.monotonic()
        self._drawn: dict[str, float] = {}
        self.sub = bus.subscribe("rerun", maxsize=queue_size) if bus is not None else None
        self.closed = False
        self.error: str | None = None
        self.logged = 0
        self._filters: dict[str, int] = {}
        self._last_particles: dict[str, float] = {}
        self._traj: dict[str, list[tuple[float, float]]] = {}
        self._traj_sent: dict[str, float] = {}
        self._truth: GroundTruth | None = None
        self._base_filter: str | None = None  # the filter whose estimate carries base_link
        self._last_odom: Odometry | None = None
        self._contacts: dict[str, bool] = {}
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

    # --- helpers --------------------------------------------------------------------------------
    def _log(self, path: str, arch, static: bool = False) -> None:
        self.rec.log(path, arch, static=static)
        self.logged += 1

    def _due(self, key: str, t: float, force: bool = False, period: float | None = None) -> bool:
        """Rate limit for high-rate streams (gyro, odometry, poses): one draw per
        ``draw_period_s`` of run time per ``key`` — plots need no more, and it keeps the
        logger cheap at the Create's 67 Hz."""
        last = self._drawn.get(key)
        period = self.draw_period_s if period is None else period
        if force or last is None or t - last >= period or t < last:
            self._drawn[key] = t
            return True
        return False

    def _scalar(self, path: str, t: float, value: float) -> None:
        """Time-series samples are buffered and sent in columns (``send_columns``): one call
        per ``series_batch`` samples or per ``series_flush_s`` of wall time instead of one
        ``log`` per sample — the single largest cost of the logger otherwise."""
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
        if path is None:
            self._series_flushed = time.monotonic()

    def _filter_color(self, name: str):
        if name not in self._filters:
            self._filters[name] = len(self._filters)
        return FILTER_COLORS[self._filters[name] % len(FILTER_COLORS)]

    # --- the static scene -----------------------------------------------------------------------
    def _log_scene(self) -> None:
        from placement.occupancy import FREE, OCCUPIED

        self._log(MAP, rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        self._log_rig()
        if self.site is not None:
            occ = self.site.map
            state = np.asarray(occ.state)  # row 0 = bottom, like nav_msgs/OccupancyGrid
            cells = np.full(state.shape, -1, dtype=np.int8)  # ROS: -1 unknown, 0 free, 100 wall
            cells[state == FREE] = 0
            cells[state == OCCUPIED] = 100
            rows, cols = state.shape
            self._log(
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
            self._log(
                f"{MAP}/route",
                rr.LineStrips3D(
                    [xyz(w[:, 0], w[:, 1], FLOOR_Z)], colors=[(120, 120, 255)], radii=0.01
                ),
                static=True,
            )
            # waypoint numbers as everywhere: the start is 0, the waypoints 1..N-1
            self._log(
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
            self._log(
                f"{MAP}/markers",
                rr.Points3D(
                    pos, radii=0.06, colors=[(230, 40, 30)], labels=[str(m.id) for m in ms]
                ),
                static=True,
            )
            vec = np.array([heading(m.theta)[0] for m in ms])
            self._log(
                f"{MAP}/markers/facing",
                rr.Arrows3D(vectors=vec, origins=pos, colors=[(230, 40, 30)]),
                static=True,
            )
            strips = []
            for m in ms:
                o = sector_outline(m.x, m.y, m.theta, mm.alpha, mm.r, mm.R)
                strips.append(xyz(o[:, 0], o[:, 1], FLOOR_Z))
            self._log(
                f"{MAP}/markers/sectors",
                rr.LineStrips3D(strips, colors=[(60, 150, 255, 120)], radii=0.01),
                static=True,
            )

    def _log_rig(self) -> None:
        """Each camera under ``map/base_link`` at its mount (the MCAP's ``/tf_static``), with
        its pinhole: the frames are drawn on the robot in 3-D and in their own 2-D views."""
        for cam in self.cameras.values():
            mount = f"{MAP}/base_link/camera_{cam.index}"
            self._log(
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
            self._log(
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
        if self.rec is None:
            return
        t = float(m.t)
        self._last_t = max(self._last_t, t)
        self.rec.set_time(TIMELINE, duration=t)
        if isinstance(m, CameraFrame):
            # streaming cameras (hardware, 30 fps) are thinned to one frame per
            # camera_period_s; the simulator's observation snapshots are always far apart
            if self._due(f"camera_{m.camera}", t, period=self.camera_period_s):
                self._frames_drawn[m.camera] = m.seq
                self._log(
                    f"{camera_path(m.camera)}/image",
                    rr.EncodedImage(contents=bytes(m.jpeg), media_type="image/jpeg"),
                )
        elif isinstance(m, TagDetections):
            # outline the tags of the frames drawn (or, without frames, at the same thinned rate)
            drawn = self._frames_drawn.get(m.camera)
            if drawn == m.frame_seq or (
                drawn is None and self._due(f"tags_{m.camera}", t, period=self.camera_period_s)
            ):
                self._draw_tags(m)
        elif isinstance(m, GyroSample):
            if self._due("gyro", t):
                self._scalar(f"{PLOTS}/gyro/rate_z", t, float(m.rate_z))
        elif isinstance(m, Odometry):
            prev = self._last_odom
            if prev is None:
                self._last_odom = m
            elif self._due("odom", t):
                if t > prev.t:  # mean speed since the last drawn sample
                    speed = math.hypot(m.x - prev.x, m.y - prev.y) / (t - prev.t)
                    self._scalar(f"{PLOTS}/odom/speed", t, speed)
                self._scalar(f"{PLOTS}/odom/theta", t, float(m.theta))
                self._last_odom = m
        elif isinstance(m, FilterEstimate):
            self._estimate(m, t)
        elif isinstance(m, GroundTruth):
            self._truth = m
            self._append_traj(f"{MAP}/truth/trajectory", m.x, m.y)
            if self._due("truth", t):
                self._draw_truth(m)
        elif isinstance(m, NavEvent):
            detail = " ".join(f"{k}={v}" for k, v in sorted(m.detail.items()))
            wp = f" waypoint {m.waypoint}" if m.waypoint >= 0 else ""
            level = "ERROR" if m.kind == "failure" else "INFO"
            self._log(EVENTS, rr.TextLog(f"[nav] {m.kind}{wp} {detail}".rstrip(), level=level))
        elif isinstance(m, LogLine):
            level = LEVELS.get(str(m.level).lower(), "INFO")
            self._log(EVENTS, rr.TextLog(f"[{m.name}] {m.text}", level=level))
        elif isinstance(m, CreateSensors):
            self._create_state(m)
        self._send_trajectories()
        if time.monotonic() - self._series_flushed >= self.series_flush_s:
            self._flush_series()

    def _draw_tags(self, m: TagDetections) -> None:
        # OpenCV's corners are pixel centres; Rerun's image space starts at the first pixel's
        # top-left corner: half a pixel
        strips = [
            np.vstack([c, c[:1]]) + 0.5
            for c in (np.asarray(d.corners, float).reshape(4, 2) for d in m.detections)
        ]
        labels = [f"{d.tag_id}" for d in m.detections]
        self._log(
            f"{camera_path(m.camera)}/tags",
            rr.LineStrips2D(strips, labels=labels, colors=[(0, 255, 0)], radii=1.5),
        )

    def _draw_truth(self, m: GroundTruth) -> None:
        # one arrow (position + heading + label): half the cost of a point plus an arrow
        arrow = rr.Arrows3D(
            vectors=heading(m.theta),
            origins=xyz([m.x], [m.y], FLOOR_Z),
            colors=[TRUTH_COLOR],
            labels=["truth"],
        )
        self._log(f"{MAP}/truth", arrow)

    def _create_state(self, m: CreateSensors) -> None:
        """Log bumps and wheel drops when they start (the Create streams every 15 ms)."""
        now = {"bump_left": m.bump_left, "bump_right": m.bump_right, "wheel_drop": m.wheel_drop}
        new = [k for k, v in now.items() if v and not self._contacts.get(k, False)]
        self._contacts = now
        if new:
            self._log(EVENTS, rr.TextLog(f"[create] {' '.join(new)}", level="WARN"))

    def _estimate(self, m: FilterEstimate, t: float) -> None:
        name = entity_name(m.filter)
        color = self._filter_color(name)
        base = f"{MAP}/filters/{name}"
        x, y, th = (float(v) for v in np.asarray(m.mean, dtype=float)[:3])
        self._append_traj(f"{base}/trajectory", x, y)
        if not self._due(base, t, force=m.particles is not None):
            return
        arrow = rr.Arrows3D(
            vectors=heading(th), origins=xyz([x], [y], FLOOR_Z), colors=[color], labels=[m.filter]
        )
        self._log(f"{base}/estimate", arrow)
        if self._base_filter is None:
            self._base_filter = name
        if name == self._base_filter:  # the robot (and its cameras) where the filter puts it
            self._log(
                f"{MAP}/base_link",
                rr.Transform3D(translation=[x, y, 0.0], quaternion=yaw_quat(th)),
            )
        cov = np.asarray(m.cov, dtype=float).reshape(3, 3)[:2, :2]
        self._log(
            f"{base}/covariance",
            rr.LineStrips3D([self._ellipse(x, y, cov)], colors=[color], radii=0.01),
        )
        last = self._last_particles.get(name)
        if (
            m.particles is not None
            and len(m.particles)
            and (last is None or t - last >= self.particles_period_s)
        ):
            P = np.asarray(m.particles, dtype=float)
            keep = subsample_indices(len(P), self.particles_max)
            w = np.ones(len(P)) if m.weights is None else np.asarray(m.weights, dtype=float)
            self._log(
                f"{base}/particles",
                rr.Points3D(
                    xyz(P[keep, 0], P[keep, 1], FLOOR_Z),
                    radii=0.02,
                    colors=weight_colors(w[keep]),
                ),
            )
            self._last_particles[name] = t
        self._scalar(f"{PLOTS}/spread/{name}", t, float(m.spread))
        self._scalar(f"{PLOTS}/ess/{name}", t, float(m.ess))
        if self._truth is not None:
            err = math.hypot(x - self._truth.x, y - self._truth.y)
            self._scalar(f"{PLOTS}/error/{name}", t, err)

    @staticmethod
    def _ellipse(x: float, y: float, cov: np.ndarray, n_sigma: float = 2.0) -> np.ndarray:
        vals, vecs = np.linalg.eigh(0.5 * (cov + cov.T))
        vals = np.sqrt(np.clip(vals, 0.0, None)) * n_sigma
        a = np.linspace(0, 2 * math.pi, 25)
        pts = (vecs @ (vals[:, None] * np.stack([np.cos(a), np.sin(a)]))).T
        return xyz(x + pts[:, 0], y + pts[:, 1], FLOOR_Z)

    def _append_traj(self, path: str, x: float, y: float) -> None:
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
            color = TRUTH_COLOR if "/truth/" in path else self._filter_color(path.split("/")[2])
            strip = xyz(a[:, 0], a[:, 1], FLOOR_Z)
            self._log(path, rr.LineStrips3D([strip], colors=[color], radii=0.015))
            self._traj_sent[path] = self._last_t

    # --- the bus loop ---------------------------------------------------------------------------
    async def run(self) -> None:
        if self.sub is None:
            return
        while True:
            m = await self.sub.get()
            try:
                self.handle(m)
            finally:
                self.sub.done()

    def close(self) -> dict:
        """Draw what is still queued and the final trajectories, then flush and disconnect."""
        if not self.closed:
            if self.sub is not None:
                while not self.sub.queue.empty():
                    self.handle(self.sub.queue.get_nowait())
                self.sub.done()
            if self.rec is not None:
                self.rec.set_time(TIMELINE, duration=self._last_t)
                self._send_trajectories(force=True)
                self._flush_series()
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
            "dropped": self.sub.dropped if self.sub is not None else 0,
            "error": self.error,
        }


__all__ = ["CAMERAS", "RerunLogger", "TIMELINE", "parse_sink", "spawn_problem"]
