"""CDR by patching: the gyro's template bytes equal the encoder's, byte for byte, and a message
whose changing field is not one fixed-size number at one place gets no template."""

import random

import pytest

from runtime.messages import GyroSample
from runtime.recording.cdr_template import CdrTemplate
from runtime.recording.kinds import gyro_sample as g
from runtime.recording.mcap_writer import message_encoder


@pytest.mark.parametrize("codec", ["fast", "mcap_ros2"])
def test_gyro_templates_give_the_encoders_bytes(codec):
    imu_enc = message_encoder("sensor_msgs/msg/Imu", codec)
    raw_enc = message_encoder("rctag_msgs/msg/GyroRaw", codec)
    imu = CdrTemplate(message_encoder("sensor_msgs/msg/Imu"), g._imu, g._IMU_FORMATS)
    raw = CdrTemplate(message_encoder("rctag_msgs/msg/GyroRaw"), g._gyro_raw, g._GYRO_RAW_FORMATS)
    rng = random.Random(7)
    for _ in range(500):
        m = GyroSample(
            rng.uniform(0, 1e4),
            rng.randrange(0, 2**40),  # the counter wraps to 32 bits, as gyro_raw() does
            rng.choice([rng.uniform(-5, 5), 0.0, -0.0, float("inf"), float("nan")]),
            rng.randrange(-32768, 32768),
            rng.uniform(-40, 80),
        )
        ns = rng.randrange(0, 2**31 * 10**9)
        sec, nanosec = g._stamp(ns)
        assert imu.encode(sec, nanosec, float(m.rate_z)) == imu_enc(g.imu(m, ns))
        assert raw.encode(*g._gyro_raw_values(m, ns)) == raw_enc(g.gyro_raw(m, ns))


def test_a_field_that_changes_the_length_or_is_transformed_gets_no_template():
    from runtime.recording.kinds.ros import pose2d

    enc = message_encoder("geometry_msgs/msg/PoseStamped")

    def pose(n):  # a frame id whose length follows the value
        return {"header": {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": "x" * (n % 7)},
                "pose": pose2d(0.0, 0.0, 0.0)}  # fmt: skip

    assert 0x9E3779B1 % 7 != 0
    with pytest.raises(ValueError, match="length"):
        CdrTemplate(enc, pose, ("<I",))
    imu = message_encoder("sensor_msgs/msg/Imu")
    with pytest.raises(ValueError):
        CdrTemplate(imu, lambda sec, ns, z: g._imu(sec, ns, 2.0 * z), g._IMU_FORMATS)
    with pytest.raises(ValueError, match="format"):
        CdrTemplate(imu, g._imu, ("<q", "<I", "<d"))


@pytest.mark.parametrize("codec", ["fast", "mcap_ros2"])
def test_create_state_template_gives_the_encoders_bytes(codec):
    from runtime.messages import CreateSensors
    from runtime.recording.kinds import create_sensors as c

    enc = message_encoder("rctag_msgs/msg/CreateState", codec)
    tpl = CdrTemplate(message_encoder("rctag_msgs/msg/CreateState"), c._create_state, c._FORMATS)
    rng = random.Random(3)
    for _ in range(500):
        flags = [rng.random() < 0.5 for _ in range(3)]
        ints = [rng.randrange(-32768, 32768) for _ in range(2)]
        m = CreateSensors(
            rng.uniform(0, 1e4), *flags, *ints, rng.randrange(0, 4),
            *(rng.randrange(0, 65536) for _ in range(3)), rng.randrange(-32768, 32768),
            rng.randrange(-128, 128), rng.randrange(0, 1000),
        )  # fmt: skip
        ns = rng.randrange(0, 2**31 * 10**9)
        assert tpl.encode(*c._values(m, ns)) == enc(c.create_state(m, ns))
