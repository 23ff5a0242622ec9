"""GroundTruth (simulator only): ``/ground_truth`` (geometry_msgs/PoseStamped) and its growing
``/ground_truth/trajectory`` (nav_msgs/Path, also as points); Rerun: the true pose's arrow and
trajectory (and, through the memo, each filter's error plot)."""

from __future__ import annotations

from runtime.messages import GroundTruth
from runtime.recording.geometry import quat_to_yaw
from runtime.recording.kinds.base import MessageKind, Topic
from runtime.recording.kinds.ros import MAP_FRAME, header, pose2d

GROUND_TRUTH = Topic("/ground_truth", "geometry_msgs/msg/PoseStamped")
GROUND_TRUTH_PATH = Topic("/ground_truth/trajectory", "nav_msgs/msg/Path")
GROUND_TRUTH_POINTS = Topic("/ground_truth/trajectory/points", "sensor_msgs/msg/PointCloud2")
TRUTH = "truth"  # logger memo key: the last true pose


def ground_truth(m: GroundTruth, ns: int) -> dict:
    return {"header": header(ns, MAP_FRAME), "pose": pose2d(m.x, m.y, m.theta)}


def to_ros(out, m: GroundTruth, ns: int) -> None:
    out.write(GROUND_TRUTH, ground_truth(m, ns), ns)
    out.append_traj(GROUND_TRUTH_PATH, GROUND_TRUTH_POINTS, "", ns, m.x, m.y, m.theta)


def from_ros(ctx, topic, params, record, r) -> GroundTruth:
    p = r.pose
    return GroundTruth(
        ctx.t_of(record.log_time), p.position.x, p.position.y, quat_to_yaw(p.orientation)
    )


def rerun(lg, m: GroundTruth, t: float) -> None:
    from runtime.recording.rerun_draw import FLOOR_Z, MAP, TRUTH_COLOR, heading

    lg.memo[TRUTH] = m
    lg.append_traj(f"{MAP}/truth/trajectory", m.x, m.y)
    if lg.due("truth", t):
        # one arrow (position + heading + label), sent in columns: a log() per pose was the
        # logger's largest cost
        origin = (float(m.x), float(m.y), FLOOR_Z)
        lg.arrow(f"{MAP}/truth", t, heading(m.theta)[0], origin, TRUTH_COLOR, "truth")


KIND = MessageKind(
    GroundTruth,
    (GROUND_TRUTH, GROUND_TRUTH_PATH, GROUND_TRUTH_POINTS),
    to_ros,
    (GROUND_TRUTH,),
    from_ros,
    rerun,
)
