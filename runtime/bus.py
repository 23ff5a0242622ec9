"""A small in-process publish/subscribe bus of typed messages (see :mod:`runtime.messages`).

Subscribers get their own bounded asyncio queue per subscription.  A full queue drops the
*oldest* message and counts the drop (``Subscription.dropped``), so a slow sink (say, the Rerun
logger) can never stall device I/O.  ``taps`` are synchronous callbacks on every message: the
recording sinks are fed through one (:mod:`runtime.pipeline.sinks`), which queues and never
blocks.

``Bus.idle()`` is true when every queue is empty and no subscriber is mid-message; the simulator's
lock-step pump uses it to decide when simulated time may advance.
"""

from __future__ import annotations

import asyncio
from collections.abc import Callable
from dataclasses import dataclass, field


@dataclass
class Subscription:
    name: str
    types: tuple[type, ...]
    queue: asyncio.Queue
    dropped: int = 0
    busy: bool = False  # set by consumers between get() and the end of handling

    async def get(self):
        self.busy = False
        msg = await self.queue.get()
        self.busy = True
        return msg

    def done(self) -> None:
        self.busy = False


@dataclass
class Bus:
    subscriptions: list[Subscription] = field(default_factory=list)
    published: int = 0
    taps: list[Callable] = field(default_factory=list)  # synchronous callbacks (tests, counters)

    def subscribe(
        self, name: str, types: tuple[type, ...] | None = None, maxsize: int = 10_000
    ) -> Subscription:
        sub = Subscription(name, tuple(types or ()), asyncio.Queue(maxsize=maxsize))
        self.subscriptions.append(sub)
        return sub

    def publish(self, msg) -> None:
        self.published += 1
        for tap in self.taps:
            tap(msg)
        for sub in self.subscriptions:
            if sub.types and not isinstance(msg, sub.types):
                continue
            if sub.queue.full():
                sub.queue.get_nowait()
                sub.dropped += 1
            sub.queue.put_nowait(msg)

    def idle(self) -> bool:
        # A loop, not all() over a generator: the lock-step pump asks after every step of a
        # simulated run (16 000 times in a fast run), mostly of a bus with no subscriber
        for s in self.subscriptions:  # noqa: SIM110 - see above
            if s.busy or not s.queue.empty():
                return False
        return True

    def drops(self) -> dict[str, int]:
        return {s.name: s.dropped for s in self.subscriptions if s.dropped}
