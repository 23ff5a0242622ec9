"""Typed, timestamped messages carried by the in-process bus.

Every message has ``t``: seconds on the run's clock (simulated time in the simulator, wall time on
hardware, both starting near 0 at the start of the run).  The MCAP recorder maps each type to a
ROS 2 message on a rosbag2-style topic; the Rerun logger draws them; the replay tool reads them
back from a recording.  Each type's mapping is one declaration in
:mod:`runtime.recording.message_table`.

Angles are radians, distances metres, unless a field name says otherwise.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np


class CreateSensors(NamedTuple):
    """One decoded Create sensor frame (stream packet or query reply).

    A named tuple, where the other messages are frozen dataclasses: both are immutable, but
    the driver builds one per frame (12 000 in a fast-engine run) and a frozen dataclass's
    ``__init__`` (one ``object.__setattr__`` per field) cost 3-6 µs against about 1 µs."""

    t: float
    bump_left: bool
    bump_right: bool
    wheel_drop: bool
    distance_mm: int  # as reported (since last report, truncated, saturated)
    angle_deg: int  # as reported
    oi_mode: int
    battery_charge_mah: int = 0
    battery_capacity_mah: int = 0
    voltage_mv: int = 0
    current_ma: int = 0
    temperature_c: int = 0
    corrupt_frames: int = 0  # running count of frames that failed the checksum


@dataclass(frozen=True)
class GyroSample:
    t: float
    seq: int
    rate_z: float  # rad/s, bias-corrected
    raw_z: int
    temperature_c: float


@dataclass(frozen=True)
class Odometry:
    """Dead-reckoned odometry pose in the odom frame plus the increment since the last one."""

    t: float
    x: float
    y: float
    theta: float
    d_lin: float
    d_ang: float
    angle_source: str  # "gyro" | "create"


@dataclass(frozen=True)
class CameraFrame:
    t: float
    camera: int
    seq: int
    jpeg: bytes
    width: int
    height: int
    snapshot: int = -1  # observation snapshot index this frame belongs to (-1: none)


@dataclass(frozen=True)
class TagDetection:
    tag_id: int
    family: str
    corners: np.ndarray  # (4, 2) float32 pixels
    corrected_bytes: int
    quality: float


@dataclass(frozen=True)
class TagDetections:
    t: float
    camera: int
    frame_seq: int
    detections: tuple[TagDetection, ...]
    snapshot: int = -1
    latency_s: float = 0.0  # frame capture to detection result, on the wall clock


@dataclass(frozen=True)
class FilterEstimate:
    t: float
    filter: str
    mean: np.ndarray  # (3,) x, y, theta in the map frame
    cov: np.ndarray  # (3, 3)
    ess: float
    spread: float
    particles: np.ndarray | None = None  # (N, 3)
    weights: np.ndarray | None = None  # (N,)
    timing_ms: dict = field(default_factory=dict)


@dataclass(frozen=True)
class GroundTruth:
    """Simulator only: the true pose of the robot in the map frame."""

    t: float
    x: float
    y: float
    theta: float


@dataclass(frozen=True)
class DriveCommand:
    t: float
    velocity_mm_s: int
    radius_mm: int


@dataclass(frozen=True)
class NavEvent:
    """Navigation events: 'start', 'leg', 'observe', 'bump', 'waypoint', 'failure', 'done'."""

    t: float
    kind: str
    waypoint: int = -1
    detail: dict = field(default_factory=dict)


@dataclass(frozen=True)
class LogLine:
    t: float
    level: str  # "debug" | "info" | "warn" | "error"
    name: str
    text: str


MESSAGE_TYPES = (
    CreateSensors,
    GyroSample,
    Odometry,
    CameraFrame,
    TagDetections,
    FilterEstimate,
    GroundTruth,
    DriveCommand,
    NavEvent,
    LogLine,
)
