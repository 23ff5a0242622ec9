"""Our bus messages (and the static scene) as ROS 2 message dicts for the CDR encoder.

Every function returns a plain dict shaped like the ROS 2 type (the ``mcap_ros2`` encoder takes
dicts); arrays are Python lists or ``bytes``.  ``stamp`` is a ``builtin_interfaces/Time`` dict.
"""

from __future__ import annotations

import json
import math

import numpy as np

from runtime.messages import (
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
from runtime.recording.geometry import sector_outline, subsample_indices, yaw_to_quat
from runtime.recording.rig import CameraGeometry

LOG_LEVELS = {"debug": 10, "info": 20, "warn": 30, "warning": 30, "error": 40, "fatal": 50}
LEVEL_NAMES = {10: "debug", 20: "info", 30: "warn", 40: "error", 50: "fatal"}
MAP_FRAME, ODOM_FRAME, BASE_FRAME = "map", "odom", "base_link"
# camera_i (x forward, z up) -> camera_i_optical (z forward, x right, y down): REP 103/105
OPTICAL_ROTATION = {"x": -0.5, "y": 0.5, "z": -0.5, "w": 0.5}


def stamp(ns: int) -> dict:
    ns = max(0, int(ns))
    return {"sec": ns // 1_000_000_000, "nanosec": ns % 1_000_000_000}


def header(ns: int, frame: str) -> dict:
    return {"stamp": stamp(ns), "frame_id": frame}


def pose2d(x: float, y: float, theta: float, z: float = 0.0) -> dict:
    return {
        "position": {"x": float(x), "y": float(y), "z": float(z)},
        "orientation": yaw_to_quat(theta),
    }


def cov6(cov3: np.ndarray) -> list[float]:
    """(x, y, theta) covariance into ROS's 6×6 (x, y, z, roll, pitch, yaw) row-major layout."""
    c = np.zeros((6, 6))
    idx = [0, 1, 5]
    c3 = np.asarray(cov3, dtype=float).reshape(3, 3)
    for a in range(3):
        for b in range(3):
            c[idx[a], idx[b]] = c3[a, b]
    return c.reshape(-1).tolist()


def transform(ns: int, parent: str, child: str, x, y, z, rotation: dict) -> dict:
    return {
        "header": header(ns, parent),
        "child_frame_id": child,
        "transform": {
            "translation": {"x": float(x), "y": float(y), "z": float(z)},
            "rotation": rotation,
        },
    }


# --- bus messages -----------------------------------------------------------------------------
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


def imu(m: GyroSample, ns: int) -> dict:
    unknown = [-1.0] + [0.0] * 8  # REP 145: covariance[0] = -1 means "not provided"
    return {
        "header": header(ns, BASE_FRAME),
        "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0},
        "orientation_covariance": unknown,
        "angular_velocity": {"x": 0.0, "y": 0.0, "z": float(m.rate_z)},
        "angular_velocity_covariance": [0.0] * 9,
        "linear_acceleration": {"x": 0.0, "y": 0.0, "z": 0.0},
        "linear_acceleration_covariance": unknown,
    }


def gyro_raw(m: GyroSample, ns: int) -> dict:
    return {
        "header": header(ns, BASE_FRAME),
        "t": float(m.t),
        "seq": int(m.seq) & 0xFFFFFFFF,
        "rate_z": float(m.rate_z),
        "raw_z": int(m.raw_z),
        "temperature_c": float(m.temperature_c),
    }


def odometry(m: Odometry, ns: int, dt: float) -> dict:
    v = m.d_lin / dt if dt > 0 else 0.0
    w = m.d_ang / dt if dt > 0 else 0.0
    return {
        "header": header(ns, ODOM_FRAME),
        "child_frame_id": BASE_FRAME,
        "pose": {"pose": pose2d(m.x, m.y, m.theta), "covariance": [0.0] * 36},
        "twist": {
            "twist": {
                "linear": {"x": v, "y": 0.0, "z": 0.0},
                "angular": {"x": 0.0, "y": 0.0, "z": w},
            },
            "covariance": [0.0] * 36,
        },
    }


def odometry_delta(m: Odometry, ns: int) -> dict:
    return {
        "header": header(ns, ODOM_FRAME),
        "t": float(m.t),
        "x": float(m.x),
        "y": float(m.y),
        "theta": float(m.theta),
        "d_lin": float(m.d_lin),
        "d_ang": float(m.d_ang),
        "angle_source": str(m.angle_source),
    }


def create_state(m: CreateSensors, ns: int) -> dict:
    return {
        "header": header(ns, BASE_FRAME),
        "t": float(m.t),
        "bump_left": bool(m.bump_left),
        "bump_right": bool(m.bump_right),
        "wheel_drop": bool(m.wheel_drop),
        "distance_mm": int(m.distance_mm),
        "angle_deg": int(m.angle_deg),
        "oi_mode": int(m.oi_mode),
        "battery_charge_mah": int(m.battery_charge_mah),
        "battery_capacity_mah": int(m.battery_capacity_mah),
        "voltage_mv": int(m.voltage_mv),
        "current_ma": int(m.current_ma),
        "temperature_c": int(m.temperature_c),
        "corrupt_frames": int(m.corrupt_frames),
    }


def drive_command(m: DriveCommand, ns: int) -> dict:
    return {
        "header": header(ns, BASE_FRAME),
        "t": float(m.t),
        "velocity_mm_s": int(m.velocity_mm_s),
        "radius_mm": int(m.radius_mm),
    }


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


TAG_OUTLINE = {"r": 0.1, "g": 1.0, "b": 0.2, "a": 1.0}
_CLEAR = {"r": 0.0, "g": 0.0, "b": 0.0, "a": 0.0}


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


def estimate(m: FilterEstimate, ns: int) -> dict:
    x, y, th = (float(v) for v in np.asarray(m.mean, dtype=float)[:3])
    return {
        "header": header(ns, MAP_FRAME),
        "pose": {"pose": pose2d(x, y, th), "covariance": cov6(m.cov)},
    }


def particles(m: FilterEstimate, ns: int, max_particles: int) -> tuple[dict, np.ndarray]:
    """PoseArray of at most ``max_particles`` particles and the indices it kept."""
    p = np.asarray(m.particles, dtype=float)
    keep = subsample_indices(len(p), max_particles)
    poses = [pose2d(a, b, c) for a, b, c in p[keep, :3]]
    return {"header": header(ns, MAP_FRAME), "poses": poses}, keep


def point_cloud(ns: int, xyz: np.ndarray, weight: np.ndarray | None = None) -> dict:
    """``sensor_msgs/PointCloud2`` of points in the map frame (x, y, z float32, and a
    ``weight`` field when given): the form in which Rerun's MCAP importer draws points (it has
    no conversion for ``PoseArray`` or ``nav_msgs/Path``), Foxglove too."""
    pts = np.asarray(xyz, dtype=np.float32).reshape(-1, 3)
    names = ["x", "y", "z"]
    cols = [pts[:, 0], pts[:, 1], pts[:, 2]]
    if weight is not None:
        names.append("weight")
        cols.append(np.asarray(weight, dtype=np.float32).reshape(-1))
    data = np.ascontiguousarray(np.column_stack(cols).astype("<f4"))
    step = 4 * len(names)
    return {
        "header": header(ns, MAP_FRAME),
        "height": 1,
        "width": len(pts),
        "fields": [
            {"name": n, "offset": 4 * i, "datatype": 7, "count": 1}  # FLOAT32
            for i, n in enumerate(names)
        ],
        "is_bigendian": False,
        "point_step": step,
        "row_step": step * len(pts),
        "data": data.tobytes(),
        "is_dense": True,
    }


def filter_state(m: FilterEstimate, ns: int, weights: np.ndarray | None) -> dict:
    n = 0 if m.particles is None else len(m.particles)
    return {
        "header": header(ns, MAP_FRAME),
        "t": float(m.t),
        "filter": str(m.filter),
        "mean": np.asarray(m.mean, dtype=float).reshape(-1)[:3].tolist(),
        "cov": np.asarray(m.cov, dtype=float).reshape(-1)[:9].tolist(),
        "ess": float(m.ess),
        "spread": float(m.spread),
        "timing_ms_json": json.dumps(_jsonable(m.timing_ms), sort_keys=True),
        "n_particles": n,
        "weights": [] if weights is None else np.asarray(weights, dtype=np.float32),
    }


def ground_truth(m: GroundTruth, ns: int) -> dict:
    return {"header": header(ns, MAP_FRAME), "pose": pose2d(m.x, m.y, m.theta)}


def nav_event(m: NavEvent, ns: int) -> dict:
    return {
        "header": header(ns, MAP_FRAME),
        "t": float(m.t),
        "kind": str(m.kind),
        "waypoint": int(m.waypoint),
        "detail_json": json.dumps(_jsonable(m.detail), sort_keys=True),
    }


def log(m: LogLine, ns: int) -> dict:
    return {
        "stamp": stamp(ns),
        "level": LOG_LEVELS.get(str(m.level).lower(), 20),
        "name": str(m.name),
        "msg": str(m.text),
    }


def path(ns: int, poses_ns: list[tuple[int, float, float, float]], frame: str = MAP_FRAME) -> dict:
    return {
        "header": header(ns, frame),
        "poses": [
            {"header": header(t, frame), "pose": pose2d(x, y, th)} for t, x, y, th in poses_ns
        ],
    }


def _jsonable(obj):
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, float | int | str | bool) or obj is None:
        return obj
    return str(obj)


# --- the static scene -------------------------------------------------------------------------
def occupancy_grid(occ, ns: int) -> dict:
    """ROS's OccupancyGrid: row-major from the bottom-left cell, like our grid (row 0 = bottom)."""
    from placement.occupancy import FREE, OCCUPIED

    state = np.asarray(occ.state)
    data = np.full(state.shape, -1, dtype=np.int8)
    data[state == FREE] = 0
    data[state == OCCUPIED] = 100
    rows, cols = state.shape
    return {
        "header": header(ns, MAP_FRAME),
        "info": {
            "map_load_time": stamp(ns),
            "resolution": float(occ.resolution),
            "width": int(cols),
            "height": int(rows),
            "origin": pose2d(occ.origin[0], occ.origin[1], 0.0),
        },
        "data": data.reshape(-1),  # numpy int8: the encoder copies it in one go
    }


def _color(r, g, b, a=1.0) -> dict:
    return {"r": float(r), "g": float(g), "b": float(b), "a": float(a)}


def marker_array(placement, model, ns: int) -> dict:
    """Each marker: an arrow (where it faces), its ID as text and its visibility sector."""
    markers = []
    for m in placement.markers:
        h = header(ns, MAP_FRAME)
        z = float(model.mount_height)
        markers.append(
            {
                "header": h,
                "ns": "markers",
                "id": int(m.id),
                "type": 0,  # ARROW
                "pose": pose2d(m.x, m.y, m.theta, z),
                "scale": {"x": 0.3, "y": 0.05, "z": 0.05},
                "color": _color(0.9, 0.2, 0.1),
            }
        )
        markers.append(
            {
                "header": h,
                "ns": "marker_ids",
                "id": int(m.id),
                "type": 9,  # TEXT_VIEW_FACING
                "pose": pose2d(m.x, m.y, 0.0, z + 0.2),
                "scale": {"x": 0.0, "y": 0.0, "z": 0.2},
                "color": _color(1.0, 1.0, 1.0),
                "text": str(m.id),
            }
        )
        outline = sector_outline(m.x, m.y, m.theta, model.alpha, model.r, model.R)
        markers.append(
            {
                "header": h,
                "ns": "visibility_sectors",
                "id": int(m.id),
                "type": 4,  # LINE_STRIP
                "pose": pose2d(0.0, 0.0, 0.0),
                "scale": {"x": 0.02, "y": 0.0, "z": 0.0},
                "color": _color(0.2, 0.6, 1.0, 0.6),
                "points": [{"x": float(a), "y": float(b), "z": 0.0} for a, b in outline],
            }
        )
    return {"markers": markers}


def route(site, ns: int) -> dict:
    poses = []
    w = np.asarray(site.waypoints, dtype=float)
    for i, (x, y) in enumerate(w):
        if i + 1 < len(w):
            th = math.atan2(w[i + 1, 1] - y, w[i + 1, 0] - x)
        else:
            th = poses[-1][3] if poses else 0.0
        poses.append((ns, x, y, th))
    return path(ns, poses)


def tf_static(cams: list[CameraGeometry], ns: int) -> dict:
    tfs = []
    for c in cams:
        tfs.append(
            transform(
                ns,
                BASE_FRAME,
                c.frame,
                c.offset * math.cos(c.yaw),
                c.offset * math.sin(c.yaw),
                c.mount_height,
                yaw_to_quat(c.yaw),
            )
        )
        tfs.append(transform(ns, c.frame, c.optical_frame, 0.0, 0.0, 0.0, OPTICAL_ROTATION))
    return {"transforms": tfs}
