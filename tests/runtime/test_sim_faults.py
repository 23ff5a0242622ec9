"""Fault injection on the Create's serial line: garbage, dropped bytes, bad checksums, unplug."""

import os
import time

import pytest
import serial

from runtime.protocols import create_oi as oi
from runtime.sim.config import SimConfig
from runtime.sim.default_world import corridor_site
from runtime.sim.robot import SimRobot
from runtime.sim.sync_client import Lockstep

STREAM = bytes([128, 131, 148, 2, 7, 19, 137, 0, 100, 0x80, 0x00])


def run_stream(cfg: SimConfig, seconds: float = 3.0, seed: int = 2):
    with SimRobot(corridor_site(), config=cfg, seed=seed) as robot:
        ls = Lockstep(robot)
        c = ls.open("create")
        c.write(STREAM)
        ls.step(seconds, chunk=0.05)
        data = c.take()
        ls.close()
        return robot, data


def test_bad_checksums_are_rejected_and_counted():
    cfg = SimConfig()
    cfg.faults.create.bad_checksum_prob = 0.1
    robot, data = run_stream(cfg)
    p = oi.StreamParser(expected_ids=[7, 19])
    good = list(p.feed(data))
    frames = len(data) // 8
    assert frames == 200  # 3 s / 15 ms; no byte lost, only checksums spoiled
    assert p.stats.bad_checksum == robot.bad_checksums_sent
    assert 0.05 * frames < robot.bad_checksums_sent < 0.15 * frames
    assert len(good) == frames - robot.bad_checksums_sent


def test_garbage_and_drops_parser_resyncs():
    cfg = SimConfig()
    cfg.faults.create.garbage_prob = 0.05
    cfg.faults.create.drop_prob = 0.002
    robot, data = run_stream(cfg)
    port = robot.create_port
    assert port.garbage_bytes > 0 and port.bytes_dropped > 0
    assert port.bytes_emitted == len(data)  # garbage counts as emitted, drops do not
    p = oi.StreamParser(expected_ids=[7, 19])
    good = list(p.feed(data))
    assert 150 < len(good) < 200
    total = sum(f[19] for f in good)
    assert 0 < total <= 300 + 5  # 0.1 m/s for 3 s at most; lost frames lose distance


def test_disconnect_and_reconnect_via_stable_symlink():
    cfg = SimConfig()
    cfg.faults.create.disconnect_at_s = 1.0
    cfg.faults.create.reconnect_after_s = 0.5
    with SimRobot(corridor_site(), config=cfg, seed=0) as robot:
        path = robot.create_port_path
        first = os.path.realpath(path)
        ls = Lockstep(robot)
        c = ls.open("create")
        c.write(bytes([128, 131, 137, 0, 100, 0x80, 0x00]))
        ls.step(1.1, chunk=0.05)
        assert not robot.connected["create"] and not os.path.exists(path)
        with pytest.raises(serial.SerialException):
            for _ in range(50):  # the kernel reports the hang-up on the next read
                c.ser.read(10)
                time.sleep(0.002)
        c.close()
        x_unplugged = robot.truth_pose()[0]
        ls.step(0.5, chunk=0.05)
        assert robot.connected["create"]
        assert robot.truth_pose()[0] > x_unplugged  # the robot kept driving meanwhile
        second = os.path.realpath(path)
        assert second.startswith("/dev/pts/") and first.startswith("/dev/pts/")
        assert robot.create_port.generation == 2  # a new pty (the kernel may reuse the number)
        c.open()  # the client reopens the same path
        robot.poll_input()
        c.write(bytes([142, 35]))
        ls.step(0.01)
        assert c.take() == bytes([2])  # still in Safe mode: the Create itself never reset
        ls.close()
