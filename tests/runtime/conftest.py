"""Fixture ``hostile_robot``: a fake Create and a fake gyro on pseudo-terminals, hostile.

Each fake is the simulator's own device (:class:`runtime.sim.robot.SimRobot`: its Create 1 and
gyro emulators behind :class:`runtime.sim.pty_port.PtyPort`), paced to the wall clock in a
thread like ``robot-sim create``, with what it sends back replaced according to a mode:

Create modes
    ``honest``        the emulator as it is
    ``silent``        takes every command, never sends a byte
    ``garbage``       sends random bytes at about the line rate, whatever it is told
    ``bad_checksum``  streams frames whose checksum is wrong under both conventions; sends no
                      Query List reply (its replies would carry no checksum to fail)
    ``stall``         honest until ``at_s`` after the first command, then silent for good
    ``reset``         honest until then, then back in Off mode with its stream dropped (a
                      brown-out reset): it answers again after Start, Safe/Full and Stream
    ``unplug``        honest until then, then the cable is pulled for good

Gyro modes: ``honest``, ``silent``, ``garbage``.

The fakes record every command the Create received (``commands``: (wall s since start, bytes))
so a test can check that no motion was ever commanded without sensor data.
"""

from __future__ import annotations

import threading
import time

import numpy as np
import pytest

from runtime.protocols.create_oi import Mode, Opcode
from runtime.sim.robot import SimRobot

CREATE_MODES = ("honest", "silent", "garbage", "bad_checksum", "stall", "reset", "unplug")
GYRO_MODES = ("honest", "silent", "garbage")
_GARBAGE_PER_TICK = 29  # 57600 baud is 5.76 bytes per ms; one tick is 5 ms


class HostileRobot:
    """A SimRobot whose Create and gyro misbehave as told, served in real time."""

    def __init__(self, site, placement, create="honest", gyro="honest", at_s=4.0, seed=1):
        assert create in CREATE_MODES and gyro in GYRO_MODES
        self.create_mode, self.gyro_mode, self.at_s = create, gyro, float(at_s)
        self.sim = SimRobot(site, placement, seed=seed)
        self.rng = np.random.default_rng(12345)
        self.commands: list[tuple[float, bytes]] = []
        self.frames_sent = 0  # honest stream frames and replies that went out
        self.did_reset = False
        self.did_unplug = False
        self.t_first: float | None = None  # sim time of the first command received
        self.t_moving: float | None = None  # sim time the first moving Drive was seen
        self._moved = False
        self.fault_wall: float | None = None  # wall time (as in ``commands``) of the fault
        self._wall0 = time.monotonic()
        emu = self.sim.create
        self._create_tick, self._execute = emu.tick, emu._execute
        emu.tick = self._tick_create
        emu._execute = self._log_command
        if create == "bad_checksum":
            emu.frame_filter = self.sim._bad_checksum
            self.sim.config.faults.create.bad_checksum_prob = 1.0
        self._gyro_tick = self.sim.gyro.tick
        self.sim.gyro.tick = self._tick_gyro
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._serve, name="hostile-robot", daemon=True)
        self._thread.start()

    @property
    def create_path(self) -> str:
        return self.sim.create_port_path

    @property
    def gyro_path(self) -> str:
        return self.sim.gyro_port_path

    def drives(self) -> list[tuple[float, int]]:
        """(wall time, velocity) of every Drive the Create received."""
        out = []
        for t, cmd in self.commands:
            if cmd[0] == Opcode.DRIVE:
                v = (cmd[1] << 8) | cmd[2]
                out.append((t, v - 0x10000 if v >= 0x8000 else v))
        return out

    def starts(self) -> int:
        return sum(1 for _, cmd in self.commands if cmd[0] == Opcode.START)

    # -- the modes --------------------------------------------------------------------------
    def _log_command(self, cmd: bytes, out: bytearray) -> None:
        self.commands.append((time.monotonic() - self._wall0, bytes(cmd)))
        if cmd[0] == Opcode.DRIVE and len(cmd) >= 3 and (cmd[1] or cmd[2]):
            self._moved = True
        n = len(out)
        self._execute(cmd, out)
        if self.create_mode == "bad_checksum" and cmd[0] in (Opcode.SENSORS, Opcode.QUERY_LIST):
            del out[n:]

    def _tick_create(self, now: float, dt: float) -> bytes:
        mode = self.create_mode
        if self.t_first is None and self.commands:
            self.t_first = now  # the fault times count from the client's first command
        if self.t_moving is None and self._moved:
            self.t_moving = now
        # a stall counts from the first motion, so that it comes mid-drive however long the
        # client's start-up took on a loaded machine (gyro calibration, the first snapshot)
        start = self.t_moving if mode == "stall" else self.t_first
        late = start is not None and now >= start + self.at_s
        if late and self.fault_wall is None:
            self.fault_wall = time.monotonic() - self._wall0  # on the commands' clock
        if mode == "reset" and late and not self.did_reset:
            self.did_reset = True
            emu = self.sim.create
            emu._stop()
            emu.mode = Mode.OFF
            emu.stream_ids = ()
            emu._next_stream = None
        if mode == "unplug" and late and not self.did_unplug:
            self.did_unplug = True
            self.sim.create_port.disconnect()
        out = self._create_tick(now, dt)
        if mode == "silent" or (mode == "stall" and late):
            return b""
        if mode == "garbage":
            return self.rng.integers(0, 256, _GARBAGE_PER_TICK, dtype=np.uint8).tobytes()
        if out and mode != "bad_checksum":
            self.frames_sent += 1
        return out

    def _tick_gyro(self, now: float, dt: float, rate: float) -> bytes:
        out = self._gyro_tick(now, dt, rate)
        if self.gyro_mode == "silent":
            return b""
        if self.gyro_mode == "garbage":
            return self.rng.integers(0, 256, 12, dtype=np.uint8).tobytes()
        return out

    # -- serving ----------------------------------------------------------------------------
    def _serve(self) -> None:
        sim, tick = self.sim, self.sim.config.tick_s
        wall0, sim0 = time.monotonic(), sim.now
        while not self._stop.is_set():
            delay = wall0 + (sim.now + tick - sim0) - time.monotonic()
            if delay > 0 and self._stop.wait(delay):
                break
            sim.step(tick)

    def close(self) -> None:
        self._stop.set()
        self._thread.join(5)
        self.sim.close()


@pytest.fixture
def hostile_robot():
    """``hostile_robot(site, placement, create=..., gyro=..., at_s=...)`` -> a served
    :class:`HostileRobot`, closed after the test."""
    yield from _hostile_robots()


@pytest.fixture(scope="module")
def hostile_robot_module():
    """:func:`hostile_robot` for a module's runs made together (closed after the module)."""
    yield from _hostile_robots()


def _hostile_robots():
    made: list[HostileRobot] = []

    def make(*args, **kw) -> HostileRobot:
        made.append(HostileRobot(*args, **kw))
        return made[-1]

    yield make
    for dev in made:
        dev.close()
