"""The simulated robot of ``robot-run`` without its pseudo-terminals: the fast engine's devices.

:class:`FastRobot` is :class:`runtime.sim.robot.SimRobot` minus the byte transport.  The world
(:class:`~runtime.sim.world.World`), the Create emulator and the gyro emulator are the same
objects, seeded from the same ``SeedSequence(seed)`` split (so a seed draws the same wheel,
wheel-base, start-pose and gyro errors in both engines); the difference is how their output
reaches the drivers:

* the Create emulator puts each stream frame's packet values in a list instead of encoding the
  frame, and :class:`UnframedLink` hands them to
  :meth:`runtime.drivers.create.CreateDriver.accept` (what the driver's frame parser would
  have decoded); the driver's commands (Start, Safe, Stream, Drive) still go to the emulator
  as the Open Interface bytes;
* the gyro emulator puts its banner and samples in a list instead of printing the lines, and
  they go to :meth:`runtime.drivers.gyro.GyroDriver.accept`.

Everything the runtime computes from them (odometry, the gyro's bias calibration and
integration, the executor's motion control, the navigator) is the runtime's own code.

Physics steps at ``physics_dt`` (the full simulator: the 5 ms base tick; the Create streams
at most one frame per step).  The gyro is still sampled at its own rate inside a longer physics
step (one sub-tick per sample period, the true yaw rate held over the step), so its noise and
quantisation per sample are those of the hardware model.
The stepping contract is the one :class:`~runtime.lockstep.LockstepPump` drives:
``step(dt)``, ``poll_input()``, ``now``, and ``create_port`` / ``gyro_port`` whose byte counters
stay at zero (nothing crosses a kernel buffer, so there is nothing in flight to wait for).
"""

from __future__ import annotations

import numpy as np

from runtime.sim.config import SimConfig
from runtime.sim.create_emulator import CreateEmulator
from runtime.sim.gyro_emulator import GyroEmulator
from runtime.sim.world import World


class UnframedSerial:
    """The surface of :class:`runtime.drivers.serial_port.CountingSerial` that the drivers and
    the pump use, for a port whose far end is in this process.  Written bytes are queued for
    the emulator; what the emulator answers as bytes (Query List replies, when the driver polls
    instead of streaming) is read back with :meth:`read_available`."""

    def __init__(self, name: str) -> None:
        self.path = f"<fast {name}>"
        self.name = name
        self.ser: object | None = None
        self.bytes_read = 0
        self.bytes_written = 0
        self.errors = 0
        self.reconnects = 0
        self.generation = 0
        self.last_error = ""
        self.on_open: list = []
        self.on_close: list = []
        self.outbox = bytearray()  # client -> emulator
        self.inbox = bytearray()  # emulator -> client (replies that are not stream frames)
        self.opened = 0  # times a client opened it (the gyro's DTR reset)

    @property
    def connected(self) -> bool:
        return self.ser is not None

    def open(self) -> None:
        self.ser = self
        self.generation += 1
        self.opened += 1

    def reopen(self) -> bool:
        self.open()
        self.reconnects += 1
        return True

    def close(self) -> None:
        self.ser = None

    def read_available(self) -> bytes:
        if not self.inbox or self.ser is None:
            return b""
        data = bytes(self.inbox)
        self.inbox.clear()
        return data

    def write(self, data: bytes) -> bool:
        if self.ser is None:
            return False
        self.outbox += data
        return True


class _Counters:
    """The simulator side of a port as the pump sees it: nothing emitted, nothing in flight."""

    bytes_emitted = 0
    bytes_consumed = 0
    connected = True


class UnframedLink:
    """Delivers one emulator's queued output to its driver (the pump calls it as ``poll``)."""

    def __init__(self, queue: list, accept) -> None:
        self.queue = queue
        self.accept = accept

    def poll(self) -> int:
        q = self.queue
        if not q:
            return 0
        items = q[:]
        q.clear()
        for item in items:
            self.accept(item)
        return len(items)


class FastRobot:
    # The pump's contract for a simulator in this process: poll_input() takes every byte the
    # drivers wrote, and the drivers get the output as parsed items, so nothing is in flight.
    in_process = True

    def __init__(
        self,
        site,
        placement=None,
        config: SimConfig | None = None,
        seed: int = 0,
        physics_dt: float | None = None,
    ) -> None:
        self.config = config or SimConfig()
        self.site = site
        self.markers = list(placement.markers) if placement is not None else []
        # The same split as SimRobot: world, gyro, then the three fault streams (unused here).
        s_world, s_gyro, *_faults = np.random.SeedSequence(int(seed)).spawn(5)
        self.world = World(
            site.map, site.start, self.config, np.random.default_rng(s_world), self.markers
        )
        self.create = CreateEmulator(self.world, self.config.create)
        self.gyro = GyroEmulator(self.config.gyro, np.random.default_rng(s_gyro))
        self.create.unframed = []
        self.gyro.unframed = []
        self.create_serial = UnframedSerial("create")
        self.gyro_serial = UnframedSerial("gyro")
        self.create_port = _Counters()
        self.gyro_port = _Counters()
        dt = self.config.tick_s if physics_dt is None else float(physics_dt)
        self._tick_us = max(1, int(round(dt * 1e6)))
        # The gyro ticks once per sample period (10 ms): each sample integrates its own period.
        self._sub_us = max(1, int(round(1e6 / self.config.gyro.rate_hz)))
        self._now_us = 0
        self._gyro_opened = 0

    @property
    def now(self) -> float:
        return self._now_us / 1e6

    @property
    def tick_s(self) -> float:
        return self._tick_us / 1e6

    def truth_pose(self) -> tuple[float, float, float]:
        return self.world.truth_pose()

    def poll_input(self) -> int:
        """Move the drivers' command bytes to the Create emulator; a gyro port opened since
        the last call resets the Nano (as DTR does).  Never advances time."""
        out = self.create_serial.outbox
        n = len(out)
        if n:
            self.create.feed(bytes(out))
            out.clear()
        if self.gyro_serial.opened != self._gyro_opened:
            self._gyro_opened = self.gyro_serial.opened
            self.gyro.reset(self.now)
        self.gyro_serial.outbox.clear()  # the Nano sketch ignores its input
        return n

    def step(self, dt: float) -> None:
        remaining = int(round(dt * 1e6))
        first = True
        while remaining > 0:
            h = min(self._tick_us, remaining)
            if first:
                self.poll_input()
                first = False
            t_us = self._now_us
            out = self.create.tick(t_us / 1e6, h / 1e6)  # commands, physics, stream frame
            if out:
                self.create_serial.inbox += out
            # the gyro at its own sampling grid, the yaw rate of this step
            self.gyro.tick_span(t_us, h, self._sub_us, self.world.yaw_rate)
            self._now_us += h
            remaining -= h


__all__ = ["FastRobot", "UnframedLink", "UnframedSerial"]
