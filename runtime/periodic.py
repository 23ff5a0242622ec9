"""Cheap periodic checks run from one task: the supervisors' shared 0.1 s grid.

The sensor watchdog, the gyro's link supervisor and the heading fallback each look at a flag
every 0.1 s of clock time, and almost always find nothing to do.  As three tasks they cost
three task wake-ups per period; in a fast-engine run the supervisors' wake-ups were about 15 %
of its time (measured by stretching their periods tenfold: 0.81 → 0.69 s a run).  As callbacks
of one task they cost one wake-up and three calls.

A check must return at once.  One that has to wait (a reconnect with its back-off) hands the
waiting to :meth:`PeriodicChecks.hold`: the coroutine runs as a task, and the check is skipped
while it runs *and at the instant it ends*, because a supervisor loop that awaited it would
take its next step a period later, not at once.  The checks run in the order they were added,
on the grid of :func:`runtime.clock.sleep_aligned`, as their own tasks did.  A check that raises
is logged and dropped, so a fault in one does not silence the others.
"""

from __future__ import annotations

import asyncio
import logging
from collections.abc import Callable, Coroutine

from runtime.clock import sleep_aligned

log = logging.getLogger(__name__)


class PeriodicChecks:
    def __init__(self, clock, period_s: float = 0.1) -> None:
        self.clock = clock
        self.period_s = float(period_s)
        self._checks: list[Callable[[], object]] = []
        self._holds: dict[Callable[[], object], asyncio.Task] = {}
        self._ended: dict[Callable[[], object], float] = {}  # when a check's hold ended

    def add(self, check: Callable[[], object]) -> None:
        """Run ``check()`` at every grid point from the next one on (once, however often it
        is added: a driver started again does not check twice)."""
        if check not in self._checks:
            self._checks.append(check)

    def discard(self, check: Callable[[], object]) -> None:
        if check in self._checks:
            self._checks.remove(check)

    def __len__(self) -> int:
        return len(self._checks)

    def hold(self, check: Callable[[], object], coro: Coroutine) -> asyncio.Task:
        """Run ``coro`` in a task of its own, and skip ``check`` while it runs and at the
        instant it ends (module doc).  The caller owns the task (to cancel it)."""
        task = asyncio.ensure_future(self._held(check, coro))
        self._holds[check] = task
        return task

    async def _held(self, check, coro):
        try:
            return await coro
        finally:
            # Noted here, not in a done-callback: a callback runs after the checks that are
            # already due at this instant, and the held one would run a period early.
            self._ended[check] = self.clock.now()

    def _is_held(self, check) -> bool:
        task = self._holds.get(check)
        if task is None:
            return False
        if not task.done():
            return True
        return abs(self.clock.now() - self._ended.get(check, -1.0)) < 1e-6

    async def run(self) -> None:
        """Run the checks every ``period_s`` until cancelled."""
        while True:
            await sleep_aligned(self.clock, self.period_s)
            for check in tuple(self._checks):
                if self._is_held(check):
                    continue
                try:
                    check()
                except Exception:  # noqa: BLE001 - one broken check must not stop the others
                    log.exception("periodic check %r failed; dropped", check)
                    self.discard(check)


__all__ = ["PeriodicChecks"]
