"""Work sent off the event loop (tag detection, JPEG encoding), counted for the lock-step pump.

The pump may not advance simulated time while a detection is outstanding, or a slow CPU would
change what the robot saw when; :class:`JobPool` counts submissions and completions (completion
is counted on the loop thread, after the result is delivered) and offers ``wait_idle()``.
"""

from __future__ import annotations

import asyncio
from concurrent.futures import ThreadPoolExecutor


class JobPool:
    def __init__(self, workers: int = 2, name: str = "detect") -> None:
        # Threads: OpenCV releases the GIL in its kernels, and frames need no pickling.
        self.executor = ThreadPoolExecutor(max_workers=max(1, workers), thread_name_prefix=name)
        self.outstanding = 0
        self.submitted = 0
        self._idle: asyncio.Event | None = None

    def _event(self) -> asyncio.Event:
        if self._idle is None:
            self._idle = asyncio.Event()
            self._idle.set()
        return self._idle

    async def run(self, fn, *args):
        loop = asyncio.get_running_loop()
        ev = self._event()
        self.outstanding += 1
        self.submitted += 1
        ev.clear()
        try:
            return await loop.run_in_executor(self.executor, fn, *args)
        finally:
            self.outstanding -= 1
            if self.outstanding == 0:
                ev.set()

    async def wait_idle(self) -> None:
        await self._event().wait()

    def shutdown(self) -> None:
        self.executor.shutdown(wait=True, cancel_futures=True)
