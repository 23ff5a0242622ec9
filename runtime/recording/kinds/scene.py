"""The static scene the recorder writes once at the start, latched (transient_local):
``/tf_static`` (base_link→camera_i→camera_i_optical, from the rig), ``/map``
(nav_msgs/OccupancyGrid), ``/route`` (nav_msgs/Path of the waypoints) and ``/markers``
(visualization_msgs/MarkerArray: arrow, ID text, visibility sector).  It comes from the site,
the placement and the rig, not from a bus message; the Rerun logger draws the same scene
itself (:meth:`runtime.recording.rerun_logger.RerunLogger._log_scene`)."""

from __future__ import annotations

import math

import numpy as np

from runtime.recording.geometry import sector_outline, yaw_to_quat
from runtime.recording.kinds.base import Topic
from runtime.recording.kinds.ros import BASE_FRAME, MAP_FRAME, header, path, pose2d, stamp
from runtime.recording.kinds.ros import transform as tf_transform
from runtime.recording.rig import CameraGeometry

TF_STATIC = Topic("/tf_static", "tf2_msgs/msg/TFMessage", latched=True)
MAP = Topic("/map", "nav_msgs/msg/OccupancyGrid", latched=True)
ROUTE = Topic("/route", "nav_msgs/msg/Path", latched=True)
MARKERS = Topic("/markers", "visualization_msgs/msg/MarkerArray", latched=True)
TOPICS = (TF_STATIC, MAP, ROUTE, MARKERS)
# camera_i (x forward, z up) -> camera_i_optical (z forward, x right, y down): REP 103/105
OPTICAL_ROTATION = {"x": -0.5, "y": 0.5, "z": -0.5, "w": 0.5}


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
            tf_transform(
                ns,
                BASE_FRAME,
                c.frame,
                c.offset * math.cos(c.yaw),
                c.offset * math.sin(c.yaw),
                c.mount_height,
                yaw_to_quat(c.yaw),
            )
        )
        tfs.append(tf_transform(ns, c.frame, c.optical_frame, 0.0, 0.0, 0.0, OPTICAL_ROTATION))
    return {"transforms": tfs}


def write_scene(out, site, placement, ns: int) -> None:
    """The static scene, in the order the recorder has always written it."""
    cams = list(out.cameras.values())
    if cams:
        out.write(TF_STATIC, tf_static(cams, ns), ns)
    if site is None:
        return
    out.write(MAP, occupancy_grid(site.map, ns), ns)
    out.write(ROUTE, route(site, ns), ns)
    if placement is not None:
        out.write(MARKERS, marker_array(placement, site.marker_model, ns), ns)
