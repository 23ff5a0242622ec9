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
reached the pump raises :class:`PumpStalled` naming what it was waiting for.  Waiting for bytes
in the kernel is bounded by ``stall_timeout_s`` of wall time.  Waiting for the runtime to settle
is bounded by ``stall_timeout_s`` of this process's CPU time (or ten times that of wall time): a
run niced on a loaded machine can get less than a second of CPU in 20 s of wall time, and it is
slow there, not stalled (measured: experiment runs at ``nice 10`` beside other work died of a
wall-time limit), while a livelocked runtime spins and uses its CPU up.  Time numba spends
compiling (a fresh install's first run compiles the detector's and the filter's kernels, over
20 s of CPU; measured: the quickstart on a fresh clone died of it) is not counted either.
``realtime=True`` paces ticks to the wall clock instead of racing.
"""

from __future__ import annotations

import asyncio
import contextlib
import math
import select
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field


class PumpStalled(RuntimeError):
    pass


class _CompileClock:
    """Seconds numba has spent compiling since start-up, in any thread (outermost compiles;
    one in progress counts up to now): a numba event listener (``numba:compile``)."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._open: dict[int, tuple[int, float]] = {}  # thread -> (depth, start)
        self._done = 0.0

    def on_start(self, event) -> None:
        tid = threading.get_ident()
        with self._lock:
            depth, t0 = self._open.get(tid, (0, 0.0))
            self._open[tid] = (depth + 1, time.monotonic() if depth == 0 else t0)

    def on_end(self, event) -> None:
        tid = threading.get_ident()
        with self._lock:
            depth, t0 = self._open.get(tid, (1, time.monotonic()))
            if depth <= 1:
                self._open.pop(tid, None)
                self._done += time.monotonic() - t0
            else:
                self._open[tid] = (depth - 1, t0)

    def seconds(self) -> float:
        now = time.monotonic()
        with self._lock:
            return self._done + sum(now - t0 for _, t0 in self._open.values())


_compile_clock: _CompileClock | None = None


def compile_seconds() -> float:
    """Seconds numba has compiled since the first call (which installs the listener)."""
    global _compile_clock
    if _compile_clock is None:
        from numba.core import event

        # numba wants an instance of its Listener; the class is made here so that importing
        # this module does not import numba
        listener = type("NumbaCompileClock", (_CompileClock, event.Listener), {})
        _compile_clock = listener()
        event.register("numba:compile", _compile_clock)
    return _compile_clock.seconds()


def _handle_name(handle) -> str:
    """A ready asyncio handle, named by its task's coroutine or its callback."""
    cb = getattr(handle, "_callback", None)
    task = getattr(cb, "__self__", None)
    coro = getattr(task, "get_coro", None)
    if coro is not None:
        c = coro()
        return getattr(c, "__qualname__", repr(c))
    return getattr(cb, "__qualname__", repr(cb))[:80]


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
    steps: int = 0
    wall_s: float = 0.0
    settle_iterations: int = 0
    drain_waits: int = 0
    step_s: float = 0.0
    drain_s: float = 0.0
    settle_s: float = 0.0
    by_stage: dict = field(default_factory=dict)


class _SimSide:
    """Fast access to one simulator port's counters (``sim.<name>_port`` when it exists, else
    the ``bytes_emitted`` / ``bytes_consumed`` / ``connected`` dicts of the contract)."""

    def __init__(self, sim, name: str) -> None:
        self.sim, self.name = sim, name
        self.port = getattr(sim, f"{name}_port", None)

    @property
    def emitted(self) -> int:
        if self.port is not None:
            return self.port.bytes_emitted
        return int(self.sim.bytes_emitted[self.name])

    @property
    def consumed(self) -> int:
        if self.port is not None:
            return self.port.bytes_consumed
        return int(self.sim.bytes_consumed[self.name])

    @property
    def connected(self) -> bool:
        if self.port is not None:
            return bool(self.port.connected)
        c = getattr(self.sim, "connected", None)
        return True if c is None else bool(c.get(self.name, True))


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
        max_batch: int = 20,
    ) -> None:
        self.sim = sim
        self.clock = clock
        self.ports = ports
        self.bus = bus
        self.jobs = jobs
        self.tick = float(tick)
        self.realtime = realtime
        self.stall_timeout_s = stall_timeout_s
        self.max_batch = max(1, int(max_batch))
        self.stats = PumpStats()
        self.extra_busy: list[Callable[[], bool]] = []  # more "not quiescent yet" predicates
        self._wall0 = time.monotonic()
        self._sim0 = clock.now()
        self._connected = {p.name: True for p in ports}
        self._side = {p.name: _SimSide(sim, p.name) for p in ports}
        # A simulator in this process (the fast engine's FastRobot) hands its output to the
        # drivers directly: no byte is ever in flight, so the counters below are always equal
        # and the pump skips them (about a tenth of a fast run went to that bookkeeping).
        self._in_process = bool(getattr(sim, "in_process", False))

    # -- counters -------------------------------------------------------------------------------
    def _rebase(self, p: PumpedPort) -> None:
        """After a (re)connect on either side, bytes sent into a dead pty were never readable."""
        side = self._side[p.name]
        sim_up = side.connected
        if p.generation != p.serial.generation or sim_up != self._connected[p.name]:
            p.base_emitted = side.emitted - p.serial.bytes_read
            p.base_consumed = side.consumed - p.serial.bytes_written
            p.generation = p.serial.generation
            self._connected[p.name] = sim_up
        return sim_up

    def _live(self, p: PumpedPort) -> bool:
        return self._rebase(p) and p.serial.ser is not None

    def _unread(self, p: PumpedPort) -> int:
        if not self._live(p):
            return 0
        return self._side[p.name].emitted - p.base_emitted - p.serial.bytes_read

    def _unconsumed(self, p: PumpedPort) -> int:
        if not self._live(p):
            return 0
        return p.serial.bytes_written - (self._side[p.name].consumed - p.base_consumed)

    # -- phases ---------------------------------------------------------------------------------
    def drain(self) -> bool:
        """Let the drivers read every byte the simulator emitted; True if anything was read."""
        if self._in_process:
            n = 0
            for p in self.ports:
                n += p.poll()
            return n > 0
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
        if self._in_process:
            return True  # poll_input took them all
        return all(self._unconsumed(p) <= 0 for p in self.ports)

    def _settle_stalled(self, wall0: float, cpu0: float, compile0: float) -> bool:
        """Out of patience: ``stall_timeout_s`` of CPU, or ten times that of wall time, spent
        waiting for quiescence, numba's compiling left out (see the module docstring)."""
        compiling = compile_seconds() - compile0
        wall = time.monotonic() - wall0 - compiling
        if wall <= self.stall_timeout_s:
            return False
        return (
            time.process_time() - cpu0 - compiling > self.stall_timeout_s
            or wall > 10.0 * self.stall_timeout_s
        )

    async def settle(self) -> None:
        loop = asyncio.get_running_loop()
        # The stall clocks start late: the wall clock at the first busy iteration, the CPU and
        # compile clocks once that has run 50 ms (never, in almost every settle).  A settle is
        # a few microseconds and the CPU clock is a system call that cost as much; starting
        # them late shortens the stall budget by at most those 50 ms.
        wall0 = cpu0 = compile0 = -1.0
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
                or (self.extra_busy and any(f() for f in self.extra_busy))
            )
            if not busy:
                if ready is not None:
                    # Nothing is runnable, and in sim mode nothing can become runnable but by
                    # the clock (serial bytes are read by the pump, jobs are counted above).
                    return
                # A loop that hides its ready queue: one more turn to be sure.
                await asyncio.sleep(0)
                if self._feed_sim() and self.bus.idle() and not self.drain():
                    return
                continue
            if wall0 < 0.0:
                wall0 = time.monotonic()
            elif cpu0 < 0.0:
                if time.monotonic() - wall0 > 0.05:
                    cpu0, compile0 = time.process_time(), compile_seconds()
            elif self._settle_stalled(wall0, cpu0, compile0):
                raise PumpStalled(self._diagnose(consumed, ready))
            if not consumed:
                time.sleep(0.0001)  # the bytes are still in the kernel's pty buffer
            await asyncio.sleep(0)

    def _diagnose(self, consumed: bool, ready=None) -> str:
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
        busy = [f.__qualname__ for f in self.extra_busy if f()]
        if busy:
            parts.append("busy: " + ", ".join(busy))
        if ready:
            # What keeps the event loop from going quiet: the callbacks it has ready to run.
            names = sorted({_handle_name(h) for h in list(ready)[:50]})
            parts.append(f"{len(ready)} callback(s) always ready: " + ", ".join(names[:5]))
        return f"lock-step pump stalled for {self.stall_timeout_s} s: " + ("; ".join(parts) or "?")

    async def step(self) -> None:
        """One tick: settle, step the simulator, read its output, wake the due sleepers."""
        t_a = time.perf_counter()
        await self.settle()
        self.stats.settle_s += time.perf_counter() - t_a
        await self._advance()

    async def _advance(self) -> None:
        """Step the simulator up to the next sleeper's wake time (at most ``max_batch`` ticks).

        Nothing in the runtime can act before a sleeper wakes (everything else is blocked on
        data, and data is only read at the end of a step), so stepping several 5 ms ticks at
        once changes no decision; the sim still integrates and emits in its own 5 ms ticks.
        Sensor messages get the batch's end time as their timestamp.  A price of batching:
        while the robot cruises, a bump is seen at the end of its batch, up to ``max_batch``
        ticks (100 ms) late -- about what a 10 Hz control node on the real robot would do.
        """
        t_b = time.perf_counter()
        now = self.clock.now()
        nxt = self.clock.next_wake()
        n = self.max_batch
        if nxt is not None:
            n = max(1, min(self.max_batch, math.ceil((nxt - now) / self.tick - 1e-6)))
        dt = n * self.tick
        if self.realtime:
            ahead = (now + dt - self._sim0) - (time.monotonic() - self._wall0)
            if ahead > 0:
                await asyncio.sleep(ahead)
        self.sim.step(dt)
        t_c = time.perf_counter()
        self.clock.set_time(now + dt)
        self.drain()
        t_d = time.perf_counter()
        self.clock.wake_due()
        self.stats.ticks += n
        self.stats.steps += 1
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
