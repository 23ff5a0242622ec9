"""ROS 2 message definitions (``.msg`` texts) for every type the recorder writes.

MCAP's ``ros2`` profile stores, per schema, the *concatenated* definition that rosbag2 writes:
the top-level ``.msg`` text, then each dependency (transitively, each type once, depth-first in
field order) after a line of 80 ``=`` and a ``MSG: pkg/Type`` line.  :func:`schema_text` builds
exactly that from the texts below, so any ROS 2 tool (``ros2 bag``, Foxglove, ``rerun rec.mcap``)
can decode the file without having our packages installed.

The standard texts are the ROS 2 Humble definitions with comments stripped (comments carry no
meaning for decoding).  ``rctag_msgs`` holds our own types, used only where no standard message
fits; each says why.  Several of them carry a ``float64 t``: the run clock in seconds, exact,
because the ``header.stamp`` (nanoseconds since the recording's time origin) cannot round-trip
every float64 and replay must reproduce a live run bit for bit.
"""

from __future__ import annotations

import re

SEPARATOR = "=" * 80

DEFINITIONS: dict[str, str] = {
    # --- builtin_interfaces / std_msgs ----------------------------------------------------
    "builtin_interfaces/Time": "int32 sec\nuint32 nanosec\n",
    "builtin_interfaces/Duration": "int32 sec\nuint32 nanosec\n",
    "std_msgs/Header": "builtin_interfaces/Time stamp\nstring frame_id\n",
    "std_msgs/ColorRGBA": "float32 r\nfloat32 g\nfloat32 b\nfloat32 a\n",
    # --- geometry_msgs --------------------------------------------------------------------
    "geometry_msgs/Point": "float64 x\nfloat64 y\nfloat64 z\n",
    "geometry_msgs/Vector3": "float64 x\nfloat64 y\nfloat64 z\n",
    "geometry_msgs/Quaternion": "float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n",
    "geometry_msgs/Pose": "Point position\nQuaternion orientation\n",
    "geometry_msgs/PoseStamped": "std_msgs/Header header\nPose pose\n",
    "geometry_msgs/PoseArray": "std_msgs/Header header\nPose[] poses\n",
    "geometry_msgs/PoseWithCovariance": "Pose pose\nfloat64[36] covariance\n",
    "geometry_msgs/PoseWithCovarianceStamped": "std_msgs/Header header\nPoseWithCovariance pose\n",
    "geometry_msgs/Twist": "Vector3 linear\nVector3 angular\n",
    "geometry_msgs/TwistWithCovariance": "Twist twist\nfloat64[36] covariance\n",
    "geometry_msgs/Transform": "Vector3 translation\nQuaternion rotation\n",
    "geometry_msgs/TransformStamped": (
        "std_msgs/Header header\nstring child_frame_id\nTransform transform\n"
    ),
    # --- sensor_msgs ----------------------------------------------------------------------
    "sensor_msgs/CompressedImage": "std_msgs/Header header\nstring format\nuint8[] data\n",
    "sensor_msgs/RegionOfInterest": (
        "uint32 x_offset\nuint32 y_offset\nuint32 height\nuint32 width\nbool do_rectify\n"
    ),
    "sensor_msgs/CameraInfo": (
        "std_msgs/Header header\n"
        "uint32 height\nuint32 width\n"
        "string distortion_model\n"
        "float64[] d\nfloat64[9] k\nfloat64[9] r\nfloat64[12] p\n"
        "uint32 binning_x\nuint32 binning_y\n"
        "RegionOfInterest roi\n"
    ),
    "sensor_msgs/Imu": (
        "std_msgs/Header header\n"
        "geometry_msgs/Quaternion orientation\nfloat64[9] orientation_covariance\n"
        "geometry_msgs/Vector3 angular_velocity\nfloat64[9] angular_velocity_covariance\n"
        "geometry_msgs/Vector3 linear_acceleration\nfloat64[9] linear_acceleration_covariance\n"
    ),
    "sensor_msgs/PointField": (
        "uint8 INT8=1\nuint8 UINT8=2\nuint8 INT16=3\nuint8 UINT16=4\nuint8 INT32=5\n"
        "uint8 UINT32=6\nuint8 FLOAT32=7\nuint8 FLOAT64=8\n"
        "string name\nuint32 offset\nuint8 datatype\nuint32 count\n"
    ),
    "sensor_msgs/PointCloud2": (
        "std_msgs/Header header\nuint32 height\nuint32 width\nPointField[] fields\n"
        "bool is_bigendian\nuint32 point_step\nuint32 row_step\nuint8[] data\nbool is_dense\n"
    ),
    # --- nav_msgs -------------------------------------------------------------------------
    "nav_msgs/Odometry": (
        "std_msgs/Header header\nstring child_frame_id\n"
        "geometry_msgs/PoseWithCovariance pose\ngeometry_msgs/TwistWithCovariance twist\n"
    ),
    "nav_msgs/MapMetaData": (
        "builtin_interfaces/Time map_load_time\nfloat32 resolution\nuint32 width\n"
        "uint32 height\ngeometry_msgs/Pose origin\n"
    ),
    "nav_msgs/OccupancyGrid": "std_msgs/Header header\nMapMetaData info\nint8[] data\n",
    "nav_msgs/Path": "std_msgs/Header header\ngeometry_msgs/PoseStamped[] poses\n",
    # --- tf2_msgs / visualization_msgs / rcl_interfaces -----------------------------------
    "tf2_msgs/TFMessage": "geometry_msgs/TransformStamped[] transforms\n",
    "visualization_msgs/UVCoordinate": "float32 u\nfloat32 v\n",
    "visualization_msgs/MeshFile": "string filename\nuint8[] data\n",
    "visualization_msgs/Marker": (
        "int32 ARROW=0\nint32 CUBE=1\nint32 SPHERE=2\nint32 CYLINDER=3\nint32 LINE_STRIP=4\n"
        "int32 LINE_LIST=5\nint32 CUBE_LIST=6\nint32 SPHERE_LIST=7\nint32 POINTS=8\n"
        "int32 TEXT_VIEW_FACING=9\nint32 MESH_RESOURCE=10\nint32 TRIANGLE_LIST=11\n"
        "int32 ADD=0\nint32 MODIFY=0\nint32 DELETE=2\nint32 DELETEALL=3\n"
        "std_msgs/Header header\nstring ns\nint32 id\nint32 type\nint32 action\n"
        "geometry_msgs/Pose pose\ngeometry_msgs/Vector3 scale\nstd_msgs/ColorRGBA color\n"
        "builtin_interfaces/Duration lifetime\nbool frame_locked\n"
        "geometry_msgs/Point[] points\nstd_msgs/ColorRGBA[] colors\n"
        "string texture_resource\nsensor_msgs/CompressedImage texture\n"
        "UVCoordinate[] uv_coordinates\n"
        "string text\nstring mesh_resource\nMeshFile mesh_file\nbool mesh_use_embedded_materials\n"
    ),
    "visualization_msgs/MarkerArray": "Marker[] markers\n",
    "rcl_interfaces/Log": (
        "byte DEBUG=10\nbyte INFO=20\nbyte WARN=30\nbyte ERROR=40\nbyte FATAL=50\n"
        "builtin_interfaces/Time stamp\nuint8 level\nstring name\nstring msg\nstring file\n"
        "string function\nuint32 line\n"
    ),
    # --- foxglove_msgs: image annotations Foxglove's Image panel draws (the ROS 2 package's
    # long-standing definitions; the schema text in the file makes any reader self-sufficient)
    "foxglove_msgs/Point2": "float64 x\nfloat64 y\n",
    "foxglove_msgs/Color": "float64 r\nfloat64 g\nfloat64 b\nfloat64 a\n",
    "foxglove_msgs/CircleAnnotation": (
        "builtin_interfaces/Time timestamp\nfoxglove_msgs/Point2 position\nfloat64 diameter\n"
        "float64 thickness\nfoxglove_msgs/Color fill_color\nfoxglove_msgs/Color outline_color\n"
    ),
    "foxglove_msgs/PointsAnnotation": (
        "uint8 UNKNOWN=0\nuint8 POINTS=1\nuint8 LINE_LOOP=2\nuint8 LINE_STRIP=3\n"
        "uint8 LINE_LIST=4\n"
        "builtin_interfaces/Time timestamp\nuint8 type\nfoxglove_msgs/Point2[] points\n"
        "foxglove_msgs/Color outline_color\nfoxglove_msgs/Color[] outline_colors\n"
        "foxglove_msgs/Color fill_color\nfloat64 thickness\n"
    ),
    "foxglove_msgs/TextAnnotation": (
        "builtin_interfaces/Time timestamp\nfoxglove_msgs/Point2 position\nstring text\n"
        "float64 font_size\nfoxglove_msgs/Color text_color\nfoxglove_msgs/Color background_color\n"
    ),
    "foxglove_msgs/ImageAnnotations": (
        "foxglove_msgs/CircleAnnotation[] circles\nfoxglove_msgs/PointsAnnotation[] points\n"
        "foxglove_msgs/TextAnnotation[] texts\n"
    ),
    # --- rctag_msgs: our own, only where no standard type fits ----------------------------
    # The iRobot Create's Open Interface state: bumps, wheel drop, OI mode, battery.  ROS 2 has
    # no standard bumper or battery-plus-mode message (create_msgs / kobuki_msgs are
    # robot-specific packages), and replay needs the raw distance/angle as the Create sent them.
    "rctag_msgs/CreateState": (
        "std_msgs/Header header\nfloat64 t\n"
        "bool bump_left\nbool bump_right\nbool wheel_drop\n"
        "int32 distance_mm\nint32 angle_deg\nuint8 oi_mode\n"
        "int32 battery_charge_mah\nint32 battery_capacity_mah\nint32 voltage_mv\n"
        "int32 current_ma\nint32 temperature_c\nuint32 corrupt_frames\n"
    ),
    # The gyro sample as the Arduino sent it; sensor_msgs/Imu (also written, on /imu) has no
    # place for the raw count, the sample counter or the die temperature.
    "rctag_msgs/GyroRaw": (
        "std_msgs/Header header\nfloat64 t\nuint32 seq\nfloat64 rate_z\nint32 raw_z\n"
        "float64 temperature_c\n"
    ),
    # The odometry increment the filter consumes; nav_msgs/Odometry (also written, on /odom)
    # carries pose and velocity but not the exact increment nor which sensor gave the angle.
    "rctag_msgs/OdometryDelta": (
        "std_msgs/Header header\nfloat64 t\nfloat64 x\nfloat64 y\nfloat64 theta\n"
        "float64 d_lin\nfloat64 d_ang\nstring angle_source\n"
    ),
    # Tag detections of one camera frame (no standard detection type holds RCTag decode data).
    "rctag_msgs/TagDetection": (
        "uint32 tag_id\nstring family\nfloat32[8] corners\nint32 corrected_bytes\nfloat64 quality\n"
    ),
    "rctag_msgs/TagDetectionArray": (
        "std_msgs/Header header\nfloat64 t\nuint8 camera\nuint32 frame_seq\nint32 snapshot\n"
        "float64 latency_s\nTagDetection[] detections\n"
    ),
    # The filter's full state summary (geometry_msgs carries the pose; this adds ESS, spread,
    # timings, the exact mean and the particle weights for the poses on .../particles).
    "rctag_msgs/FilterState": (
        "std_msgs/Header header\nfloat64 t\nstring filter\nfloat64[3] mean\nfloat64[9] cov\n"
        "float64 ess\nfloat64 spread\nstring timing_ms_json\nuint32 n_particles\n"
        "float32[] weights\n"
    ),
    # The iRobot Create's Drive command (velocity, turn radius with its special values).
    "rctag_msgs/DriveCommand": (
        "std_msgs/Header header\nfloat64 t\nint32 velocity_mm_s\nint32 radius_mm\n"
    ),
    # Navigation events of the waypoint procedure (observe, bump, waypoint, failure, ...).
    "rctag_msgs/NavEvent": (
        "std_msgs/Header header\nfloat64 t\nstring kind\nint32 waypoint\nstring detail_json\n"
    ),
}

_FIELD_RE = re.compile(r"^\s*([A-Za-z0-9_/]+?)(\[[^\]]*\])?\s+([A-Za-z0-9_]+)(\s.*)?$")
PRIMITIVES = {
    "bool",
    "byte",
    "char",
    "float32",
    "float64",
    "int8",
    "uint8",
    "int16",
    "uint16",
    "int32",
    "uint32",
    "int64",
    "uint64",
    "string",
    "wstring",
}


def _dependencies(name: str) -> list[str]:
    """Direct field types of ``name`` (pkg/Type), in field order, without primitives."""
    pkg = name.split("/")[0]
    out = []
    for line in DEFINITIONS[name].splitlines():
        m = _FIELD_RE.match(line)
        if not m:  # constants ("int32 ARROW=0") and blank lines
            continue
        ftype = m.group(1)
        if ftype in PRIMITIVES:
            continue
        full = ftype if "/" in ftype else f"{pkg}/{ftype}"
        if full not in out:
            out.append(full)
    return out


def _closure(name: str) -> list[str]:
    seen: list[str] = []

    def visit(n: str) -> None:
        for dep in _dependencies(n):
            if dep not in seen:
                seen.append(dep)
                visit(dep)

    visit(name)
    return seen


def ros_type(name: str) -> str:
    """``pkg/Type`` → the ``pkg/msg/Type`` name rosbag2 uses for the schema."""
    pkg, typ = name.split("/")[0], name.split("/")[-1]
    return f"{pkg}/msg/{typ}"


def short_type(name: str) -> str:
    """``pkg/msg/Type`` or ``pkg/Type`` → ``pkg/Type``."""
    parts = name.split("/")
    return f"{parts[0]}/{parts[-1]}"


def schema_text(name: str) -> str:
    """The concatenated definition of ``name`` (``pkg/Type`` or ``pkg/msg/Type``)."""
    name = short_type(name)
    parts = [DEFINITIONS[name].rstrip("\n")]
    for dep in _closure(name):
        parts.append(f"{SEPARATOR}\nMSG: {dep}\n{DEFINITIONS[dep].rstrip(chr(10))}")
    return "\n".join(parts) + "\n"


__all__ = ["DEFINITIONS", "ros_type", "schema_text", "short_type"]
