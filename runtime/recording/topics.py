"""The recording's topics and their ROS 2 types (rosbag2 layout).

Filter topics live under a prefix: ``""`` for the run's own filter (``/estimate``,
``/particles``, ...), ``/filters/<name>`` when replay writes several filters side by side.
"""

from __future__ import annotations

import re

CAMERA_IMAGE = "/camera_{i}/image_raw/compressed"
CAMERA_INFO = "/camera_{i}/camera_info"
CAMERA_ANNOTATIONS = "/camera_{i}/tag_annotations"  # foxglove_msgs ImageAnnotations of the tags
IMU = "/imu"
GYRO_RAW = "/gyro/raw"
ODOM = "/odom"
ODOM_DELTA = "/odom/delta"
CREATE_STATE = "/create/state"
DRIVE = "/create/drive"
TAG_DETECTIONS = "/tag_detections"
TF = "/tf"
TF_STATIC = "/tf_static"
MAP = "/map"
MARKERS = "/markers"
ROUTE = "/route"
NAV_EVENTS = "/nav_events"
ROSOUT = "/rosout"
GROUND_TRUTH = "/ground_truth"
GROUND_TRUTH_PATH = "/ground_truth/trajectory"
# under a filter prefix
ESTIMATE = "{prefix}/estimate"
PARTICLES = "{prefix}/particles"
FILTER_STATE = "{prefix}/filter_state"
TRAJECTORY = "{prefix}/trajectory"
# the particles as a point cloud, which Rerun's MCAP importer draws (every trajectory, the
# ground truth's too, also goes out as "<its topic>/points")
PARTICLES_POINTS = "{prefix}/particles/points"

FIXED: dict[str, str] = {
    IMU: "sensor_msgs/msg/Imu",
    GYRO_RAW: "rctag_msgs/msg/GyroRaw",
    ODOM: "nav_msgs/msg/Odometry",
    ODOM_DELTA: "rctag_msgs/msg/OdometryDelta",
    CREATE_STATE: "rctag_msgs/msg/CreateState",
    DRIVE: "rctag_msgs/msg/DriveCommand",
    TAG_DETECTIONS: "rctag_msgs/msg/TagDetectionArray",
    TF: "tf2_msgs/msg/TFMessage",
    TF_STATIC: "tf2_msgs/msg/TFMessage",
    MAP: "nav_msgs/msg/OccupancyGrid",
    MARKERS: "visualization_msgs/msg/MarkerArray",
    ROUTE: "nav_msgs/msg/Path",
    NAV_EVENTS: "rctag_msgs/msg/NavEvent",
    ROSOUT: "rcl_interfaces/msg/Log",
    GROUND_TRUTH: "geometry_msgs/msg/PoseStamped",
    GROUND_TRUTH_PATH: "nav_msgs/msg/Path",
}
FILTER_SUFFIX: dict[str, str] = {
    "estimate": "geometry_msgs/msg/PoseWithCovarianceStamped",
    "particles": "geometry_msgs/msg/PoseArray",
    "filter_state": "rctag_msgs/msg/FilterState",
    "trajectory": "nav_msgs/msg/Path",
}
_CAMERA_RE = re.compile(r"^/camera_(\d{1,3})/(image_raw/compressed|camera_info)$")
_ANNOTATIONS_RE = re.compile(r"^/camera_(\d{1,3})/tag_annotations$")
_FILTER_RE = re.compile(
    r"^((?:/filters/[A-Za-z0-9_\-.]{1,64})?)/(estimate|particles|filter_state|trajectory)$"
)


def camera_of(topic: str) -> int | None:
    m = _CAMERA_RE.match(topic)
    return int(m.group(1)) if m else None


def filter_prefix_of(topic: str) -> tuple[str, str] | None:
    """``/filters/kld/estimate`` → ``("/filters/kld", "estimate")``; ``/estimate`` → ``("", …)``."""
    m = _FILTER_RE.match(topic)
    return (m.group(1), m.group(2)) if m else None


def expected_schema(topic: str) -> str | None:
    """The ROS 2 type this project writes on ``topic``, or None for a topic that is not ours."""
    if topic in FIXED:
        return FIXED[topic]
    m = _CAMERA_RE.match(topic)
    if m:
        if m.group(2) == "camera_info":
            return "sensor_msgs/msg/CameraInfo"
        return "sensor_msgs/msg/CompressedImage"
    if _ANNOTATIONS_RE.match(topic):
        return "foxglove_msgs/msg/ImageAnnotations"
    f = filter_prefix_of(topic)
    if f:
        return FILTER_SUFFIX[f[1]]
    return None


def filter_topic(template: str, prefix: str) -> str:
    return template.format(prefix=prefix)


# Topics a late subscriber must still get (ROS 2 "latched": transient_local durability).
LATCHED = {TF_STATIC, MAP, MARKERS, ROUTE}
_INF = "    sec: 2147483647\n    nsec: 4294967295\n"


def offered_qos_profiles(topic: str) -> str:
    """The ``offered_qos_profiles`` channel metadata rosbag2 writes (YAML list of one profile):
    reliable, keep-last; transient_local for latched topics so ``ros2 bag play`` re-latches
    ``/tf_static`` and ``/map``, volatile otherwise."""
    durability = 1 if topic in LATCHED else 2  # rmw: 1 transient_local, 2 volatile
    return (
        "- history: 1\n"
        "  depth: 1\n"
        "  reliability: 1\n"
        f"  durability: {durability}\n"
        f"  deadline:\n{_INF}"
        f"  lifespan:\n{_INF}"
        "  liveliness: 1\n"
        f"  liveliness_lease_duration:\n{_INF}"
        "  avoid_ros_namespace_conventions: false\n"
    )
