"""Create 1 Open Interface conformance of the emulator, byte for byte, over pyserial on a pty.

The client here is deliberately independent of runtime.protocols: it writes raw opcode bytes
and decodes replies with struct, as any third-party Create 1 client would.
"""

import math
import struct

import pytest

from runtime.sim.config import SimConfig
from runtime.sim.default_world import corridor_site
from runtime.sim.robot import SimRobot
from runtime.sim.sync_client import Lockstep


def quiet_config(**kw) -> SimConfig:
    """No systematic errors and no slip: the robot does exactly what it is told."""
    cfg = SimConfig().model_copy(deep=True)
    cfg.wheels.radius_scale_sigma = cfg.wheels.radius_diff_sigma = 0.0
    cfg.wheels.wheel_base_sigma = cfg.wheels.slip_sigma = 0.0
    cfg.start_heading_sigma_deg = 0.0
    cfg.wheels.accel_limit = 100.0
    for k, v in kw.items():
        setattr(cfg, k, v)
    return cfg


@pytest.fixture
def rig():
    robot = SimRobot(corridor_site(length_m=12.0, width_m=3.0), config=quiet_config(), seed=1)
    ls = Lockstep(robot)
    link = ls.open("create")
    yield robot, ls, link
    ls.close()
    robot.close()


def ask(ls, link, data: bytes, dt: float = 0.005) -> bytes:
    link.take()
    link.write(data)
    ls.step(dt)
    return link.take()


def s16(b: bytes, i: int = 0) -> int:
    return struct.unpack_from(">h", b, i)[0]


def test_modes_off_passive_safe_full(rig):
    robot, ls, link = rig
    # Off: everything but Start is ignored, even sensor requests.
    assert ask(ls, link, bytes([142, 35, 131, 142, 35])) == b""
    assert ask(ls, link, bytes([128, 142, 35])) == bytes([1])
    assert ask(ls, link, bytes([131, 142, 35])) == bytes([2])
    assert ask(ls, link, bytes([132, 142, 35])) == bytes([3])
    assert ask(ls, link, bytes([130, 142, 35])) == bytes([2])  # legacy Control = Safe
    assert ask(ls, link, bytes([128, 142, 35])) == bytes([1])


def test_passive_ignores_drive(rig):
    robot, ls, link = rig
    x0 = robot.truth_pose()[0]
    ask(ls, link, bytes([128, 137, 0, 200, 0x80, 0x00]))
    ls.step(0.5)
    assert robot.truth_pose()[0] == x0


@pytest.mark.parametrize("radius", [b"\x80\x00", b"\x7f\xff"])
def test_drive_straight_special_radii(rig, radius):
    robot, ls, link = rig
    x0, y0, th0 = robot.truth_pose()
    ask(ls, link, bytes([128, 131, 137, 0, 200]) + radius)
    ls.step(1.0)
    x, y, th = robot.truth_pose()
    assert x - x0 == pytest.approx(0.2, abs=0.002)
    assert abs(y - y0) < 1e-9 and abs(th - th0) < 1e-9
    d = ask(ls, link, bytes([142, 19]))
    assert s16(d) in (199, 200, 201)
    # packets 39/40: the requested velocity and radius are echoed as signed values
    d = ask(ls, link, bytes([149, 2, 39, 40]))
    assert s16(d, 0) == 200 and s16(d, 2) in (-32768, 32767)


def test_turn_in_place_and_drive_direct(rig):
    robot, ls, link = rig
    x0, y0, th0 = robot.truth_pose()
    ask(ls, link, bytes([128, 132, 137, 0, 100, 0x00, 0x01]))  # CCW in place
    ls.step(1.0)
    x, y, th = robot.truth_pose()
    assert math.hypot(x - x0, y - y0) < 1e-9
    assert th - th0 == pytest.approx(1.005 * 0.2 / 0.258, rel=1e-6)  # ask() + 1 s
    ask(ls, link, bytes([137, 0, 100, 0xFF, 0xFF]))  # CW in place
    ls.step(1.0)
    assert robot.truth_pose()[2] == pytest.approx(th0, abs=1e-6)
    ask(ls, link, bytes([145, 0x00, 0x64, 0xFF, 0x9C]))  # right +100, left -100: CCW
    ls.step(0.5)
    assert robot.truth_pose()[2] - th0 == pytest.approx(0.505 * 0.2 / 0.258, rel=1e-6)
    d = ask(ls, link, bytes([149, 2, 41, 42]))
    assert (s16(d, 0), s16(d, 2)) == (100, -100)


def test_drive_radius_arcs_left(rig):
    robot, ls, link = rig
    ask(ls, link, bytes([128, 131]) + bytes([137]) + struct.pack(">hh", 200, 500))
    ls.step(1.0)
    x, y, th = robot.truth_pose()
    # v / R, up to the integer wheel speeds the firmware computes (148 and 252 mm/s)
    assert th == pytest.approx(1.005 * (0.252 - 0.148) / 0.258, rel=1e-6)
    assert y > robot.site.start[1]


def test_sensor_group_sizes_and_values(rig):
    robot, ls, link = rig
    ask(ls, link, bytes([128]))
    sizes = {g: len(ask(ls, link, bytes([142, g]))) for g in range(7)}
    assert sizes == {0: 26, 1: 10, 2: 6, 3: 10, 4: 14, 5: 12, 6: 52}
    g6 = ask(ls, link, bytes([142, 6]))
    # group 6 layout: 7..18 one byte each except 19/20 (2), 21 (1), 22/23 (2), 24 (1), 25/26 (2)
    voltage, current = struct.unpack_from(">Hh", g6, 17)
    charge, capacity = struct.unpack_from(">HH", g6, 22)
    assert 12000 < voltage < 17000 and current < 0
    assert 0 < charge <= capacity == 2700
    assert g6[40] == 1  # packet 35 (OI mode) at offset 40: passive
    assert ask(ls, link, bytes([142, 35])) == bytes([1])
    # Query List: concatenated data in the order asked, no ids
    q = ask(ls, link, bytes([149, 3, 35, 7, 26]))
    assert q == bytes([1, 0]) + struct.pack(">H", 2700)


def test_battery_drains_faster_when_driving(rig):
    robot, ls, link = rig
    ask(ls, link, bytes([128, 131]))
    c0 = robot.create.charge_mah
    ls.step(2.0, chunk=0.1)
    idle = c0 - robot.create.charge_mah
    ask(ls, link, bytes([137, 1, 0xF4, 0x80, 0x00]))  # 500 mm/s
    c1 = robot.create.charge_mah
    ls.step(2.0, chunk=0.1)
    assert c1 - robot.create.charge_mah > 2 * idle > 0
    cur = s16(ask(ls, link, bytes([142, 23])))
    assert cur < -300


def test_distance_angle_truncate_and_saturate(rig):
    robot, ls, link = rig
    ask(ls, link, bytes([128]))
    robot.create.distance_acc = 12.9
    robot.create.angle_acc = -7.8
    d = ask(ls, link, bytes([149, 2, 19, 20]))
    assert (s16(d, 0), s16(d, 2)) == (12, -7)  # truncated toward zero
    # the distance remainder is kept, the angle remainder is lost (Create 1 behaviour)
    assert robot.create.distance_acc == pytest.approx(0.9)
    assert robot.create.angle_acc == 0.0
    robot.create.distance_acc = 40000.0
    robot.create.angle_acc = -50000.0
    d = ask(ls, link, bytes([142, 2]))  # group 2 = 17, 18, 19, 20
    assert len(d) == 6 and (s16(d, 2), s16(d, 4)) == (32767, -32768)
    d = ask(ls, link, bytes([149, 2, 19, 20]))
    assert (s16(d, 0), s16(d, 2)) == (0, 0)  # reset after a saturated read


def test_slow_turn_angle_reads_zero_when_polled_often(rig):
    robot, ls, link = rig
    ask(ls, link, bytes([128, 132]) + bytes([145]) + struct.pack(">hh", 8, -8))  # ~3.55 deg/s
    total = 0
    for _ in range(100):  # poll every 15 ms for 1.5 s
        total += s16(ask(ls, link, bytes([142, 20]), dt=0.015))
    assert total == 0  # the real Create 1 under-reports slow turns this way
    truth = math.degrees(robot.truth_pose()[2] - robot.site.start[2])
    assert truth > 5.0
    ls.step(2.0, chunk=0.1)
    assert s16(ask(ls, link, bytes([142, 20]))) == 7  # rarely polled: 2.005 s * 3.55 deg/s


def test_stream_framing_period_and_pause(rig):
    robot, ls, link = rig
    ask(ls, link, bytes([128, 131, 137, 0, 100, 0x80, 0x00]))
    link.take()
    link.write(bytes([148, 2, 7, 19]))
    ls.step(0.150)
    data = link.take()
    assert len(data) == 10 * 8  # a frame every 15 ms: [19][5][7][b][19][hi][lo][chk]
    frames = [data[i : i + 8] for i in range(0, len(data), 8)]
    dist = 0
    for f in frames:
        assert f[0] == 19 and f[1] == 5 and f[2] == 7 and f[4] == 19
        assert sum(f) & 0xFF == 0  # checksum includes the header byte
        dist += s16(f, 5)
    assert dist == pytest.approx(15, abs=1)  # 0.1 m/s for 150 ms, reported since last frame
    link.write(bytes([150, 0]))
    ls.step(0.1)
    assert link.take() == b""
    link.write(bytes([150, 1]))
    ls.step(0.030)
    assert len(link.take()) == 2 * 8
    link.write(bytes([148, 0]))  # empty stream list: stop
    ls.step(0.1)
    assert link.take() == b""


def test_led_and_song(rig):
    robot, ls, link = rig
    ask(ls, link, bytes([128, 139, 10, 0, 128]))  # passive: LEDs ignored
    assert robot.create.led_bits == 0
    ask(ls, link, bytes([131, 139, 10, 0, 128]))
    assert (robot.create.led_bits, robot.create.power_intensity) == (10, 128)
    ask(ls, link, bytes([140, 3, 2, 60, 32, 64, 32]))  # song 3: two notes of 0.5 s
    assert robot.create.songs[3] == [(60, 32), (64, 32)]
    assert ask(ls, link, bytes([141, 3, 149, 2, 36, 37])) == bytes([3, 1])
    ls.step(1.05, chunk=0.05)
    assert ask(ls, link, bytes([149, 1, 37])) == bytes([0])


def test_script_and_wait_time(rig):
    robot, ls, link = rig
    body = bytes([137, 0, 100, 0x80, 0x00, 155, 10, 137, 0, 0, 0, 0])  # 1 s at 0.1 m/s
    ask(ls, link, bytes([128, 131, 152, len(body)]) + body)
    assert ask(ls, link, bytes([154])) == bytes([len(body)]) + body
    x0 = robot.truth_pose()[0]
    # A sensor request queued behind the wait is answered only after it.
    assert ask(ls, link, bytes([153, 142, 35]), dt=0.5) == b""
    ls.step(0.55)
    assert link.take() == bytes([2])
    assert robot.truth_pose()[0] - x0 == pytest.approx(0.1, abs=0.0015)
    ls.step(0.2)
    assert robot.truth_pose()[0] - x0 == pytest.approx(0.1, abs=0.0015)


def test_wait_distance_and_angle(rig):
    robot, ls, link = rig
    x0 = robot.truth_pose()[0]
    ask(ls, link, bytes([128, 131, 137, 0, 200, 0x80, 0x00, 156, 0, 150, 137, 0, 0, 0, 0]))
    ls.step(1.5, chunk=0.05)
    assert robot.truth_pose()[0] - x0 == pytest.approx(0.150, abs=0.002)
    th0 = robot.truth_pose()[2]
    ask(ls, link, bytes([137, 0, 100, 0, 1, 157, 0, 90, 137, 0, 0, 0, 0]))
    ls.step(3.0, chunk=0.05)
    assert math.degrees(robot.truth_pose()[2] - th0) == pytest.approx(90, abs=0.6)
    # negative wait angle: clockwise
    ask(ls, link, bytes([137, 0, 100, 0xFF, 0xFF, 157, 0xFF, 0xA6, 137, 0, 0, 0, 0]))  # -90
    ls.step(3.0, chunk=0.05)
    assert math.degrees(robot.truth_pose()[2] - th0) == pytest.approx(0, abs=1.2)


def test_wait_event_bump_then_stop(rig):
    robot, ls, link = rig
    # drive toward the far wall at 0.5 m/s, wait for a bump (event 5), then stop
    ask(ls, link, bytes([128, 131, 137, 1, 0xF4, 0x80, 0x00, 158, 5, 137, 0, 0, 0, 0]))
    ls.step(25.0, chunk=0.1)
    assert robot.world.bump_left and robot.world.bump_right
    assert robot.create.req_velocity == 0
    assert ask(ls, link, bytes([142, 7]))[0] & 0x03 == 0x03


def test_safe_mode_wheel_drop_stops_and_goes_passive():
    from runtime.sim.config import WorldEvent

    for mode, expect_mode, expect_moving in ((131, 1, False), (132, 3, True)):
        cfg = quiet_config(events=[WorldEvent(t=0.5, wheel_drop=["left"])])
        with SimRobot(corridor_site(), config=cfg, seed=0) as robot:
            ls = Lockstep(robot)
            link = ls.open("create")
            link.write(bytes([128, mode, 137, 0, 200, 0x80, 0x00]))
            ls.step(1.0, chunk=0.05)
            d = ask(ls, link, bytes([149, 3, 7, 35, 39]))
            assert d[0] & 0x08  # left wheel drop bit
            assert d[1] == expect_mode
            assert (s16(d, 2) != 0) == expect_moving
            ls.close()


def test_wall_sensor_sees_a_wall_on_the_right_only():
    site = corridor_site(length_m=12.0, width_m=3.0)  # lower wall face at y = 0.10
    for y, expect in ((0.29, 1), (1.6, 0)):
        with SimRobot(site, config=quiet_config(), seed=0, start_pose=(5.0, y, 0.0)) as robot:
            ls = Lockstep(robot)
            link = ls.open("create")
            d = ask(ls, link, bytes([128, 149, 2, 8, 27]))
            assert d[0] == expect and (struct.unpack(">H", d[1:])[0] > 1000) == bool(expect)
            ls.close()
    # the wall on the LEFT is not seen (the sensor is on the right side)
    with SimRobot(site, config=quiet_config(), seed=0, start_pose=(5.0, 0.29, math.pi)) as robot:
        ls = Lockstep(robot)
        link = ls.open("create")
        assert ask(ls, link, bytes([128, 142, 8])) == bytes([0])
        ls.close()
