"""The gyro emulator's compiled tick is its Python sensor model, bit for bit, and a span of
ticks in one call (the fast engine's) is the same ticks one by one."""

import math

import numpy as np
import pytest

from runtime.protocols import gyro_line as gl
from runtime.sim.config import GyroConfig
from runtime.sim.gyro_emulator import GyroEmulator


class PythonGyro:
    """The emulator as it was written in Python before its tick was compiled (the reference):
    the same draws from the same generator, in the same order, with Python's arithmetic."""

    def __init__(self, config: GyroConfig, rng: np.random.Generator):
        self.c = config
        self.scale_err = float(rng.normal(0.0, config.scale_sigma)) if config.scale_sigma else 0.0
        self.bias_dps = (
            float(rng.normal(0.0, config.bias_sigma_dps)) if config.bias_sigma_dps else 0.0
        )
        self.rng = rng
        self.buf = rng.standard_normal(4096).tolist()
        self.i = 0
        self.period = 1.0 / config.rate_hz
        self.powered_at = 0.0
        self.reset_at = None
        self.booted = False
        self.seq = 0
        self.next_sample = 0.0
        self.rate_int = 0.0
        self.int_time = 0.0
        self.out = []

    def noise(self) -> float:
        if self.i >= len(self.buf):
            self.buf = self.rng.standard_normal(4096).tolist()
            self.i = 0
        self.i += 1
        return self.buf[self.i - 1]

    def reset(self, now):
        self.reset_at, self.booted, self.seq, self.rate_int, self.int_time = now, False, 0, 0.0, 0.0

    def tick(self, now, dt, rate):
        c = self.c
        if c.bias_walk_dps_per_sqrt_s:
            self.bias_dps += c.bias_walk_dps_per_sqrt_s * math.sqrt(dt) * self.noise()
        end = now + dt
        if self.reset_at is None:
            return
        if not self.booted:
            if end + 1e-9 < self.reset_at + c.boot_delay_s:
                return
            self.booted = True
            self.out.append("banner")
            self.next_sample = end + self.period
            self.rate_int = self.int_time = 0.0
            return
        self.rate_int += math.degrees(rate) * dt
        self.int_time += dt
        if end + 1e-9 < self.next_sample:
            return
        mean = self.rate_int / self.int_time if self.int_time > 0 else 0.0
        temp_c = c.temp_start_c + c.temp_rise_c * (
            1.0 - math.exp(-max(0.0, end - self.powered_at) / c.temp_tau_s)
        )
        dps = (
            mean * (1.0 + self.scale_err)
            + self.bias_dps
            + c.temp_coeff_dps_per_c * (temp_c - c.temp_start_c)
            + c.noise_dps * self.noise()
        )
        raw = max(-32768, min(32767, int(round(dps * gl.LSB_PER_DPS))))
        temp = gl.temp_c_to_raw(temp_c + c.temp_noise_c * self.noise())
        t_us = int(round((end - self.reset_at) * 1e6))
        self.out.append(gl.GyroSample(self.seq % gl.SEQ_MODULO, t_us % gl.T_US_MODULO, raw, temp))
        self.seq += 1
        self.next_sample += self.period
        if self.next_sample <= end:
            self.next_sample = end + self.period
        self.rate_int = self.int_time = 0.0


def _rate(t: float) -> float:
    """A yaw rate that turns both ways, fast and slow (rad/s)."""
    return 1.2 * math.sin(0.7 * t) + 0.3 * math.sin(5.3 * t)


def _banner_as_text(items):
    return ["banner" if isinstance(x, gl.Banner) else x for x in items]


def test_the_compiled_tick_is_the_python_model_bit_for_bit():
    cfg = GyroConfig()
    ref = PythonGyro(cfg, np.random.default_rng(11))
    emu = GyroEmulator(cfg, np.random.default_rng(11))
    emu.unframed = []
    ref.reset(0.2)
    emu.reset(0.2)
    t = 0.0
    dt = 0.005  # robot-run's base tick; 30 s: past the first block of 4096 normals
    for _ in range(6000):
        r = _rate(t)
        ref.tick(t, dt, r)
        emu.tick(t, dt, r)
        t += dt
    assert len(ref.out) > 2800  # 28.5 s of samples after the boot: past two refills
    assert _banner_as_text(emu.unframed) == ref.out
    assert emu.bias_dps == ref.bias_dps
    assert emu.seq == ref.seq


def _twins(seed: int, unframed=(True, True)) -> tuple[GyroEmulator, GyroEmulator]:
    """Two emulators of one seed, reset at 0 (``unframed``: which deliver parsed objects)."""
    out = []
    for parsed in unframed:
        emu = GyroEmulator(GyroConfig(), np.random.default_rng(seed))
        emu.unframed = [] if parsed else None
        emu.reset(0.0)
        out.append(emu)
    return out[0], out[1]


def test_a_span_is_its_ticks_one_by_one():
    one, span = _twins(5)
    t_us, sub = 0, 10_000
    # steps of 30 ms (the fast engine's), odd lengths, and one longer than an output array
    for h in [30_000] * 700 + [7_000, 45_000, 90_000, 1_000_000] + [30_000] * 400:
        r = _rate(t_us / 1e6)
        span.tick_span(t_us, h, sub, r)
        left, t = h, t_us
        while left > 0:
            s = min(sub, left)
            one.tick(t / 1e6, s / 1e6, r)
            t += s
            left -= s
        t_us += h
    assert len(one.unframed) > 3000
    assert span.unframed == one.unframed
    assert span.bias_dps == one.bias_dps


def test_printed_lines_are_the_unframed_samples():
    printed, parsed = _twins(2, unframed=(False, True))
    data = b"".join(printed.tick_span(t, 30_000, 10_000, 0.4) for t in range(0, 4_000_000, 30_000))
    for t in range(0, 4_000_000, 30_000):
        parsed.tick_span(t, 30_000, 10_000, 0.4)
    items = [x for kind, x in gl.LineReader().feed(data) if kind in ("sample", "banner")]
    assert items == parsed.unframed
    assert printed.lines_sent == parsed.lines_sent == len(parsed.unframed) - 1


def test_a_non_finite_rate_is_refused_as_the_python_model_refused_it():
    emu, _ = _twins(1)
    for k in range(200):  # boot and the first samples
        emu.tick(k * 0.01, 0.01, 0.1)
    with pytest.raises(ValueError, match="non-finite"):
        for k in range(200, 210):
            emu.tick(k * 0.01, 0.01, math.nan)
