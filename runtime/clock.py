"""The run's clock: wall time on hardware, virtual time in the simulator.

Every piece of runtime timing (control-loop sleeps, the sensor watchdog, reconnect back-off,
observation pauses, timeouts) goes through a :class:`Clock`, never through ``time`` or
``asyncio.sleep`` directly.  On hardware that is :class:`WallClock`.  In the simulator it is
:class:`SimClock`, whose time moves only when the lock-step pump (:mod:`runtime.lockstep`)
advances it, so a simulated run is deterministic and runs as fast as the CPU allows.

Both clocks start near 0 at the start of the run (message timestamps are seconds on this clock).
"""

from __future__ import annotations

import asyncio
import heapq
import itertools
import time
from typing import Protocol


class Clock(Protocol):
    def now(self) -> float: ...

    async def sleep(self, dt: float) -> None: ...


class WallClock:
    """Monotonic wall time, zeroed at construction."""

    simulated = False

    def __init__(self) -> None:
        self._t0 = time.monotonic()

    def now(self) -> float:
        return time.monotonic() - self._t0

    async def sleep(self, dt: float) -> None:
        await asyncio.sleep(max(0.0, float(dt)))

    async def wait_for(self, aw, timeout: float):
        return await asyncio.wait_for(aw, timeout)


class SimClock:
    """Virtual time.  ``sleep`` parks the caller until the pump has advanced past its wake time.

    The pump first moves the time (:meth:`set_time`), lets the drivers read what the simulator
    emitted during the tick, and only then wakes the sleepers that are due (:meth:`wake_due`), in
    (wake time, call order) order, so what a woken task sees never depends on OS scheduling.
    """

    simulated = True

    def __init__(self, t0: float = 0.0) -> None:
        self._t = float(t0)
        self._heap: list[tuple[float, int, asyncio.Future]] = []
        self._seq = itertools.count()

    def now(self) -> float:
        return self._t

    async def sleep(self, dt: float) -> None:
        dt = float(dt)
        if dt <= 0.0:
            await asyncio.sleep(0)
            return
        fut = asyncio.get_running_loop().create_future()
        # Rounded to the nanosecond so repeated float sums cannot reorder equal wake times.
        heapq.heappush(self._heap, (round(self._t + dt, 9), next(self._seq), fut))
        await fut

    async def wait_for(self, aw, timeout: float):
        """``asyncio.wait_for`` on clock time (returns the result or raises TimeoutError)."""
        task = asyncio.ensure_future(aw)
        timer = asyncio.ensure_future(self.sleep(timeout))
        done, _ = await asyncio.wait({task, timer}, return_when=asyncio.FIRST_COMPLETED)
        if task in done:
            timer.cancel()
            return task.result()
        task.cancel()
        raise TimeoutError

    # -- driven by the pump ------------------------------------------------------------------
    def set_time(self, t: float) -> None:
        self._t = round(float(t), 9)

    def advance(self, dt: float) -> int:
        self.set_time(self._t + dt)
        return self.wake_due()

    def next_wake(self) -> float | None:
        self._drop_cancelled()
        return self._heap[0][0] if self._heap else None

    def wake_due(self) -> int:
        """Resolve every sleeper whose wake time has come; returns how many woke."""
        n = 0
        while self._heap and self._heap[0][0] <= self._t + 1e-12:
            _, _, fut = heapq.heappop(self._heap)
            if not fut.done():
                fut.set_result(None)
                n += 1
        return n

    def sleepers(self) -> int:
        self._drop_cancelled()
        return len(self._heap)

    def _drop_cancelled(self) -> None:
        while self._heap and self._heap[0][2].done():
            heapq.heappop(self._heap)


async def sleep_aligned(clock, period: float) -> None:
    """Sleep to the next multiple of ``period`` on ``clock``.

    Periodic tasks (watchdog, link checks, control loops) wake on a shared grid this way, so in
    simulation their wake-ups coincide and the pump steps once for all of them, not once each.
    """
    now = clock.now()
    rest = period - (now % period)
    if rest < 1e-6:
        rest += period
    await clock.sleep(rest)
