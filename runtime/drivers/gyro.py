"""The gyro driver: the Arduino Nano's ITG-3200 line protocol over pyserial.

Lines are split and checked by :class:`runtime.protocols.gyro_line.LineReader` (XOR checksum,
syntax, ranges); bad lines are counted and skipped.  The banner gives the sample rate and scale.

Bias: at start the robot stands still and the driver averages ``calibration_s`` of raw z
(after the Nano's boot banner), then subtracts that bias from every sample.  The yaw is the
integral of the bias-corrected rate over the Nano's own ``t_us`` timestamps (so a lost line does
not lose time), counter-clockwise positive, radians.

Loss: ``healthy`` turns false when no sample arrived for ``stale_s`` (clock time); the odometry
then falls back to the Create's angle.  A lost port gets a bounded reconnect; reopening resets a
real Nano, so the driver waits for the banner again but keeps its bias (the robot may be moving).
"""

from __future__ import annotations

import asyncio
import logging
import math
from collections.abc import Callable

from runtime.clock import sleep_aligned
from runtime.drivers.serial_port import CountingSerial
from runtime.messages import GyroSample, LogLine
from runtime.protocols import gyro_line as gl

log = logging.getLogger(__name__)

LINK_CHECK_S = 0.1  # the link supervisor's period


class GyroDriver:
    def __init__(
        self,
        port: CountingSerial,
        clock,
        bus=None,
        calibration_s: float = 2.0,
        boot_timeout_s: float = 4.0,
        stale_s: float = 0.3,
        reconnect_attempts: int = 20,
        reconnect_period_s: float = 0.5,
        checks=None,
    ) -> None:
        self.port = port
        # runtime.periodic.PeriodicChecks: the link check is one of its callbacks (else a task)
        self.checks = checks
        self.clock = clock
        self.bus = bus
        self.calibration_s = calibration_s
        self.boot_timeout_s = boot_timeout_s
        self.stale_s = stale_s
        self.reconnect_attempts = reconnect_attempts
        self.reconnect_period_s = reconnect_period_s
        self.reader = gl.LineReader()
        self.banner: gl.Banner | None = None
        self.lsb_per_dps = gl.LSB_PER_DPS
        self.bias_raw = 0.0
        self.calibrated = False
        self.yaw = 0.0  # rad, integrated since start
        self.samples = 0
        self.gaps = 0
        self.last_sample_t = -1.0
        self._prev: gl.GyroSample | None = None
        self._calib: list[int] | None = None
        self.listeners: list[Callable[[GyroSample], None]] = []
        self.given_up = False
        self._tasks: list[asyncio.Task] = []

    @property
    def errors(self) -> int:
        return self.reader.errors

    @property
    def healthy(self) -> bool:
        return (
            self.calibrated
            and self.port.connected
            and self.last_sample_t >= 0
            and self.clock.now() - self.last_sample_t <= self.stale_s
        )

    async def start(self) -> None:
        """Open, wait for samples after the Nano's boot, and calibrate the bias (standing still)."""
        if not self.port.connected:
            self.port.open()
        t0 = self.clock.now()
        while self.samples == 0:
            if self.clock.now() - t0 > self.boot_timeout_s:
                raise TimeoutError(
                    f"{self.port.path}: no gyro samples within {self.boot_timeout_s} s"
                )
            await self.clock.sleep(0.05)
        self._calib = []
        t1 = self.clock.now()
        while self.clock.now() - t1 < self.calibration_s:
            await self.clock.sleep(0.05)
        raw = self._calib
        self._calib = None
        if not raw:
            raise TimeoutError(f"{self.port.path}: gyro went silent during bias calibration")
        self.bias_raw = sum(raw) / len(raw)
        self.calibrated = True
        self.yaw = 0.0
        self._log(
            "info",
            f"bias {self.bias_raw / self.lsb_per_dps:+.4f} deg/s from {len(raw)} samples",
        )
        if self.checks is not None and self.checks.period_s == LINK_CHECK_S:
            self.checks.add(self._check_link)
        else:
            self._tasks.append(asyncio.ensure_future(self._supervise()))

    def cancel_tasks(self) -> None:
        """Cancel the driver's own background tasks (the link supervisor); the port stays open."""
        for t in self._tasks:
            t.cancel()

    async def close(self) -> None:
        self.cancel_tasks()
        self.port.close()

    def poll(self) -> int:
        data = self.port.read_available()
        if not data:
            return 0
        n = 0
        for kind, item in self.reader.feed(data):
            n += self.accept(item) if kind in ("sample", "banner") else 0
        return n

    def accept(self, item: gl.GyroSample | gl.Banner) -> int:
        """One parsed line (a sample or the banner); returns 1 for a sample.  The fast engine
        hands its samples here directly, without printing and parsing the lines."""
        if isinstance(item, gl.Banner):
            self.banner = item
            self.lsb_per_dps = item.lsb_per_dps
            self._prev = None  # the Nano rebooted: its t_us restarted
            return 0
        self._sample(item)
        return 1

    def _sample(self, s: gl.GyroSample) -> None:
        now = self.clock.now()
        if self._calib is not None:
            self._calib.append(s.raw_z)
        rate = math.radians((s.raw_z - self.bias_raw) / self.lsb_per_dps)
        if self._prev is not None:
            gap = gl.seq_gap(self._prev.seq, s.seq)
            self.gaps += gap
            dt = ((s.t_us - self._prev.t_us) % gl.T_US_MODULO) * 1e-6
            if self.calibrated and 0.0 < dt < 1.0:
                self.yaw += rate * dt
        self._prev = s
        self.samples += 1
        self.last_sample_t = now
        if self.bus is None and not self.listeners:
            return  # nobody reads the message (the fast engine)
        msg = GyroSample(now, s.seq, rate if self.calibrated else 0.0, s.raw_z, s.temperature_c)
        if self.bus is not None:
            self.bus.publish(msg)
        for fn in self.listeners:
            fn(msg)

    async def _supervise(self) -> None:
        while not self.given_up:
            await sleep_aligned(self.clock, LINK_CHECK_S)
            if not self.port.connected:
                await self._reconnect()

    def _check_link(self) -> None:
        """The supervisor's check as a periodic callback: a lost link holds the check while
        the reconnect runs (:meth:`runtime.periodic.PeriodicChecks.hold`)."""
        if self.given_up:
            self.checks.discard(self._check_link)
        elif not self.port.connected:
            self._tasks.append(self.checks.hold(self._check_link, self._reconnect()))

    async def _reconnect(self) -> None:
        self._log("warn", f"gyro link lost ({self.port.last_error}); using the Create's angle")
        for _ in range(self.reconnect_attempts):
            await self.clock.sleep(self.reconnect_period_s)
            if self.port.reopen():
                self._prev = None
                self._log("info", "gyro link back")
                return
        self.given_up = True
        self._log("error", "gyro gone for good; staying on the Create's angle")

    def _log(self, level: str, text: str) -> None:
        getattr(log, "warning" if level == "warn" else level)("gyro: %s", text)
        if self.bus is not None:
            self.bus.publish(LogLine(self.clock.now(), level, "gyro", text))
