"""Odometry: ``/odom`` (nav_msgs/Odometry, for tools), ``/odom/delta`` (rctag_msgs/
OdometryDelta: the exact increment the filter consumed, what replay reads back) and
odom→base_link on ``/tf``; Rerun plots the speed and the heading."""

from __future__ import annotations

import math

from runtime.messages import Odometry
from runtime.recording.geometry import yaw_to_quat
from runtime.recording.kinds.base import MessageKind, Topic
from runtime.recording.kinds.ros import BASE_FRAME, ODOM_FRAME, header, pose2d, transform

ODOM = Topic("/odom", "nav_msgs/msg/Odometry")
ODOM_DELTA = Topic("/odom/delta", "rctag_msgs/msg/OdometryDelta")
# one transform per frame pair and stamp (the recorder's write_tf), as tf2 requires
TF = Topic("/tf", "tf2_msgs/msg/TFMessage")
LAST = "odometry"  # memo key: the last odometry (the estimate's map→odom needs it too)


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


def to_ros(out, m: Odometry, ns: int) -> None:
    last = out.memo.get(LAST)
    dt = m.t - last.t if last is not None else 0.0
    out.write(ODOM, odometry(m, ns, dt), ns)
    out.write(ODOM_DELTA, odometry_delta(m, ns), ns)
    out.write_tf(transform(ns, ODOM_FRAME, BASE_FRAME, m.x, m.y, 0.0, yaw_to_quat(m.theta)), ns)
    out.memo[LAST] = m


def from_ros(ctx, topic, params, record, r) -> Odometry:
    return Odometry(float(r.t), r.x, r.y, r.theta, r.d_lin, r.d_ang, str(r.angle_source))


def rerun(lg, m: Odometry, t: float) -> None:
    from runtime.recording.rerun_draw import PLOTS

    prev = lg.memo.get(LAST)  # the last one drawn
    if prev is None:
        lg.memo[LAST] = m
    elif lg.due("odom", t):
        if t > prev.t:  # mean speed since the last drawn sample
            speed = math.hypot(m.x - prev.x, m.y - prev.y) / (t - prev.t)
            lg.scalar(f"{PLOTS}/odom/speed", t, speed)
        lg.scalar(f"{PLOTS}/odom/theta", t, float(m.theta))
        lg.memo[LAST] = m


KIND = MessageKind(Odometry, (ODOM, ODOM_DELTA, TF), to_ros, (ODOM_DELTA,), from_ros, rerun)
