"""When a sink writes out what it holds: at most ``period_s`` after the oldest data not yet
written out.  One rule, on two clocks: the sinks' host (:mod:`runtime.pipeline.sinks`) runs it
on the wall clock for every sink it feeds (the recorder's crash window: ``kill -9`` loses at
most about the last second), and the MCAP recorder runs it on the run clock for its chunks
(a simulated run is faster than the wall clock, and a chunk should hold about a second of it).
"""

from __future__ import annotations


class FlushPolicy:
    def __init__(self, period_s: float = 1.0) -> None:
        self.period_s = float(period_s)
        self.since: float | None = None  # the clock's value at the oldest unflushed data

    def wrote(self, now: float) -> None:
        """Data arrived at ``now`` (the first since the last flush starts the period)."""
        if self.since is None:
            self.since = now

    def due(self, now: float) -> bool:
        return self.since is not None and now - self.since >= self.period_s

    def flushed(self) -> None:
        self.since = None
