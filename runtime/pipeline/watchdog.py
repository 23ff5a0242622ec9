"""The sensor watchdog: no Create data for ``timeout_s`` of clock time -> motors stop (Drive 0).

``stale`` is true from the start until the first frame arrives (no data is no data), and again
from a trip until data flows again; ``tripped`` tells the executor that the motors were stopped
behind its back, so it re-sends its motion command once data is back.  The driver itself refuses
to drive without fresh data (:meth:`runtime.drivers.create.CreateDriver.drive`); the watchdog
is the second layer, and what the executor waits on.
"""

from __future__ import annotations

import asyncio

from runtime.clock import sleep_aligned
from runtime.messages import LogLine


class Watchdog:
    def __init__(self, create, clock, bus=None, timeout_s: float = 0.5, period_s: float = 0.1):
        self.create = create
        self.clock = clock
        self.bus = bus
        self.timeout_s = timeout_s
        self.period_s = period_s
        self.stale = True  # until the first valid frame
        self.tripped = False
        self.trips = 0
        self._seen = False

    def check(self) -> bool:
        age = self.clock.now() - self.create.last_frame_t
        if self.create.last_frame_t < 0 or age > self.timeout_s:
            if not self.stale:
                self.stale = True
                self.tripped = True
                self.trips += 1
                self.create.stop()
                if self.bus is not None:
                    self.bus.publish(
                        LogLine(
                            self.clock.now(),
                            "warn",
                            "watchdog",
                            f"no sensor data for {age:.2f} s: motors stopped",
                        )
                    )
        elif self.stale:
            self.stale = False
            text = "sensor data back" if self._seen else "sensor data flowing"
            self._seen = True
            if self.bus is not None:
                self.bus.publish(LogLine(self.clock.now(), "info", "watchdog", text))
        return self.stale

    async def run(self) -> None:
        while True:
            self.check()
            await sleep_aligned(self.clock, self.period_s)

    def supervise(self, checks=None) -> list[asyncio.Task]:
        """Start checking: on the event loop's next turn, then every ``period_s``.  On
        ``checks`` (:class:`runtime.periodic.PeriodicChecks`) of the same period the check is
        one of its callbacks; otherwise it gets its own task, which is returned.  The first
        check is scheduled, not run here, as the task's first step would run it: a caller that
        goes on in this turn (the executor's first motion, on a robot without a gyro) still
        finds the data stale, as it did with the task."""
        if checks is not None and checks.period_s == self.period_s:
            asyncio.get_running_loop().call_soon(self.check)
            checks.add(self.check)
            return []
        return [asyncio.ensure_future(self.run())]
