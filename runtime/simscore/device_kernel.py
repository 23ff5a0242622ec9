"""The fast engine's common physics ticks, compiled: the world and the Create in one call.

A fast-engine run makes 12 000 physics ticks, and in each the world, the Create emulator and
the gyro emulator ran their Python: about 40 % of a run (measured by replaying a run's device
output to the same drivers, which made the same run at 0.32 against 0.54 s of CPU).  Most ticks
are the same few lines: the robot on open floor, no command to parse, a stream frame due.
:func:`common_ticks` makes those ticks in one call, for all the ticks of a pump step, and
stops at the first tick that is not one of them (near a wall, a command arrived, a wheel
command changed, ...); :class:`runtime.simscore.fast_robot.FastRobot` makes that tick and the
rest with the emulators' Python, which stays the model (``robot-run`` runs it, and so does
every tick this kernel refuses).  The gyro's samples over the same ticks come from the gyro
emulator's own compiled tick, at the yaw rates this kernel hands back, in the same call
(:func:`common_ticks_and_gyro`).

The arithmetic is the Python's, line for line and in its order (libm's ``sin``/``cos``/``sqrt``,
CPython's float floor division, round half to even), so a run is bit for bit the one the
Python makes; ``tests/runtime/test_device_kernel.py`` replays routes through both, along walls
and through stops, and compares every tick's state.

The state crosses in one float64 array (``S_*`` indices), the constants in another (``K_*``).
"""

from __future__ import annotations

import math

import numpy as np

from plumbing.kernel_cache import njit
from runtime.sim.gyro_emulator import _ticks_kernel as _gyro_ticks

# state: world
S_X, S_Y, S_THETA, S_VL, S_VR, S_CMD_L, S_CMD_R, S_SLIP_L, S_SLIP_R = range(9)
S_ODO, S_SPEED, S_ENC_L, S_ENC_R, S_YAW_RATE = range(9, 14)
# state: Create
S_NOW, S_DIST, S_ANGLE, S_WAIT_D, S_WAIT_A, S_CHARGE, S_CURRENT, S_NEXT = range(14, 22)
S_NOISE_I = 22  # the world's next normal in its block
S_BLOCKED = 23  # World.blocked (a stop, where the wheels do not turn, keeps it)
N_STATE = 24

# constants: world
K_ACCEL, K_SLIP_SIGMA, K_SLIP_L, K_LEFT, K_RIGHT, K_BASE, K_SPIN = range(7)
K_OX, K_OY, K_RES, K_ROWS, K_COLS, K_SLACK, K_TOUCH, K_BUMP_REACH = range(7, 15)
# constants: Create
K_DEG_PER_MM, K_IDLE_MA, K_DRIVE_MA, K_V_EMPTY, K_V_FULL, K_CAPACITY = range(15, 21)
K_PERIOD, K_STREAMING, K_CONSUME_D, K_CONSUME_A, K_KEEP_D, K_KEEP_A = range(21, 27)
N_CONST = 27

# a frame row: its time, then packets 19, 20, 22, 23, 25 (the ones that change in a tick)
F_NOW, F_DIST, F_ANGLE, F_VOLTAGE, F_CURRENT, F_CHARGE = range(6)
N_FRAME = 6


@njit(cache=True, inline="always")
def _py_floordiv(vx, wx):
    """CPython's ``vx // wx`` for floats (``_float_div_mod`` of Objects/floatobject.c): the
    modulo first, so a quotient that rounds up to an integer is not floored past it."""
    mod = np.fmod(vx, wx)  # exact in any correct implementation
    div = (vx - mod) / wx
    if mod and (wx < 0) != (mod < 0):
        div -= 1.0
    if div:
        floordiv = math.floor(div)
        if div - floordiv > 0.5:
            floordiv += 1.0
    else:
        floordiv = math.copysign(0.0, vx / wx)
    return floordiv


@njit(cache=True, inline="always")
def _clearance_lb(clear, k, x, y):
    """:meth:`runtime.sim.world.World.clearance_lower_bound`."""
    r = int(_py_floordiv(y - k[K_OY], k[K_RES]))
    c = int(_py_floordiv(x - k[K_OX], k[K_RES]))
    if not (0 <= r < k[K_ROWS] and 0 <= c < k[K_COLS]):
        return -1.0
    return clear[r, c] - k[K_SLACK]


@njit(cache=True, inline="always")
def _report(acc, consume, keep):
    """:meth:`runtime.sim.create_emulator.CreateEmulator._report`: (value, accumulator after)."""
    val = int(acc)
    if val > 32767:
        val = 32767
    elif val < -32768:
        val = -32768
    if consume:
        rest = acc - val if keep and -32768 < val < 32767 else 0.0
        return val, rest
    return val, acc


@njit(cache=True)
def common_ticks(t_us, tick_us, n_ticks, last_us, s, k, clear, noise, frames, rates):
    """Make ``n_ticks`` ticks from ``t_us`` (``tick_us`` each, the last ``last_us``) while they
    are common ones.

    Returns ``(done, n_frames)``: the ticks made and the stream frames they produced (rows of
    ``frames``); ``rates[j]`` is tick j's true yaw rate, for the gyro
    (:func:`common_ticks_and_gyro`).  State is
    committed tick by tick, so a refused tick leaves the state as the previous one left it.

    Only functions of this file are called: the world's and the Create's arithmetic, copied
    here from their Python, and nothing else."""
    n_frames = 0
    done = 0
    ni = int(s[S_NOISE_I])
    slip = k[K_SLIP_SIGMA] != 0.0
    for j in range(n_ticks):
        h = last_us if j == n_ticks - 1 else tick_us
        now = t_us / 1e6
        dt = h / 1e6
        # --- World.step, open floor
        a = k[K_ACCEL] * dt
        vl = s[S_VL] + max(-a, min(a, s[S_CMD_L] - s[S_VL]))
        vr = s[S_VR] + max(-a, min(a, s[S_CMD_R] - s[S_VR]))
        hub_l = vl * dt
        hub_r = vr * dt
        x = s[S_X]
        y = s[S_Y]
        theta = s[S_THETA]
        slip_l = s[S_SLIP_L]
        slip_r = s[S_SLIP_R]
        odo = s[S_ODO]
        moving = not (hub_l == 0.0 and hub_r == 0.0)
        if moving:
            if slip:
                if ni + 2 > noise.shape[0]:
                    break  # the world's normals run out: its Python draws the next block
                sig = k[K_SLIP_SIGMA]
                corr = k[K_SLIP_L]
                al = abs(hub_l) / corr
                ar = abs(hub_r) / corr
                slip_l = slip_l + (-al * slip_l + sig * math.sqrt(2.0 * al) * noise[ni])
                slip_r = slip_r + (-ar * slip_r + sig * math.sqrt(2.0 * ar) * noise[ni + 1])
            g_l = hub_l * (k[K_LEFT] + slip_l)
            g_r = hub_r * (k[K_RIGHT] + slip_r)
            ds = 0.5 * (g_l + g_r)
            dth = (g_r - g_l) / k[K_BASE]
            if ds != 0.0:
                mid = theta + 0.5 * dth
                nx = x + ds * math.cos(mid)
                ny = y + ds * math.sin(mid)
                if not _clearance_lb(clear, k, nx, ny) > k[K_TOUCH]:
                    break  # near a wall: collision and bumpers in Python
                odo = odo + abs(ds) * 1.0
                speed = ds * 1.0 / dt
                x = nx
                y = ny
            else:
                speed = 0.0
                # the bumpers are looked at where the robot stands
                if not _clearance_lb(clear, k, x, y) > k[K_BUMP_REACH]:
                    break
            theta = theta + dth
            spin = 1.0 + (1.0 - 1.0) * k[K_SPIN]
            enc_l = hub_l * spin
            enc_r = hub_r * spin
            yaw_rate = dth / dt
        else:
            if not _clearance_lb(clear, k, x, y) > k[K_BUMP_REACH]:
                break
            enc_l = 0.0
            enc_r = 0.0
            yaw_rate = 0.0
            speed = 0.0
        # --- the tick is a common one: commit the world
        if moving and slip:
            ni += 2
        s[S_VL] = vl
        s[S_VR] = vr
        s[S_SLIP_L] = slip_l
        s[S_SLIP_R] = slip_r
        s[S_X] = x
        s[S_Y] = y
        s[S_THETA] = theta
        s[S_ODO] = odo
        s[S_SPEED] = speed
        s[S_ENC_L] = enc_l
        s[S_ENC_R] = enc_r
        s[S_YAW_RATE] = yaw_rate
        if moving:
            s[S_BLOCKED] = 0.0
        # --- CreateEmulator.tick, after the world
        dl_mm = enc_l * 1000.0
        dr_mm = enc_r * 1000.0
        dd = 0.5 * (dl_mm + dr_mm)
        da = (dr_mm - dl_mm) * k[K_DEG_PER_MM]
        s[S_DIST] += dd
        s[S_ANGLE] += da
        s[S_WAIT_D] += dd
        s[S_WAIT_A] += da
        wheel_speed = 0.5 * (abs(vl) + abs(vr))
        current = -(k[K_IDLE_MA] + k[K_DRIVE_MA] * wheel_speed)
        s[S_CURRENT] = current
        s[S_CHARGE] = max(0.0, s[S_CHARGE] + current * dt / 3600.0)
        t_end = now + dt
        s[S_NOW] = t_end
        nxt = s[S_NEXT]
        if k[K_STREAMING] != 0.0 and (math.isnan(nxt) or t_end + 1e-9 >= nxt):
            frac = s[S_CHARGE] / k[K_CAPACITY]
            voltage = k[K_V_EMPTY] + frac * (k[K_V_FULL] - k[K_V_EMPTY])
            voltage += 0.25 * current
            dist, s[S_DIST] = _report(s[S_DIST], k[K_CONSUME_D] != 0.0, k[K_KEEP_D] != 0.0)
            ang, s[S_ANGLE] = _report(s[S_ANGLE], k[K_CONSUME_A] != 0.0, k[K_KEEP_A] != 0.0)
            frames[n_frames, F_NOW] = t_end
            frames[n_frames, F_DIST] = dist
            frames[n_frames, F_ANGLE] = ang
            frames[n_frames, F_VOLTAGE] = round(voltage)
            frames[n_frames, F_CURRENT] = round(current)
            frames[n_frames, F_CHARGE] = int(s[S_CHARGE])
            n_frames += 1
            period = k[K_PERIOD]
            nxt = t_end + period if math.isnan(nxt) else nxt + period
            if nxt < t_end:
                nxt = t_end + period
            s[S_NEXT] = nxt
        rates[j] = yaw_rate
        t_us += h
        done += 1
    s[S_NOISE_I] = ni
    return done, n_frames


@njit(cache=True)
def common_ticks_and_gyro(
    t_us, tick_us, n_ticks, last_us, s, k, clear, noise, frames, rates, sub_us, gst, gk,
    gnoise, gout,
):  # fmt: skip
    """:func:`common_ticks`, then the gyro emulator's compiled tick over the ticks made, at
    their yaw rates (``runtime.sim.gyro_emulator._ticks_kernel``, with its state ``gst`` and
    output ``gout``): one call for a pump step's devices instead of two.
    Returns ``(done, n_frames, n_gyro_rows)``.  The gyro's noise block must hold the normals
    of ``n_ticks`` ticks (:meth:`GyroEmulator.kernel_arrays`).

    The gyro kernel is another file's; :mod:`plumbing.kernel_cache` recompiles this one when
    that file changes (numba's own cache would not)."""
    done, n_frames = common_ticks(
        t_us, tick_us, n_ticks, last_us, s, k, clear, noise, frames, rates
    )
    if done == 0:
        return 0, 0, 0
    end = last_us if done == n_ticks else tick_us
    n = _gyro_ticks(t_us, tick_us, done, end, sub_us, rates, gst, gk, gnoise, gout)
    return done, n_frames, n


__all__ = ["N_CONST", "N_FRAME", "N_STATE", "common_ticks", "common_ticks_and_gyro"]
