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

The common physics ticks (open floor, no command to parse, no wall sensor in the stream) are
made by :mod:`runtime.simscore.device_kernel` in one compiled call per pump step, with the
arithmetic of the emulators' Python; every other tick is made by that Python
(``compiled=False``: all of them, the reference ``tests/runtime/test_device_kernel.py``
compares with, tick by tick).

Physics steps at ``physics_dt`` (the full simulator: the 5 ms base tick; the Create streams
at most one frame per step).  The gyro is still sampled at its own rate inside a longer physics
step (one sub-tick per sample period, the true yaw rate held over the step), so its noise and
quantisation per sample are those of the hardware model.
The stepping contract is the one :class:`~runtime.lockstep.LockstepPump` drives:
``step(dt)``, ``poll_input()``, ``now``, and ``create_port`` / ``gyro_port`` whose byte counters
stay at zero (nothing crosses a kernel buffer, so there is nothing in flight to wait for).
"""

from __future__ import annotations

import math

import numpy as np

from runtime.sim.config import SimConfig
from runtime.sim.create_emulator import DEG_PER_MM, CreateEmulator
from runtime.sim.gyro_emulator import MAX_ROWS, GyroEmulator
from runtime.sim.world import World
from runtime.simscore import device_kernel as dk

_KERNEL_TICKS = 16  # ticks per kernel call at most (its frame rows; a pump step has 1-3)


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
        compiled: bool = True,
    ) -> None:
        """``compiled``: the common ticks through :mod:`runtime.simscore.device_kernel`
        (False: every tick in the emulators' Python, the reference it is tested against).

        The robot keeps a copy of ``config``, taken here: the compiled ticks read its
        constants once, so a config changed afterwards must not reach the Python ticks only."""
        self.config = (config or SimConfig()).model_copy(deep=True)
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
        self._s = np.zeros(dk.N_STATE)
        self._k = self._kernel_constants()
        # ticks per kernel call: its frame rows, and the gyro's output rows (a sample a period)
        self._kernel_ticks = (
            0 if not compiled else min(_KERNEL_TICKS, MAX_ROWS // -(-self._tick_us // self._sub_us))
        )
        self._frames = np.zeros((_KERNEL_TICKS, dk.N_FRAME))
        self._rates = np.zeros(_KERNEL_TICKS)

    def _kernel_constants(self) -> np.ndarray:
        w, cfg, cc = self.world, self.config, self.create.config
        k = np.zeros(dk.N_CONST)
        k[dk.K_ACCEL] = cfg.wheels.accel_limit
        k[dk.K_SLIP_SIGMA] = cfg.wheels.slip_sigma
        k[dk.K_SLIP_L] = cfg.wheels.slip_corr_m
        k[dk.K_LEFT] = w.bias.left_scale
        k[dk.K_RIGHT] = w.bias.right_scale
        k[dk.K_BASE] = w.bias.wheel_base_true
        k[dk.K_SPIN] = cfg.wheels.wall_spin_fraction
        k[dk.K_OX], k[dk.K_OY], k[dk.K_RES] = w._ox, w._oy, w._res
        k[dk.K_ROWS], k[dk.K_COLS] = w._rows, w._cols
        k[dk.K_SLACK] = w._slack
        k[dk.K_TOUCH] = w._touch
        k[dk.K_BUMP_REACH] = w.radius + cfg.bumper.contact_m
        k[dk.K_DEG_PER_MM] = DEG_PER_MM
        k[dk.K_IDLE_MA] = cc.idle_current_ma
        k[dk.K_DRIVE_MA] = cc.drive_current_ma_per_m_s
        k[dk.K_V_EMPTY] = cc.voltage_empty_mv
        k[dk.K_V_FULL] = cc.voltage_full_mv
        k[dk.K_CAPACITY] = cc.battery_capacity_mah
        k[dk.K_PERIOD] = cc.stream_period_s
        k[dk.K_KEEP_D] = cc.distance_keep_remainder
        k[dk.K_KEEP_A] = cc.angle_keep_remainder
        return k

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
        if remaining <= 0:
            return
        self.poll_input()
        tick = self._tick_us
        n = -(-remaining // tick)
        last = remaining - (n - 1) * tick
        while n > 0:
            # the common ticks compiled (runtime.simscore.device_kernel), the others in Python
            m = min(n, self._kernel_ticks)
            if m and self._kernel_ready():
                done = self._common_ticks(m, last if m == n else tick)
                n -= done
                if done == m:
                    continue
            self._python_tick(last if n == 1 else tick)  # one the kernel does not make
            n -= 1

    def _python_tick(self, h: int) -> None:
        """One tick with the emulators' Python: commands, physics, stream frame, gyro."""
        t_us = self._now_us
        out = self.create.tick(t_us / 1e6, h / 1e6)
        if out:
            self.create_serial.inbox += out
        # the gyro at its own sampling grid, the yaw rate of this step
        self.gyro.tick_span(t_us, h, self._sub_us, self.world.yaw_rate)
        self._now_us += h

    def _kernel_ready(self) -> bool:
        """No command to parse, the wheels' command applied, the robot on its wheels, a
        stream without the wall sensor: what the compiled tick assumes (it checks the floor).
        Sets the kernel's stream constants on the way (the stream can change between steps)."""
        c, w = self.create, self.world
        if c.inbuf or w.lifted or c.unframed is None:
            return False
        if not c.wheels_applied():
            return False
        k = self._k
        streaming = c.streaming
        if streaming:
            _enc, ids, consume = c._encoder(c.stream_ids)
            if 8 in ids or 27 in ids:
                return False
            k[dk.K_CONSUME_D] = 19 in consume
            k[dk.K_CONSUME_A] = 20 in consume
        k[dk.K_STREAMING] = streaming
        return True

    def _common_ticks(self, n: int, last: int) -> int:
        """Up to ``n`` ticks through the compiled kernel; returns how many it made."""
        c, w = self.create, self.world
        ns = w._noise
        s = self._s
        s[:] = (
            w.x, w.y, w.theta, w.v_left, w.v_right, w.cmd_left, w.cmd_right, w._slip_l,
            w._slip_r, w.odometer, w.speed, w.enc_left, w.enc_right, w.yaw_rate, c.now,
            c.distance_acc, c.angle_acc, c._wait_dist, c._wait_angle, c.charge_mah,
            c.current_ma, math.nan if c._next_stream is None else c._next_stream, ns.i,
            w.blocked,
        )  # fmt: skip
        g = self.gyro
        gst, gk, gnoise, gout = g.kernel_arrays(self._tick_us, n, self._sub_us)
        done, n_frames, n_gyro = dk.common_ticks_and_gyro(
            self._now_us, self._tick_us, n, last, s, self._k, w.clearance_grid, ns.arr,
            self._frames, self._rates, self._sub_us, gst, gk, gnoise, gout,
        )  # fmt: skip
        if not done:
            return 0
        v = s.tolist()
        w.x, w.y, w.theta, w.v_left, w.v_right = v[0:5]
        w._slip_l, w._slip_r, w.odometer, w.speed, w.enc_left, w.enc_right, w.yaw_rate = v[7:14]
        (c.now, c.distance_acc, c.angle_acc, c._wait_dist, c._wait_angle, c.charge_mah,
         c.current_ma) = v[14:21]  # fmt: skip
        c._next_stream = None if math.isnan(v[21]) else v[21]
        ns.i = int(v[22])
        w.blocked = bool(v[23])
        w.bump_left = w.bump_right = False
        if n_frames:
            sink = c.unframed
            for now, dist, ang, volt, cur, charge in self._frames[:n_frames].tolist():
                sink.append(c.packet_values(0, int(dist), int(ang), int(volt), int(cur),
                                            int(charge), now))  # fmt: skip
        # the gyro's samples over the same ticks, made in the same call at their yaw rates
        g.emit(n_gyro)
        end = last if done == n else self._tick_us
        self._now_us += (done - 1) * self._tick_us + end
        return done


__all__ = ["FastRobot", "UnframedLink", "UnframedSerial"]
