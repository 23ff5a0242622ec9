"""GyroSample: ``/imu`` (sensor_msgs/Imu, for tools) and ``/gyro/raw`` (rctag_msgs/GyroRaw,
exact, what replay reads back); Rerun plots the rate."""

from __future__ import annotations

from runtime.messages import GyroSample
from runtime.recording.kinds.base import MessageKind, Topic
from runtime.recording.kinds.ros import BASE_FRAME, header

IMU = Topic("/imu", "sensor_msgs/msg/Imu")
GYRO_RAW = Topic("/gyro/raw", "rctag_msgs/msg/GyroRaw")
_UNKNOWN = [-1.0] + [0.0] * 8  # REP 145: covariance[0] = -1 means "not provided"


def imu(m: GyroSample, ns: int) -> dict:
    return {
        "header": header(ns, BASE_FRAME),
        "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0},
        "orientation_covariance": _UNKNOWN,
        "angular_velocity": {"x": 0.0, "y": 0.0, "z": float(m.rate_z)},
        "angular_velocity_covariance": [0.0] * 9,
        "linear_acceleration": {"x": 0.0, "y": 0.0, "z": 0.0},
        "linear_acceleration_covariance": _UNKNOWN,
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


def to_ros(out, m: GyroSample, ns: int) -> None:
    out.write(IMU, imu(m, ns), ns, m.seq)
    out.write(GYRO_RAW, gyro_raw(m, ns), ns, m.seq)


def from_ros(ctx, topic, params, record, r) -> GyroSample:
    return GyroSample(float(r.t), int(r.seq), float(r.rate_z), int(r.raw_z), float(r.temperature_c))


def rerun(lg, m: GyroSample, t: float) -> None:
    from runtime.recording.rerun_draw import PLOTS

    if lg.due("gyro", t):
        lg.scalar(f"{PLOTS}/gyro/rate_z", t, float(m.rate_z))


KIND = MessageKind(GyroSample, (IMU, GYRO_RAW), to_ros, (GYRO_RAW,), from_ros, rerun)
