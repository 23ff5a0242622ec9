"""The fast engine's asyncio event loop: a selector that does not poll when it may not wait.

A fast-engine run turns the event loop about 9 000 times, and each turn with callbacks ready
asks the selector for I/O events with a timeout of 0: an ``epoll_wait`` system call and the
selector's Python wrapper, about 5 % of a run, for nothing: the run has no file descriptor
but the loop's own self-pipe (its devices are in this process, :mod:`runtime.simscore.
fast_robot`).  :class:`NoPollSelector` answers those zero-timeout calls with "no events"
and passes every call that may wait (the loop has nothing ready) to the platform's selector,
so a wake-up from another thread (``call_soon_threadsafe`` writes the self-pipe) is still
seen when the loop next waits, and the callback it scheduled runs meanwhile anyway: it is
already in the loop's ready queue.
"""

from __future__ import annotations

import asyncio
import selectors


class NoPollSelector(selectors.BaseSelector):
    """The platform's default selector, minus the zero-timeout polls (module doc)."""

    def __init__(self) -> None:
        self._inner = selectors.DefaultSelector()

    def register(self, fileobj, events, data=None):
        return self._inner.register(fileobj, events, data)

    def unregister(self, fileobj):
        return self._inner.unregister(fileobj)

    def modify(self, fileobj, events, data=None):
        return self._inner.modify(fileobj, events, data)

    def select(self, timeout: float | None = None):
        if timeout is not None and timeout <= 0:
            return []
        return self._inner.select(timeout)

    def close(self) -> None:
        self._inner.close()

    def get_map(self):
        return self._inner.get_map()


class SimEventLoop(asyncio.SelectorEventLoop):
    """A selector event loop whose turn, when callbacks are ready and no timer is pending,
    just runs the ready callbacks.

    That is what :meth:`asyncio.BaseEventLoop._run_once` does then too, after a poll that
    :class:`NoPollSelector` answers with nothing and a scan of an empty timer heap: in a
    simulated run the clock is :class:`runtime.clock.SimClock`, which keeps its sleepers
    itself, so the loop's heap is empty nearly always.  The base turn's Python bookkeeping was
    about a third of its cost (2.7 µs a turn, measured).  Any other turn (a timer pending,
    nothing ready, debug mode) is the base one."""

    def _run_once(self) -> None:
        ready = self._ready
        if self._scheduled or not ready or self._debug:
            super()._run_once()
            return
        popleft = ready.popleft
        for _ in range(len(ready)):  # only those ready now, as the base turn does
            handle = popleft()
            if not handle._cancelled:
                handle._run()


def new_event_loop() -> asyncio.AbstractEventLoop:
    """An event loop for one in-process simulated run."""
    return SimEventLoop(NoPollSelector())


__all__ = ["NoPollSelector", "SimEventLoop", "new_event_loop"]
