"""The supervisors' shared periodic checks, and the fast engine's event loop that does not poll."""

import asyncio
import threading

import pytest

from runtime.clock import SimClock
from runtime.periodic import PeriodicChecks
from runtime.simscore.event_loop import NoPollSelector, new_event_loop


async def _advance(clock: SimClock, until: float, step: float = 0.01) -> None:
    while clock.now() < until - 1e-9:
        clock.advance(step)
        for _ in range(5):  # let the woken tasks run
            await asyncio.sleep(0)


def test_checks_run_in_order_on_the_grid_and_a_broken_one_is_dropped():
    seen = []

    async def main():
        clock = SimClock()
        checks = PeriodicChecks(clock, 0.1)
        checks.add(lambda: seen.append(("a", round(clock.now(), 3))))

        def broken():
            seen.append(("broken", round(clock.now(), 3)))
            raise RuntimeError("boom")

        checks.add(broken)
        checks.add(lambda: seen.append(("c", round(clock.now(), 3))))
        task = asyncio.ensure_future(checks.run())
        await _advance(clock, 0.35)
        task.cancel()
        return len(checks)

    left = asyncio.run(main())
    assert seen == [
        ("a", 0.1), ("broken", 0.1), ("c", 0.1),
        ("a", 0.2), ("c", 0.2),
        ("a", 0.3), ("c", 0.3),
    ]  # fmt: skip
    assert left == 2


def test_the_watchdog_joins_checks_of_its_period_and_keeps_a_task_otherwise():
    from runtime.pipeline.watchdog import Watchdog

    class Create:
        last_frame_t = -1.0
        stops = 0

        def stop(self):
            self.stops += 1

    async def main():
        clock = SimClock()
        checks = PeriodicChecks(clock, 0.1)
        same = Watchdog(Create(), clock, period_s=0.1)
        other = Watchdog(Create(), clock, period_s=0.05)
        tasks = same.supervise(checks) + other.supervise(checks)
        n = len(checks)
        for t in tasks:
            t.cancel()
        return n, len(tasks)

    assert asyncio.run(main()) == (1, 1)


def test_no_poll_selector_skips_zero_timeout_polls_but_waits_and_wakes():
    calls = []

    class Spy(NoPollSelector):
        def __init__(self):
            super().__init__()
            inner = self._inner.select

            def select(timeout=None):
                calls.append(timeout)
                return inner(timeout)

            self._inner.select = select

    sel = Spy()
    assert sel.select(0) == [] and calls == []
    sel.close()

    loop = new_event_loop()
    try:
        done = loop.create_future()
        # a wake-up from another thread reaches a loop that is waiting in its selector
        threading.Timer(0.05, lambda: loop.call_soon_threadsafe(done.set_result, 7)).start()
        assert loop.run_until_complete(asyncio.wait_for(done, 5.0)) == 7
    finally:
        loop.close()


def test_a_check_added_twice_runs_once():
    async def main():
        clock = SimClock()
        checks = PeriodicChecks(clock, 0.1)
        seen = []

        def check():
            seen.append(clock.now())

        checks.add(check)
        checks.add(check)
        task = asyncio.ensure_future(checks.run())
        await _advance(clock, 0.15)
        task.cancel()
        return len(checks), len(seen)

    assert asyncio.run(main()) == (1, 1)


def test_the_watchdogs_first_check_waits_for_the_loops_next_turn_as_its_task_did():
    # A robot without a gyro starts its first motion in the same turn: it must still find the
    # data stale there, as it did when the watchdog's task made the first check.
    from runtime.pipeline.watchdog import Watchdog

    class Create:
        last_frame_t = 0.0  # a fresh frame

        def stop(self):
            pass

    async def main():
        clock = SimClock()
        checks = PeriodicChecks(clock, 0.1)
        wd = Watchdog(Create(), clock, period_s=0.1)
        wd.supervise(checks)
        before = wd.stale
        await asyncio.sleep(0)
        return before, wd.stale

    assert asyncio.run(main()) == (True, False)


@pytest.mark.parametrize(
    ("wait_s", "runs_again_at"),
    [(0.25, 0.4), (0.2, 0.4)],  # ends between two grid points; ends on one (0.3): skipped there
)
def test_a_held_check_skips_while_its_task_runs_and_at_the_instant_it_ends(wait_s, runs_again_at):
    async def main():
        clock = SimClock()
        checks = PeriodicChecks(clock, 0.1)
        seen = []

        def check():
            seen.append(round(clock.now(), 3))
            if len(seen) == 1:  # at 0.1: something to wait for
                checks.hold(check, clock.sleep(wait_s))

        checks.add(check)
        task = asyncio.ensure_future(checks.run())
        await _advance(clock, 0.55)
        task.cancel()
        return seen

    seen = asyncio.run(main())
    assert seen[:2] == [0.1, runs_again_at]


def _trace_of(loop: asyncio.AbstractEventLoop) -> list:
    """The order in which tasks, call_soon callbacks, a cancelled handle and a timer run on
    ``loop``: first with no timer pending (the sim loop's own turn), then with one."""
    trace = []

    async def task(name: str, n: int):
        for i in range(n):
            trace.append((name, i))
            if i % 2:
                loop.call_soon(trace.append, (name, "soon", i))
            await asyncio.sleep(0)

    async def main():
        dropped = loop.call_soon(trace.append, "cancelled")
        dropped.cancel()
        await asyncio.gather(task("a", 6), task("b", 4), task("c", 5))
        loop.call_later(0.005, trace.append, "timer")
        await asyncio.gather(task("d", 3), asyncio.sleep(0.01))
        trace.append("end")

    loop.set_exception_handler(lambda _loop, ctx: trace.append(("error", ctx["message"])))
    try:
        loop.run_until_complete(main())
    finally:
        loop.close()
    return trace


def test_the_sim_loop_runs_callbacks_in_the_base_loops_order(monkeypatch):
    from runtime.simscore.event_loop import SimEventLoop

    base_turns = {}
    base_run_once = asyncio.BaseEventLoop._run_once

    def counted(self):
        base_turns[type(self)] = base_turns.get(type(self), 0) + 1
        base_run_once(self)

    monkeypatch.setattr(asyncio.BaseEventLoop, "_run_once", counted)
    base = _trace_of(asyncio.SelectorEventLoop(NoPollSelector()))
    sim_loop = new_event_loop()
    assert isinstance(sim_loop, SimEventLoop)
    assert _trace_of(sim_loop) == base
    assert "timer" in base and "cancelled" not in base and base[-1] == "end"
    assert not [t for t in base if t[0] == "error"]
    assert ("a", "soon", 5) in base and ("d", 2) in base
    # the sim loop took its own turn whenever it could: far fewer base turns
    assert base_turns[SimEventLoop] < base_turns[asyncio.SelectorEventLoop] / 2
