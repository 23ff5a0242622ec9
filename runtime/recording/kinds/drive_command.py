"""DriveCommand: ``/create/drive`` (rctag_msgs/DriveCommand: the Create's Drive velocity and
turn radius); not drawn in Rerun."""

from __future__ import annotations

from runtime.messages import DriveCommand
from runtime.recording.kinds.base import MessageKind, Topic
from runtime.recording.kinds.ros import BASE_FRAME, header

DRIVE = Topic("/create/drive", "rctag_msgs/msg/DriveCommand")


def drive_command(m: DriveCommand, ns: int) -> dict:
    return {
        "header": header(ns, BASE_FRAME),
        "t": float(m.t),
        "velocity_mm_s": int(m.velocity_mm_s),
        "radius_mm": int(m.radius_mm),
    }


def to_ros(out, m: DriveCommand, ns: int) -> None:
    out.write(DRIVE, drive_command(m, ns), ns)


def from_ros(ctx, topic, params, record, r) -> DriveCommand:
    return DriveCommand(float(r.t), int(r.velocity_mm_s), int(r.radius_mm))


KIND = MessageKind(DriveCommand, (DRIVE,), to_ros, (DRIVE,), from_ros, None)
