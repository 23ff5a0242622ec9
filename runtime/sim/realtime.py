"""Pace a SimRobot to the wall clock in a thread (``robot-sim create`` / ``robot-sim gyro``).

Sim time advances in base ticks; before each tick the runner sleeps until the wall clock has
caught up with ``start + (sim_now - sim_start) / speed``.  If the computer falls behind, ticks
run back to back until it catches up (sim time never jumps, so physics stays the same).  Input
is read at the start of every tick, so a command takes effect within one tick (5 ms).
"""

from __future__ import annotations

import threading
import time


def run_realtime(
    robot,
    stop_event: threading.Event,
    speed: float = 1.0,
    tick_s: float | None = None,
) -> None:
    """Step ``robot`` in real time (``speed`` x wall clock) until ``stop_event`` is set."""
    tick = tick_s or robot.config.tick_s
    wall0 = time.monotonic()
    sim0 = robot.now
    while not stop_event.is_set():
        target = wall0 + (robot.now + tick - sim0) / speed
        delay = target - time.monotonic()
        if delay > 0:
            stop_event.wait(delay)
            if stop_event.is_set():
                break
        robot.step(tick)


def start_realtime(robot, speed: float = 1.0) -> tuple[threading.Thread, threading.Event]:
    """Start :func:`run_realtime` in a daemon thread; returns (thread, stop_event)."""
    stop = threading.Event()
    th = threading.Thread(
        target=run_realtime, args=(robot, stop, speed), name="robot-sim", daemon=True
    )
    th.start()
    return th, stop


__all__ = ["run_realtime", "start_realtime"]
