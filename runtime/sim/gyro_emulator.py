"""An Arduino Nano + ITG-3200 emulator that prints :mod:`runtime.protocols.gyro_line` lines.

Reset and boot
--------------
Opening the USB serial port of a real Nano toggles DTR, which resets the board: the bootloader
runs for about 1.5 s, then the sketch prints its banner and starts sampling.  A pseudo-terminal
has no DTR line, so :class:`runtime.sim.robot.SimRobot` watches the pty master instead: while no
process holds the slave open the master polls as POLLHUP; when that stops (a client opened the
port) it calls :meth:`GyroEmulator.reset`.  ``reset()`` may also be called directly.  Nothing is
sent while the port is closed or the board is booting, exactly like the hardware.

Sensor model (figures in :class:`runtime.sim.config.GyroConfig`)
----------------------------------------------------------------
``measured = true_rate * (1 + scale_err) + bias(t) + temp_coeff * (T(t) - T0) + white noise``,
quantised to 14.375 LSB per deg/s and clipped to the int16 range (+-2000 deg/s full scale).  The
sample is the mean true rate over the sample period (the ITG-3200's low-pass filter).  The bias
starts at a per-run offset and random-walks; the die temperature rises exponentially from
``temp_start_c`` after power-up and is reported in TEMP_OUT units.  Clock: ``t_us`` counts from
the reset, like ``micros()``.
"""

from __future__ import annotations

import math

import numpy as np

from runtime.protocols import gyro_line as gl
from runtime.sim.config import GyroConfig
from runtime.sim.world import NormalStream


class GyroEmulator:
    def __init__(self, config: GyroConfig, rng: np.random.Generator):
        self.config = config
        self.scale_err = float(rng.normal(0.0, config.scale_sigma)) if config.scale_sigma else 0.0
        self.bias_dps = (
            float(rng.normal(0.0, config.bias_sigma_dps)) if config.bias_sigma_dps else 0.0
        )
        self._noise = NormalStream(rng)
        self.period = 1.0 / config.rate_hz
        self.powered_at = 0.0  # sim time of power-up (temperature model)
        self.reset_at: float | None = None  # None: not reset yet (port never opened)
        self.booted = False
        self.seq = 0
        self._next_sample = 0.0
        self._rate_int = 0.0  # integral of true yaw rate over the current sample, deg
        self._int_time = 0.0
        self.line_filter = None  # fault injection hook: bytes -> bytes
        self.lines_sent = 0
        self._walk_dt = -1.0
        self._walk_step = 0.0
        # Unframed delivery (the fast engine): a list that receives the banner and samples as
        # parsed objects (gl.Banner, gl.GyroSample) instead of the printed lines.  The sensor
        # model, the sample timing and the quantisation are the same either way.
        self.unframed: list | None = None

    def reset(self, now: float) -> None:
        """DTR reset: reboot the Nano (the ITG-3200 keeps its state -- it is not reset)."""
        self.reset_at = now
        self.booted = False
        self.seq = 0
        self._rate_int = 0.0
        self._int_time = 0.0

    def power_cycle(self, now: float) -> None:
        """USB unplugged and plugged back: the whole board (gyro included) restarts."""
        self.powered_at = now
        self.reset_at = None
        self.booted = False

    def temperature_c(self, now: float) -> float:
        c = self.config
        t = max(0.0, now - self.powered_at)
        return c.temp_start_c + c.temp_rise_c * (1.0 - math.exp(-t / c.temp_tau_s))

    def measured_dps(self, true_dps: float, now: float) -> float:
        """One sample's rate in deg/s (before quantisation); advances the noise stream."""
        return self._measured(true_dps, self.temperature_c(now))

    def _measured(self, true_dps: float, temp_c: float) -> float:
        c = self.config
        return (
            true_dps * (1.0 + self.scale_err)
            + self.bias_dps
            + c.temp_coeff_dps_per_c * (temp_c - c.temp_start_c)
            + c.noise_dps * self._noise()
        )

    def tick(self, now: float, dt: float, true_rate_rad_s: float) -> bytes:
        """Advance ``dt`` ending at ``now + dt``; return the bytes printed meanwhile."""
        # Called once per sample period for a whole run (34 000 times in a fast-engine run):
        # early returns, and no bytes built when the output is unframed.
        c = self.config
        noise = self._noise
        if c.bias_walk_dps_per_sqrt_s:
            if dt != self._walk_dt:
                self._walk_dt = dt
                self._walk_step = c.bias_walk_dps_per_sqrt_s * math.sqrt(dt)
            self.bias_dps += self._walk_step * noise()
        end = now + dt
        if self.reset_at is None:
            return b""
        if not self.booted:
            if end + 1e-9 < self.reset_at + c.boot_delay_s:
                return b""
            self.booted = True
            out = b""
            if self.unframed is not None:
                self.unframed.append(gl.parse_banner(gl.banner_lines(c.rate_hz)[0].strip()))
            else:
                out = b"".join(gl.banner_lines(c.rate_hz))
            self._next_sample = end + self.period
            self._rate_int = 0.0
            self._int_time = 0.0
            return out
        self._rate_int += math.degrees(true_rate_rad_s) * dt
        self._int_time += dt
        if end + 1e-9 < self._next_sample:
            return b""
        mean = self._rate_int / self._int_time if self._int_time > 0 else 0.0
        temp_c = self.temperature_c(end)
        dps = self._measured(mean, temp_c)
        raw = int(round(dps * gl.LSB_PER_DPS))
        raw = max(-32768, min(32767, raw))
        temp = gl.temp_c_to_raw(temp_c + c.temp_noise_c * noise())
        t_us = int(round((end - self.reset_at) * 1e6))
        sample = gl.GyroSample(self.seq % gl.SEQ_MODULO, t_us % gl.T_US_MODULO, raw, temp)
        out = b""
        if self.unframed is not None:
            self.unframed.append(sample)
        else:
            out = gl.format_line(sample)
            if self.line_filter is not None:
                out = self.line_filter(out)
        self.seq += 1
        self.lines_sent += 1
        self._next_sample += self.period
        if self._next_sample <= end:
            self._next_sample = end + self.period
        self._rate_int = 0.0
        self._int_time = 0.0
        return bytes(out)


__all__ = ["GyroEmulator"]
