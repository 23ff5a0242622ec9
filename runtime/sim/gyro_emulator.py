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

from plumbing.kernel_cache import njit
from runtime.protocols import gyro_line as gl
from runtime.sim.config import GyroConfig

# The emulator's state, one float64 array shared with the compiled tick (indices below).  The
# tick is compiled because it runs once per sample period for a whole run: 37 000 times in a
# fast-engine run, where in Python it was 15 % of the run (py-spy).  It is the same model
# either way; the arithmetic is Python's, in Python's order (libm's exp, round half to even),
# so a run is bit for bit the one the Python tick made.
_BIAS, _WALK_DT, _WALK_STEP, _RATE_INT, _INT_TIME, _NEXT, _RESET_AT, _POWERED_AT = range(8)
_SEQ, _SENT, _PHASE, _NOISE_I = range(8, 12)
_NOT_RESET, _BOOTING, _BOOTED = 0.0, 1.0, 2.0
_BANNER = -1  # an output row's seq when the row is the boot banner
_NOISE_BLOCK = 4096  # standard normals drawn from the generator at a time
MAX_ROWS = 64  # output rows per call: a tick emits at most one row, a span one per sub-tick


@njit(cache=True)
def _tick1(now, dt, rate_rad_s, st, k, noise, out, n_out):
    """One tick of :meth:`GyroEmulator.tick` (``k``: the config's and the protocol's
    constants, :meth:`GyroEmulator._constants`, passed in rather than read as globals, which
    numba would freeze into its cache); appends its output row to ``out`` and returns the new
    row count.  Draws its normals from ``noise`` at ``st[_NOISE_I]``.  The moduli are ints of
    :mod:`runtime.protocols.gyro_line`'s wire format, fixed by the protocol."""
    walk, boot_delay, period, scale_err = k[0], k[1], k[2], k[3]
    coeff, start_c, rise_c, tau, noise_dps, temp_noise = k[4], k[5], k[6], k[7], k[8], k[9]
    lsb_per_dps, temp_offset, temp_ref, temp_lsb_per_c = k[10], k[11], k[12], k[13]
    i = int(st[_NOISE_I])
    if walk != 0.0:
        if dt != st[_WALK_DT]:
            st[_WALK_DT] = dt
            st[_WALK_STEP] = walk * math.sqrt(dt)
        st[_BIAS] += st[_WALK_STEP] * noise[i]
        i += 1
    st[_NOISE_I] = i
    end = now + dt
    if st[_PHASE] == _NOT_RESET:
        return n_out
    if st[_PHASE] == _BOOTING:
        if end + 1e-9 < st[_RESET_AT] + boot_delay:
            return n_out
        st[_PHASE] = _BOOTED
        out[n_out, 0] = _BANNER
        st[_NEXT] = end + period
        st[_RATE_INT] = 0.0
        st[_INT_TIME] = 0.0
        return n_out + 1
    st[_RATE_INT] += math.degrees(rate_rad_s) * dt
    st[_INT_TIME] += dt
    if end + 1e-9 < st[_NEXT]:
        return n_out
    mean = st[_RATE_INT] / st[_INT_TIME] if st[_INT_TIME] > 0 else 0.0
    temp_c = start_c + rise_c * (1.0 - math.exp(-max(0.0, end - st[_POWERED_AT]) / tau))
    dps = mean * (1.0 + scale_err) + st[_BIAS] + coeff * (temp_c - start_c) + noise_dps * noise[i]
    temp_in = temp_c + temp_noise * noise[i + 1]
    scaled = dps * lsb_per_dps
    temp_lsb = temp_offset + (temp_in - temp_ref) * temp_lsb_per_c  # gl.temp_c_to_raw
    if not (math.isfinite(scaled) and math.isfinite(temp_lsb)):
        # Python's int(round(...)) refused these; a broken physics state must not pass as a
        # saturated reading
        raise ValueError("gyro emulator: a non-finite rate or temperature")
    raw = max(-32768, min(32767, int(round(scaled))))
    temp = int(round(temp_lsb))
    st[_NOISE_I] = i + 2
    t_us = int(round((end - st[_RESET_AT]) * 1e6))
    out[n_out, 0] = int(st[_SEQ]) % gl.SEQ_MODULO
    out[n_out, 1] = t_us % gl.T_US_MODULO
    out[n_out, 2] = raw
    out[n_out, 3] = temp
    st[_SEQ] += 1.0
    st[_SENT] += 1.0
    st[_NEXT] += period
    if st[_NEXT] <= end:
        st[_NEXT] = end + period
    st[_RATE_INT] = 0.0
    st[_INT_TIME] = 0.0
    return n_out + 1


@njit(cache=True)
def _tick_kernel(now, dt, rate_rad_s, st, k, noise, out):
    return _tick1(now, dt, rate_rad_s, st, k, noise, out, 0)


@njit(cache=True)
def _ticks_kernel(t_us, tick_us, n_ticks, last_us, sub_us, rates, st, k, noise, out):
    """Sub-ticks of ``sub_us`` (the last of each tick shorter) over ``n_ticks`` physics ticks
    from ``t_us`` (``tick_us`` each, the last ``last_us``), tick j at the yaw rate ``rates[j]``:
    what the fast engine's physics ticks ask (one call instead of one per sample)."""
    n = 0
    for j in range(n_ticks):
        h = last_us if j == n_ticks - 1 else tick_us
        left = h
        t = t_us
        while left > 0:
            s = min(sub_us, left)
            n = _tick1(t / 1e6, s / 1e6, rates[j], st, k, noise, out, n)
            t += s
            left -= s
        t_us += h
    return n


class GyroEmulator:
    def __init__(self, config: GyroConfig, rng: np.random.Generator):
        self.config = config
        self.scale_err = float(rng.normal(0.0, config.scale_sigma)) if config.scale_sigma else 0.0
        bias = float(rng.normal(0.0, config.bias_sigma_dps)) if config.bias_sigma_dps else 0.0
        self._rng = rng
        self._noise = rng.standard_normal(_NOISE_BLOCK)
        self._st = np.zeros(12)
        self._st[_BIAS] = bias
        self._st[_WALK_DT] = -1.0
        self._k = self._constants()
        self._out = np.zeros((MAX_ROWS, 4), dtype=np.int64)
        self.line_filter = None  # fault injection hook: bytes -> bytes
        # Unframed delivery (the fast engine): a list that receives the banner and samples as
        # parsed objects (gl.Banner, gl.GyroSample) instead of the printed lines.  The sensor
        # model, the sample timing and the quantisation are the same either way.
        self.unframed: list | None = None
        self._banner = gl.parse_banner(gl.banner_lines(config.rate_hz)[0].strip())

    def _constants(self) -> np.ndarray:
        c = self.config
        return np.array(
            [c.bias_walk_dps_per_sqrt_s, c.boot_delay_s, 1.0 / c.rate_hz, self.scale_err,
             c.temp_coeff_dps_per_c, c.temp_start_c, c.temp_rise_c, c.temp_tau_s, c.noise_dps,
             c.temp_noise_c, gl.LSB_PER_DPS, gl.TEMP_OFFSET_LSB, gl.TEMP_REF_C,
             gl.TEMP_LSB_PER_C], dtype=np.float64,
        )  # fmt: skip

    # -- the state, by name (tests, diagnostics) ---------------------------------------------
    @property
    def bias_dps(self) -> float:
        return float(self._st[_BIAS])

    @property
    def seq(self) -> int:
        return int(self._st[_SEQ])

    @property
    def lines_sent(self) -> int:
        return int(self._st[_SENT])

    @property
    def booted(self) -> bool:
        return self._st[_PHASE] == _BOOTED

    @property
    def reset_at(self) -> float | None:
        """Sim time of the last DTR reset; None: not reset yet (the port was never opened)."""
        return None if self._st[_PHASE] == _NOT_RESET else float(self._st[_RESET_AT])

    @property
    def powered_at(self) -> float:
        """Sim time of power-up (the temperature model)."""
        return float(self._st[_POWERED_AT])

    def reset(self, now: float) -> None:
        """DTR reset: reboot the Nano (the ITG-3200 keeps its state -- it is not reset)."""
        st = self._st
        st[_RESET_AT] = now
        st[_PHASE] = _BOOTING
        st[_SEQ] = 0.0
        st[_RATE_INT] = 0.0
        st[_INT_TIME] = 0.0

    def power_cycle(self, now: float) -> None:
        """USB unplugged and plugged back: the whole board (gyro included) restarts."""
        self._st[_POWERED_AT] = now
        self._st[_PHASE] = _NOT_RESET

    def _draws(self, n: int) -> None:
        """At least ``n`` normals left in the buffer.  A refill keeps the unread ones and
        appends a fresh block: the normals come in the generator's order either way."""
        i = int(self._st[_NOISE_I])
        if i + n > self._noise.shape[0]:
            self._noise = np.concatenate([self._noise[i:], self._rng.standard_normal(_NOISE_BLOCK)])
            self._st[_NOISE_I] = 0.0

    def tick(self, now: float, dt: float, true_rate_rad_s: float) -> bytes:
        """Advance ``dt`` ending at ``now + dt``; return the bytes printed meanwhile."""
        self._draws(3)
        n = _tick_kernel(now, dt, true_rate_rad_s, self._st, self._k, self._noise, self._out)
        return self.emit(n)

    def tick_span(self, t_us: int, h_us: int, sub_us: int, true_rate_rad_s: float) -> bytes:
        """:meth:`tick` over ``h_us`` microseconds from ``t_us`` in ticks of ``sub_us`` (the
        last one shorter), the yaw rate held: the fast engine's physics step in one call."""
        n_sub = -(-int(h_us) // int(sub_us))
        if n_sub > MAX_ROWS:  # more than one output array's worth: in pieces
            out = b""
            step = MAX_ROWS * int(sub_us)
            for off in range(0, int(h_us), step):
                out += self.tick_span(t_us + off, min(step, h_us - off), sub_us, true_rate_rad_s)
            return out
        self._reserve(n_sub)
        n = _ticks_kernel(
            int(t_us), int(h_us), 1, int(h_us), int(sub_us), np.array([true_rate_rad_s]),
            self._st, self._k, self._noise, self._out,
        )  # fmt: skip
        return self.emit(n)

    def kernel_arrays(
        self, tick_us: int, n_ticks: int, sub_us: int
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(state, constants, normals, output rows) for a compiled caller that runs this
        emulator's tick kernel (``_ticks_kernel``) over up to ``n_ticks`` ticks of ``tick_us``
        itself: the fast engine's devices in one call (:mod:`runtime.simscore.device_kernel`).
        The normals hold enough for all of them; the rows it writes are then :meth:`emit`'s.
        Its refill may come a call earlier than the ticks' own would, and the normals are
        drawn in the same order either way (:meth:`_draws`)."""
        self._reserve(n_ticks * -(-int(tick_us) // int(sub_us)))
        return self._st, self._k, self._noise, self._out

    def emit(self, n: int) -> bytes:
        """The first ``n`` output rows, as parsed objects (unframed) or as the printed bytes."""
        return self._emit(n) if n else b""

    def _reserve(self, n_sub: int) -> None:
        """Room for ``n_sub`` sample periods in one call: the output rows, and the normals."""
        if n_sub > MAX_ROWS:
            raise ValueError(f"{n_sub} gyro periods in one call, more than {MAX_ROWS}")
        self._draws(3 * n_sub)

    def _emit(self, n: int) -> bytes:
        """The kernel's output rows as parsed objects (unframed) or as the printed bytes."""
        rows = self._out[:n].tolist()
        sink = self.unframed
        out = b""
        for seq, t_us, raw, temp in rows:
            if seq == _BANNER:
                if sink is not None:
                    sink.append(self._banner)
                else:
                    out += b"".join(gl.banner_lines(self.config.rate_hz))
                continue
            sample = gl.GyroSample(seq, t_us, raw, temp)
            if sink is not None:
                sink.append(sample)
                continue
            line = gl.format_line(sample)
            if self.line_filter is not None:
                line = self.line_filter(line)
            out += line
        return out


__all__ = ["GyroEmulator"]
