"""The Nano + ITG-3200 emulator over pyserial: reset on open, banner, line format, noise model."""

import math
import statistics

import pytest

from runtime.protocols import gyro_line as gl
from runtime.sim.config import SimConfig
from runtime.sim.default_world import corridor_site
from runtime.sim.robot import SimRobot
from runtime.sim.sync_client import Lockstep


def samples(data: bytes):
    r = gl.LineReader()
    items = list(r.feed(data))
    return [s for k, s in items if k == "sample"], items, r


@pytest.fixture
def rig():
    cfg = SimConfig()
    with SimRobot(corridor_site(), config=cfg, seed=3) as robot:
        ls = Lockstep(robot)
        robot.step(0.5)  # the port sits closed for a while: nothing is sent, no reset yet
        assert robot.gyro_port.bytes_emitted == 0
        g = ls.open("gyro")
        yield robot, ls, g
        ls.close()


def test_open_resets_boot_delay_then_banner_and_100hz_lines(rig):
    robot, ls, g = rig
    t_open = robot.now
    ls.step(1.45, chunk=0.05)
    assert g.take() == b""  # the bootloader is silent for ~1.5 s
    ls.step(1.05, chunk=0.05)
    data = g.take()
    assert data.startswith(b"# ITG3200 gyro v1 rate_hz=100 lsb_per_dps=14.375")
    got, items, reader = samples(data)
    assert items[0][0] == "banner" and items[0][1].rate_hz == 100
    assert reader.errors == 0
    assert [s.seq for s in got] == list(range(len(got))) and 95 <= len(got) <= 101
    assert {b.t_us - a.t_us for a, b in zip(got, got[1:])} == {10000}
    assert got[0].t_us == pytest.approx((t_open + 1.5 - t_open) * 1e6, abs=20000)
    # every line is exactly what the protocol module formats
    for line in data.split(b"\r\n")[2:-1]:
        assert gl.format_line(gl.parse_line(line)) == line + b"\r\n"


def test_stationary_statistics_match_the_model(rig):
    robot, ls, g = rig
    ls.step(6.5, chunk=0.1)
    got, _, _ = samples(g.take())
    rates = [s.rate_dps for s in got]
    assert len(rates) > 450
    assert statistics.mean(rates) == pytest.approx(robot.gyro.bias_dps, abs=0.1)
    assert statistics.pstdev(rates) == pytest.approx(0.38, rel=0.25)  # datasheet noise
    temps = [s.temperature_c for s in got]
    assert 23.5 < temps[0] < 24.6 and temps[-1] > temps[0]  # the die warms up


def test_rate_scale_during_a_turn(rig):
    robot, ls, g = rig
    c = ls.open("create")
    ls.step(2.0, chunk=0.1)
    g.take()
    bias = robot.gyro.bias_dps
    th0 = robot.truth_pose()[2]
    c.write(bytes([128, 132, 137, 0, 100, 0, 1]))  # turn in place, CCW
    ls.step(0.5, chunk=0.05)  # accelerate
    g.take()
    th1 = robot.truth_pose()[2]
    ls.step(2.0, chunk=0.05)
    got, _, _ = samples(g.take())
    true_dps = math.degrees(robot.truth_pose()[2] - th1) / 2.0
    meas = statistics.mean(s.rate_dps for s in got) - bias
    assert true_dps > 30 and th1 > th0
    # the per-run scale error is the only difference (the raw unit is 14.375 LSB per deg/s)
    assert meas == pytest.approx(true_dps * (1 + robot.gyro.scale_err), rel=0.01)


def test_reopen_resets_again(rig):
    robot, ls, g = rig
    ls.step(2.0, chunk=0.1)
    assert g.take()
    g.close()
    ls.step(0.2)
    g.open()
    robot.poll_input()
    ls.step(1.4, chunk=0.1)
    assert g.take() == b""
    ls.step(0.3, chunk=0.1)
    got, items, _ = samples(g.take())
    assert items[0][0] == "banner" and got[0].seq == 0


def test_corrupt_lines_are_caught_by_the_checksum():
    cfg = SimConfig()
    cfg.faults.gyro.corrupt_line_prob = 0.2
    with SimRobot(corridor_site(), config=cfg, seed=4) as robot:
        ls = Lockstep(robot)
        g = ls.open("gyro")
        ls.step(6.5, chunk=0.1)
        got, items, reader = samples(g.take())
        sent = robot.gyro.lines_sent
        assert reader.errors == robot.corrupt_lines_sent  # every corrupt line is rejected
        assert 0.12 * sent < reader.errors < 0.28 * sent
        assert len(got) == sent - reader.errors
        ls.close()


def test_unplug_and_replug_reboots_the_nano():
    cfg = SimConfig()
    cfg.faults.gyro.disconnect_at_s = 3.0
    cfg.faults.gyro.reconnect_after_s = 1.0
    with SimRobot(corridor_site(), config=cfg, seed=5) as robot:
        ls = Lockstep(robot)
        g = ls.open("gyro")
        ls.step(3.1, chunk=0.1)
        before, _, _ = samples(g.take())
        assert before and not robot.connected["gyro"]
        g.close()
        ls.step(1.0, chunk=0.1)
        assert robot.connected["gyro"]
        g.open()
        robot.poll_input()
        ls.step(2.0, chunk=0.1)
        got, items, _ = samples(g.take())
        assert items[0][0] == "banner" and got[0].seq == 0
        assert got[0].t_us == pytest.approx(1.5e6, abs=20000)  # micros() restarts at reset
        ls.close()
