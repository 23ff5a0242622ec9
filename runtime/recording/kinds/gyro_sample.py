"""GyroSample: ``/imu`` (sensor_msgs/Imu, for tools) and ``/gyro/raw`` (rctag_msgs/GyroRaw,
exact, what replay reads back); Rerun plots the rate."""

from __future__ import annotations

from runtime.messages import GyroSample
from runtime.recording.kinds.base import MessageKind, Topic
from runtime.recording.kinds.ros import BASE_FRAME, stamp

IMU = Topic("/imu", "sensor_msgs/msg/Imu")
GYRO_RAW = Topic("/gyro/raw", "rctag_msgs/msg/GyroRaw")
_UNKNOWN = [-1.0] + [0.0] * 8  # REP 145: covariance[0] = -1 means "not provided"


def _imu(sec: int, nanosec: int, rate_z: float) -> dict:
    return {
        "header": {"stamp": {"sec": sec, "nanosec": nanosec}, "frame_id": BASE_FRAME},
        "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0},
        "orientation_covariance": _UNKNOWN,
        "angular_velocity": {"x": 0.0, "y": 0.0, "z": rate_z},
        "angular_velocity_covariance": [0.0] * 9,
        "linear_acceleration": {"x": 0.0, "y": 0.0, "z": 0.0},
        "linear_acceleration_covariance": _UNKNOWN,
    }


def _gyro_raw(
    sec: int, nanosec: int, t: float, seq: int, rate_z: float, raw_z: int, temperature_c: float
) -> dict:
    return {
        "header": {"stamp": {"sec": sec, "nanosec": nanosec}, "frame_id": BASE_FRAME},
        "t": t,
        "seq": seq,
        "rate_z": rate_z,
        "raw_z": raw_z,
        "temperature_c": temperature_c,
    }


_IMU_FORMATS = ("<i", "<I", "<d")
_GYRO_RAW_FORMATS = ("<i", "<I", "<d", "<I", "<d", "<i", "<d")


def _stamp(ns: int) -> tuple[int, int]:
    s = stamp(ns)
    return s["sec"], s["nanosec"]


def imu(m: GyroSample, ns: int) -> dict:
    return _imu(*_stamp(ns), float(m.rate_z))


def gyro_raw(m: GyroSample, ns: int) -> dict:
    return _gyro_raw(*_gyro_raw_values(m, ns))


def _gyro_raw_values(m: GyroSample, ns: int) -> tuple:
    sec, nanosec = _stamp(ns)
    seq = int(m.seq) & 0xFFFFFFFF
    return sec, nanosec, float(m.t), seq, float(m.rate_z), int(m.raw_z), float(m.temperature_c)


def to_ros(out, m: GyroSample, ns: int) -> None:
    # 200 messages a second: their bytes are patched into a template (same bytes as encoding
    # the dicts above; runtime.recording.cdr_template)
    sec, nanosec = _stamp(ns)
    out.write_fixed(IMU, _imu, _IMU_FORMATS, (sec, nanosec, float(m.rate_z)), ns, m.seq)
    out.write_fixed(GYRO_RAW, _gyro_raw, _GYRO_RAW_FORMATS, _gyro_raw_values(m, ns), ns, m.seq)


def from_ros(ctx, topic, params, record, r) -> GyroSample:
    return GyroSample(float(r.t), int(r.seq), float(r.rate_z), int(r.raw_z), float(r.temperature_c))


def rerun(lg, m: GyroSample, t: float) -> None:
    from runtime.recording.rerun_draw import PLOTS

    if lg.due("gyro", t):
        lg.scalar(f"{PLOTS}/gyro/rate_z", t, float(m.rate_z))


KIND = MessageKind(GyroSample, (IMU, GYRO_RAW), to_ros, (GYRO_RAW,), from_ros, rerun)
