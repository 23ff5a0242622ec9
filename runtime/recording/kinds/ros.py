"""Building blocks of ROS 2 message dicts shared by the kinds (the ``mcap_ros2``-shaped dicts
the CDR encoder takes: arrays as lists, numpy arrays or ``bytes``; ``stamp`` is a
``builtin_interfaces/Time`` dict), and the frame names of the recording's tf tree."""

from __future__ import annotations

import numpy as np

from runtime.recording.geometry import yaw_to_quat

MAP_FRAME, ODOM_FRAME, BASE_FRAME = "map", "odom", "base_link"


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


def path(ns: int, poses_ns: list[tuple[int, float, float, float]], frame: str = MAP_FRAME) -> dict:
    """``nav_msgs/Path`` of ``(stamp ns, x, y, theta)`` poses."""
    return {
        "header": header(ns, frame),
        "poses": [
            {"header": header(t, frame), "pose": pose2d(x, y, th)} for t, x, y, th in poses_ns
        ],
    }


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


def jsonable(obj):
    """``obj`` with numpy values as plain Python ones, anything else unknown as ``str``."""
    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, float | int | str | bool) or obj is None:
        return obj
    return str(obj)


def loads_dict(text: str) -> dict:
    """A JSON object field read back (``{}`` for an empty, broken or non-object one)."""
    import json

    try:
        value = json.loads(text) if text else {}
    except json.JSONDecodeError:
        return {}
    return value if isinstance(value, dict) else {}
