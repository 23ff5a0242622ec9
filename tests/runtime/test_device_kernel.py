"""The fast engine's compiled common tick against the emulators' Python, bit for bit.

Two :class:`FastRobot` of one seed take the same commands and steps; one makes its common ticks
with :mod:`runtime.simscore.device_kernel`, the other every tick in Python.  After every step
the world's and the Create's state, the noise positions and everything both emitted must be
equal.  The script drives into a wall (the kernel hands those ticks back), turns in place,
stops, lifts a wheel, pauses the stream, streams the wall sensor (which the kernel leaves to
Python), reboots the gyro, and runs past a block of the world's normals.
"""

import copy
import math
import random

import numpy as np
import pytest

from runtime.drivers.create import SENSOR_IDS
from runtime.protocols import create_oi as oi
from runtime.sim import gyro_emulator
from runtime.sim.default_world import corridor_site
from runtime.simscore import device_kernel as dk
from runtime.simscore.fast_robot import FastRobot

_WORLD = [
    "x", "y", "theta", "v_left", "v_right", "cmd_left", "cmd_right", "_slip_l", "_slip_r",
    "odometer", "speed", "enc_left", "enc_right", "yaw_rate", "blocked", "bump_left",
    "bump_right", "bump_count",
]  # fmt: skip
_CREATE = [
    "now", "distance_acc", "angle_acc", "_wait_dist", "_wait_angle", "charge_mah", "current_ma",
    "_next_stream",
]  # fmt: skip


def _gyro_future(g, n: int = 64) -> list:
    """The gyro's next ``n`` normals.  The kernel path tops up the gyro's buffer for a whole
    step at once, so its buffer position differs from the Python path's, not its sequence."""
    i = int(g._st[gyro_emulator._NOISE_I])
    rest = list(g._noise[i:])
    rng = copy.deepcopy(g._rng)
    while len(rest) < n:
        rest.extend(rng.standard_normal(gyro_emulator._NOISE_BLOCK))
    return rest[:n]


def _state(r: FastRobot) -> tuple:
    w, c = r.world, r.create
    st = r.gyro._st.tolist()
    del st[gyro_emulator._NOISE_I]
    return (
        tuple(getattr(w, a) for a in _WORLD),
        tuple(getattr(c, a) for a in _CREATE),
        w._noise.i,
        r._now_us,
        st,
        _gyro_future(r.gyro),
    )


def _script(seconds: float):
    """(time, action) pairs: the commands of a run that meets every kind of tick."""
    yield 0.0, ("bytes", oi.start() + oi.safe() + oi.stream(SENSOR_IDS))
    yield 1.0, ("bytes", oi.drive(300, oi.RADIUS_STRAIGHT))  # into the corridor's end wall
    yield 40.0, ("bytes", oi.drive(-200, oi.RADIUS_STRAIGHT))
    yield 45.0, ("bytes", oi.drive(150, 1))  # turn in place
    yield 50.0, ("bytes", oi.drive(0, oi.RADIUS_STRAIGHT))  # stopped: hubs at zero
    yield 52.0, ("lift", True)
    yield 53.0, ("lift", False)
    yield 53.5, ("bytes", oi.safe())  # a wheel drop put the OI in Passive
    yield 54.0, ("bytes", oi.drive(250, 800))  # an arc, to the side wall
    yield 60.0, ("bytes", oi.pause_resume_stream(False))
    yield 61.0, ("bytes", oi.pause_resume_stream(True))
    yield 62.0, ("bytes", oi.stream([7, 8, 19, 20, 27]))  # the wall sensor: Python ticks
    yield 64.0, ("bytes", oi.stream(SENSOR_IDS))
    yield 65.0, ("gyro_reset", None)
    yield 66.0, ("bytes", oi.drive(-250, oi.RADIUS_STRAIGHT))
    yield 75.0, ("bytes", oi.drive(200, -400))
    yield 90.0, ("bytes", oi.drive(300, oi.RADIUS_STRAIGHT))
    yield seconds, ("end", None)


def _pair(seed: int, physics_dt: float = 0.03):
    site = corridor_site(length_m=8.0, width_m=1.5)
    made = []
    for compiled in (True, False):
        r = FastRobot(site, None, seed=seed, physics_dt=physics_dt, compiled=compiled)
        r.create_serial.open()
        r.gyro_serial.open()
        made.append(r)
    return made


@pytest.mark.parametrize(("seed", "physics_dt"), [(0, 0.03), (7, 0.03), (3, 0.2)])
def test_compiled_ticks_are_the_python_ticks_bit_for_bit(seed, physics_dt):
    fast, ref = _pair(seed, physics_dt)
    steps = random.Random(seed)
    kernel_ticks = []
    original = fast._common_ticks

    def counted(n, last):
        done = original(n, last)
        kernel_ticks.append(done)
        return done

    fast._common_ticks = counted
    first_block = fast.world._noise.arr
    out_fast, out_ref = [], []
    t = 0.0
    for at, (kind, arg) in _script(180.0):
        while t < at:
            # the pump's steps: one to three ticks, now and then a part of one
            dt = physics_dt * steps.choice([1, 2, 3, 1, 1.57])
            for r, out in ((fast, out_fast), (ref, out_ref)):
                r.step(dt)
                out.extend(r.create.unframed)
                out.extend(r.gyro.unframed)
                r.create.unframed.clear()
                r.gyro.unframed.clear()
            t += dt
            assert _state(fast) == _state(ref), f"differ at t={t:.3f}"
        for r in (fast, ref):
            if kind == "bytes":
                r.create_serial.write(arg)
            elif kind == "lift":
                r.world.set_wheel_drop(left=arg)
            elif kind == "gyro_reset":
                r.gyro_serial.open()  # DTR: the Nano reboots, a banner comes
    assert out_fast == out_ref
    n_ticks = fast._now_us // fast._tick_us
    made = sum(kernel_ticks)
    assert made > n_ticks / 5 and n_ticks - made > n_ticks / 5  # both ways, many times over
    assert fast.world.bump_count == ref.world.bump_count > 0  # the wall was met
    if physics_dt == 0.03:  # 6000 ticks: past a block of the world's normals
        assert fast.world._noise.arr is not first_block
    banners = [i for i in out_fast if not isinstance(i, (dict, tuple))]
    assert len(banners) == 2  # boot and reboot


def test_the_floor_division_is_cpythons():
    rng = np.random.default_rng(3)
    values = list(rng.normal(0.0, 30.0, 4000)) + [
        0.0,
        -0.0,
        1e-300,
        -1e-300,
        0.3,
        -0.3,
        2.9999999999999996,
        -2.9999999999999996,
        1.0 - 2.0**-53,
    ]
    for wx in (0.05, 0.1, 0.25, 0.3, 1.0, 1.0 / 3.0):
        for vx in values:
            got = dk._py_floordiv(float(vx), wx)
            want = float(vx) // wx
            assert got == want and math.copysign(1.0, got) == math.copysign(1.0, want), (vx, wx)


def test_a_tick_longer_than_the_gyros_output_rows_stays_in_python():
    """The kernel writes the gyro's rows into its 64-row array: ticks of more than 64 gyro
    periods never go through it (0.7 s at 100 Hz), and 0.2 s ticks go three at a time."""
    site = corridor_site()
    assert FastRobot(site, None, physics_dt=0.7)._kernel_ticks == 0
    assert FastRobot(site, None, physics_dt=0.2)._kernel_ticks == 3
    assert FastRobot(site, None, physics_dt=0.03, compiled=False)._kernel_ticks == 0
