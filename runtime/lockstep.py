"""The lock-step pump: advances the simulator and the simulated clock only when the runtime is
quiescent, so a ``--seed`` run is bit-identical and runs as fast as the CPU allows.

One tick (``tick`` = 5 ms of simulated time)::

    sim.step(tick)          # physics; the emulators write stream frames / gyro lines to the ptys
    clock.set_time(t+tick)
    drain()                 # the drivers read (in a fixed order) until every byte the sim
                            # emitted has crossed the pty (sim counters vs CountingSerial counters)
    clock.wake_due()        # only now do sleepers wake, so they see the whole tick's data
    settle()                # until QUIESCENT: the sim consumed every byte the runtime wrote
                            # (sim.poll_input, which does not advance time), the drivers read
                            # every reply, the bus is idle, no detection job is outstanding, and
                            # the event loop has nothing ready to run (every task is blocked on
                            # the clock or on new data)

The bytes really travel through the kernel's pseudo-terminals and pyserial, exactly as on
hardware; the counters only tell the pump when a transfer is complete.  If quiescence is not
reached within ``stall_timeout_s`` of wall time the pump raises :class:`PumpStalled` naming what
it was waiting for.  ``realtime=True`` paces ticks to the wall clock instead of racing.
"""

from __future__ import annotations

import asyncio
import contextlib
import select
import time
from collections.abc import Callable
from dataclasses import dataclass, field


class PumpStalled(RuntimeError):
    pass


@dataclass
class PumpedPort:
    """A runtime serial port and the simulator side it is connected to."""

    name: str  # the simulator's port name ("create", "gyro")
    serial: object  # CountingSerial
    poll: Callable[[], int]  # the driver's poll(): read + parse what is waiting
    base_emitted: int = 0  # sim bytes that were never readable (emitted before a reconnect)
    base_consumed: int = 0
    generation: int = -1


@dataclass
class PumpStats:
    ticks: int = 0
    wall_s: float = 0.0
    settle_iterations: int = 0
    drain_waits: int = 0
    step_s: float = 0.0
    drain_s: float = 0.0
    settle_s: float = 0.0
    by_stage: dict = field(default_factory=dict)


def _sim_counter(sim, attr: str, name: str) -> int:
    v = getattr(sim, attr)
    if callable(v):
        return int(v(name))
    if isinstance(v, dict):
        return int(v[name])
    return int(getattr(v, name))


def _sim_connected(sim, name: str) -> bool:
    c = getattr(sim, "connected", None)
    if c is None:
        return True
    if callable(c):
        return bool(c(name))
    if isinstance(c, dict):
        return bool(c.get(name, True))
    return bool(getattr(c, name, True))


class LockstepPump:
    def __init__(
        self,
        sim,
        clock,
        ports: list[PumpedPort],
        bus,
        jobs=None,
        tick: float = 0.005,
        realtime: bool = False,
        stall_timeout_s: float = 20.0,
    ) -> None:
        self.sim = sim
        self.clock = clock
        self.ports = ports
        self.bus = bus
        self.jobs = jobs
        self.tick = float(tick)
        self.realtime = realtime
        self.stall_timeout_s = stall_timeout_s
        self.stats = PumpStats()
        self.extra_busy: list[Callable[[], bool]] = []  # more "not quiescent yet" predicates
        self._wall0 = time.monotonic()
        self._sim0 = clock.now()
        self._connected = {p.name: True for p in ports}

    # -- counters -------------------------------------------------------------------------------
    def _rebase(self, p: PumpedPort) -> None:
        """After a (re)connect on either side, bytes sent into a dead pty were never readable."""
        sim_up = _sim_connected(self.sim, p.name)
        if p.generation != p.serial.generation or sim_up != self._connected[p.name]:
            p.base_emitted = _sim_counter(self.sim, "bytes_emitted", p.name) - p.serial.bytes_read
            p.base_consumed = (
                _sim_counter(self.sim, "bytes_consumed", p.name) - p.serial.bytes_written
            )
            p.generation = p.serial.generation
            self._connected[p.name] = sim_up

    def _live(self, p: PumpedPort) -> bool:
        self._rebase(p)
        return p.serial.connected and _sim_connected(self.sim, p.name)

    def _unread(self, p: PumpedPort) -> int:
        if not self._live(p):
            return 0
        emitted = _sim_counter(self.sim, "bytes_emitted", p.name) - p.base_emitted
        return emitted - p.serial.bytes_read

    def _unconsumed(self, p: PumpedPort) -> int:
        if not self._live(p):
            return 0
        consumed = _sim_counter(self.sim, "bytes_consumed", p.name) - p.base_consumed
        return p.serial.bytes_written - consumed

    # -- phases ---------------------------------------------------------------------------------
    def drain(self) -> bool:
        """Let the drivers read every byte the simulator emitted; True if anything was read."""
        got = False
        deadline = None
        for p in self.ports:
            while True:
                before = p.serial.bytes_read
                p.poll()
                if p.serial.bytes_read != before:
                    got = True
                left = self._unread(p)
                if left <= 0:
                    break
                if p.serial.bytes_read == before:
                    # The kernel has not moved the bytes to the slave side yet: wait for it.
                    self.stats.drain_waits += 1
                    if deadline is None:
                        deadline = time.monotonic() + self.stall_timeout_s
                    if time.monotonic() > deadline:
                        raise PumpStalled(
                            f"{p.name}: {left} byte(s) emitted by the simulator never arrived"
                        )
                    with contextlib.suppress(OSError, ValueError, AssertionError):
                        select.select([p.serial.fileno()], [], [], 0.005)
        return got

    def _feed_sim(self) -> bool:
        """Let the simulator consume the runtime's bytes; True when it has consumed them all."""
        self.sim.poll_input()
        return all(self._unconsumed(p) <= 0 for p in self.ports)

    async def settle(self) -> None:
        loop = asyncio.get_running_loop()
        deadline = time.monotonic() + self.stall_timeout_s
        while True:
            self.stats.settle_iterations += 1
            consumed = self._feed_sim()
            self.drain()
            if self.jobs is not None and self.jobs.outstanding:
                await self.jobs.wait_idle()
                continue
            ready = getattr(loop, "_ready", None)
            busy = (
                not consumed
                or not self.bus.idle()
                or (ready is not None and len(ready) > 0)
                or any(f() for f in self.extra_busy)
            )
            if not busy:
                # One more turn of the loop to be sure nothing became ready meanwhile.
                await asyncio.sleep(0)
                quiet = ready is None or len(ready) == 0
                if quiet and self._feed_sim() and self.bus.idle() and not self.drain():
                    return
                continue
            if time.monotonic() > deadline:
                raise PumpStalled(self._diagnose(consumed))
            if not consumed:
                time.sleep(0.0001)  # the bytes are still in the kernel's pty buffer
            await asyncio.sleep(0)

    def _diagnose(self, consumed: bool) -> str:
        parts = []
        if not consumed:
            parts.append(
                "unconsumed bytes: "
                + ", ".join(f"{p.name}={self._unconsumed(p)}" for p in self.ports)
            )
        if not self.bus.idle():
            parts.append(
                "busy subscribers: "
                + ", ".join(s.name for s in self.bus.subscriptions if s.busy or s.queue.qsize())
            )
        if self.jobs is not None and self.jobs.outstanding:
            parts.append(f"{self.jobs.outstanding} job(s) outstanding")
        return f"lock-step pump stalled for {self.stall_timeout_s} s: " + ("; ".join(parts) or "?")

    async def step(self) -> None:
        """One tick: settle, step the simulator, read its output, wake the due sleepers."""
        t_a = time.perf_counter()
        await self.settle()
        self.stats.settle_s += time.perf_counter() - t_a
        await self._advance()

    async def _advance(self) -> None:
        t_b = time.perf_counter()
        if self.realtime:
            ahead = (self.clock.now() - self._sim0) - (time.monotonic() - self._wall0)
            if ahead > 0:
                await asyncio.sleep(ahead)
        self.sim.step(self.tick)
        t_c = time.perf_counter()
        self.clock.set_time(self.clock.now() + self.tick)
        self.drain()
        t_d = time.perf_counter()
        self.clock.wake_due()
        self.stats.ticks += 1
        self.stats.step_s += t_c - t_b
        self.stats.drain_s += t_d - t_c

    async def run(self, done: Callable[[], bool], max_sim_s: float | None = None) -> None:
        """Tick until ``done()`` (checked after every settle) or ``max_sim_s`` of simulated time."""
        w0 = time.perf_counter()
        self._wall0 = time.monotonic()
        self._sim0 = self.clock.now()
        try:
            while True:
                t_a = time.perf_counter()
                await self.settle()
                self.stats.settle_s += time.perf_counter() - t_a
                if done():
                    return
                if max_sim_s is not None and self.clock.now() >= max_sim_s:
                    return
                await self._advance()
        finally:
            self.stats.wall_s += time.perf_counter() - w0

    @property
    def realtime_factor(self) -> float:
        if self.stats.wall_s <= 0:
            return float("nan")
        return self.stats.ticks * self.tick / self.stats.wall_s
