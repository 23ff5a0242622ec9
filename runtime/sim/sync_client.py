"""A small synchronous lock-step client for a SimRobot: real pyserial on the ptys, no asyncio.

It is what the emulator's own tests, benchmarks and examples use to talk to the robot exactly as
an independent Create 1 client would, while keeping sim time deterministic: before each step it
waits until the robot has consumed every byte written (``bytes_consumed``), and after it reads
until it has received every byte the robot emitted (``bytes_emitted``).  The runtime has its own
asyncio pump (:mod:`runtime.lockstep`) built on the same counters.
"""

from __future__ import annotations

import time

import serial

from runtime.protocols import create_oi as oi
from runtime.protocols import gyro_line as gl


class PortLink:
    """One pyserial connection to a SimRobot port, with byte counters."""

    def __init__(self, robot, which: str, baud: int | None = None):
        self.robot = robot
        self.which = which
        self.baud = baud or (oi.BAUD if which == "create" else gl.GYRO_BAUD)
        self.ser: serial.Serial | None = None
        self.received = bytearray()
        self.base_emitted = 0
        self.base_consumed = 0
        self.written = 0
        self.read_count = 0
        self.open()

    @property
    def port(self):
        return self.robot.create_port if self.which == "create" else self.robot.gyro_port

    def open(self) -> None:
        self.ser = serial.Serial(self.port.path, self.baud, timeout=0)
        # Bytes emitted before this open were never readable by us.
        self.base_emitted = self.port.bytes_emitted
        self.base_consumed = self.port.bytes_consumed
        self.written = 0
        self.read_count = 0

    def close(self) -> None:
        if self.ser is not None:
            self.ser.close()
            self.ser = None

    def write(self, data: bytes) -> None:
        self.ser.write(data)
        self.ser.flush()
        self.written += len(data)

    def take(self) -> bytes:
        """Everything received since the last take()."""
        out = bytes(self.received)
        self.received.clear()
        return out

    def _consumed(self) -> int:
        return self.port.bytes_consumed - self.base_consumed

    def _emitted(self) -> int:
        return self.port.bytes_emitted - self.base_emitted


class Lockstep:
    """Step a SimRobot with pyserial clients attached, deterministically."""

    def __init__(self, robot, timeout_s: float = 5.0):
        self.robot = robot
        self.links: dict[str, PortLink] = {}
        self.timeout_s = timeout_s

    def open(self, which: str) -> PortLink:
        link = PortLink(self.robot, which)
        self.links[which] = link
        self.robot.poll_input()  # notice the open now (a gyro open resets the Nano)
        return link

    def settle(self) -> None:
        """Until the robot has read every byte the clients wrote (no time passes)."""
        deadline = time.monotonic() + self.timeout_s
        for link in self.links.values():
            if link.ser is None or not link.port.connected:
                continue
            while link._consumed() < link.written:
                self.robot.poll_input()
                if time.monotonic() > deadline:
                    raise TimeoutError(f"{link.which}: robot did not consume the client's bytes")
                if link._consumed() < link.written:
                    time.sleep(0.0002)

    def drain(self) -> None:
        """Until each client has read every byte the robot emitted."""
        deadline = time.monotonic() + self.timeout_s
        for link in self.links.values():
            if link.ser is None or not link.port.connected:
                continue
            while link.read_count < link._emitted():
                try:
                    d = link.ser.read(65536)
                except serial.SerialException:
                    break
                if d:
                    link.received += d
                    link.read_count += len(d)
                elif time.monotonic() > deadline:
                    raise TimeoutError(f"{link.which}: bytes emitted by the robot never arrived")
                else:
                    time.sleep(0.0002)

    def step(self, dt: float, chunk: float | None = None) -> None:
        """Advance ``dt`` of sim time, settling and draining every ``chunk`` (default: tick)."""
        chunk = chunk or self.robot.config.tick_s
        end_us = int(round((self.robot.now + dt) * 1e6))
        while int(round(self.robot.now * 1e6)) < end_us:
            self.settle()
            h = min(chunk, (end_us - int(round(self.robot.now * 1e6))) / 1e6)
            self.robot.step(h)
            self.drain()

    def close(self) -> None:
        for link in self.links.values():
            link.close()


__all__ = ["Lockstep", "PortLink"]
