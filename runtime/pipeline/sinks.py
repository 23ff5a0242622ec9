"""Recording sinks fed from the bus on their own thread, so they never slow the robot down.

The MCAP recorder and the Rerun logger are plain bus subscribers (their ``handle(msg)``), and
the replay tool feeds them the same way.  Live, each runs behind a :class:`ThreadedSink`: a bus
tap puts every message into a bounded queue and one worker thread calls ``handle`` and the
periodic ``flush`` (the recorder's 1 s crash window).  The event loop, and in simulation the
lock-step pump, never wait for a sink, and a sink that falls more than ``maxsize`` messages
behind drops (and counts) new messages instead of stalling device I/O.
"""

from __future__ import annotations

import logging
import queue
import threading
import time

log = logging.getLogger(__name__)
_STOP = object()


class ThreadedSink:
    def __init__(
        self, sink, name: str, maxsize: int = 500_000, flush_period_s: float | None = None
    ) -> None:
        self.sink = sink
        self.name = name
        self.q: queue.Queue = queue.Queue(maxsize=maxsize)
        self.dropped = 0
        self.handled = 0
        self.errors = 0
        self.flush_period_s = flush_period_s
        self._thread = threading.Thread(target=self._loop, name=f"sink-{name}", daemon=True)
        self._thread.start()

    def tap(self, msg) -> None:
        try:
            self.q.put_nowait(msg)
        except queue.Full:
            self.dropped += 1

    def _loop(self) -> None:
        last_flush = time.monotonic()
        flush = getattr(self.sink, "flush", None) if self.flush_period_s else None
        while True:
            try:
                msg = self.q.get(timeout=0.2)
            except queue.Empty:
                msg = None
            if msg is _STOP:
                return
            if msg is not None:
                try:
                    self.sink.handle(msg)
                    self.handled += 1
                except Exception as err:  # noqa: BLE001 -- a bad message must not kill the sink
                    self.errors += 1
                    if self.errors <= 5:
                        log.error("%s sink: %s: %s", self.name, type(msg).__name__, err)
            if flush is not None and time.monotonic() - last_flush >= self.flush_period_s:
                try:
                    flush()
                except Exception as err:  # noqa: BLE001
                    log.error("%s sink flush: %s", self.name, err)
                last_flush = time.monotonic()

    def close(self, timeout: float = 120.0) -> dict:
        """Write everything queued, then close the sink."""
        self.q.put(_STOP)
        self._thread.join(timeout)
        stats = self.sink.close()
        return stats if isinstance(stats, dict) else {}
