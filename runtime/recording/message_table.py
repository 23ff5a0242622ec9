"""The message table: for every bus message type (:mod:`runtime.messages`), one declaration
(:class:`~runtime.recording.kinds.base.MessageKind`, in :mod:`runtime.recording.kinds`) of the
topics the recorder writes for it with their ROS 2 types, ``to_ros``, ``from_ros`` and how
the Rerun logger draws it.  The MCAP recorder, the reader, the Rerun logger and the live
Foxglove server are driven by this table and hold no per-type code.

Adding a message type: a module in ``kinds/`` ending in ``KIND = MessageKind(...)``, its
``.msg`` text in :mod:`runtime.recording.ros2_msgs` if it is our own, and one line in
``KINDS`` below.

Topics under a filter prefix (``{prefix}``): ``""`` for the run's own filter (``/estimate``,
...), ``/filters/<name>`` when replay writes several filters side by side.
"""

from __future__ import annotations

from runtime.recording.kinds import (
    camera_frame,
    create_sensors,
    drive_command,
    filter_estimate,
    ground_truth,
    gyro_sample,
    log_line,
    nav_event,
    odometry,
    scene,
    tag_detections,
)
from runtime.recording.kinds.base import MessageKind, Topic

KINDS: tuple[MessageKind, ...] = (
    camera_frame.KIND,
    gyro_sample.KIND,
    odometry.KIND,
    create_sensors.KIND,
    drive_command.KIND,
    tag_detections.KIND,
    filter_estimate.KIND,
    ground_truth.KIND,
    nav_event.KIND,
    log_line.KIND,
)
TABLE: dict[type, MessageKind] = {k.cls: k for k in KINDS}
SCENE: tuple[Topic, ...] = scene.TOPICS

# every topic a recording holds, once (the odometry's /tf is also the estimate's)
TOPICS: tuple[Topic, ...] = tuple(dict.fromkeys(t for k in KINDS for t in k.topics)) + SCENE
_FIXED = {t.template: t for t in TOPICS if t.pattern is None}
_TEMPLATED = tuple(t for t in TOPICS if t.pattern is not None)
# the topics read back, each with the kind that reads it
_READS = {t: k for k in KINDS for t in k.reads}
LATCHED = frozenset(t.template for t in TOPICS if t.latched)


def kind_of(cls: type) -> MessageKind | None:
    """The declaration for a message type (a subclass finds its base's)."""
    kind = TABLE.get(cls)
    if kind is None:
        kind = next((TABLE[c] for c in cls.__mro__[1:] if c in TABLE), None)
        if kind is not None:
            TABLE[cls] = kind
    return kind


def topic_of(name: str) -> tuple[Topic, dict] | None:
    """The declared topic a file's topic is, with its placeholders' values, or None."""
    t = _FIXED.get(name)
    if t is not None:
        return t, {}
    for t in _TEMPLATED:
        params = t.match(name)
        if params is not None:
            return t, params
    return None


def expected_schema(name: str) -> str | None:
    """The ROS 2 type this project writes on topic ``name``, or None for a topic not ours."""
    found = topic_of(name)
    return found[0].ros_type if found is not None else None


def reader_of(name: str, include_images: bool = True) -> tuple[MessageKind, Topic, dict] | None:
    """How the reader turns messages of topic ``name`` back into bus messages, or None for a
    topic that is only there for other tools (``/imu``, ``/tf``, ``/map``, ...)."""
    found = topic_of(name)
    if found is None:
        return None
    kind = _READS.get(found[0])
    if kind is None or (kind.images and not include_images):
        return None
    return kind, found[0], found[1]


def run_topics(cameras, prefix: str = "") -> list[tuple[Topic, str]]:
    """Every topic a run with these cameras writes (its filter under ``prefix``), with its
    concrete name: what the live server declares before anyone subscribes."""
    out = []
    for t in TOPICS:
        if "{i}" in t.template:
            out += [(t, t.name(i=i)) for i in sorted(cameras)]
        else:
            out.append((t, t.name(prefix=prefix)))
    return out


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


__all__ = [
    "KINDS",
    "LATCHED",
    "SCENE",
    "TABLE",
    "TOPICS",
    "expected_schema",
    "kind_of",
    "offered_qos_profiles",
    "reader_of",
    "run_topics",
    "topic_of",
]
