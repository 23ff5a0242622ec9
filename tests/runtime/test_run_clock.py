"""The simulated clock and the lock-step pump's own rules (no simulator needed)."""

import asyncio

import pytest

from runtime.bus import Bus
from runtime.clock import SimClock
from runtime.lockstep import LockstepPump, PumpedPort, PumpStalled


class FakeSerial:
    def __init__(self):
        self.bytes_read = self.bytes_written = 0
        self.generation = 1
        self.ser = object()
        self.connected = True

    def fileno(self):
        raise ValueError("no fd")


class FakePortSide:
    def __init__(self):
        self.bytes_emitted = self.bytes_consumed = 0
        self.connected = True


class FakeSim:
    """A simulator whose emitted bytes never reach the runtime (a broken pty)."""

    def __init__(self, lie: int = 0):
        self.create_port = FakePortSide()
        self.lie = lie
        self.steps = 0

    def poll_input(self):
        return 0

    def step(self, dt):
        self.steps += 1
        self.create_port.bytes_emitted += self.lie


def test_sleepers_wake_in_time_then_call_order_and_only_when_the_pump_says():
    clock = SimClock()
    order = []

    async def sleeper(name, dt):
        await clock.sleep(dt)
        order.append((name, clock.now()))

    async def go():
        tasks = [
            asyncio.ensure_future(sleeper(n, dt))
            for n, dt in (("b", 0.02), ("a", 0.01), ("c", 0.02))
        ]
        await asyncio.sleep(0)
        clock.set_time(0.015)
        await asyncio.sleep(0)
        assert order == []  # time moved, but nobody was woken yet
        clock.wake_due()
        await asyncio.sleep(0)
        assert order == [("a", 0.015)]
        clock.advance(0.005)
        await asyncio.gather(*tasks)

    asyncio.run(go())
    assert order == [("a", 0.015), ("b", 0.02), ("c", 0.02)]


def test_wait_for_times_out_on_clock_time():
    clock = SimClock()

    async def never():
        await asyncio.Event().wait()

    async def go():
        t = asyncio.ensure_future(clock.wait_for(never(), 0.5))
        for _ in range(10):
            await asyncio.sleep(0)
            clock.advance(0.1)
        with pytest.raises(TimeoutError):
            await t

    asyncio.run(go())


def test_the_pump_batches_ticks_up_to_the_next_wake():
    clock, sim, bus = SimClock(), FakeSim(), Bus()
    pump = LockstepPump(
        sim, clock, [PumpedPort("create", FakeSerial(), lambda: 0)], bus, max_batch=10
    )
    woke = []

    async def go():
        async def task():
            for _ in range(3):
                await clock.sleep(0.015)
                woke.append(clock.now())

        t = asyncio.ensure_future(task())
        await pump.run(t.done)

    asyncio.run(go())
    assert woke == pytest.approx([0.015, 0.03, 0.045])
    assert pump.stats.ticks == 9 and pump.stats.steps == 3  # 3 ticks of 5 ms per step


def test_bytes_that_never_arrive_stall_the_pump_loudly():
    clock, sim, bus = SimClock(), FakeSim(lie=7), Bus()
    pump = LockstepPump(
        sim, clock, [PumpedPort("create", FakeSerial(), lambda: 0)], bus, stall_timeout_s=0.2
    )

    async def go():
        async def task():
            await clock.sleep(1.0)

        t = asyncio.ensure_future(task())
        await pump.run(t.done)

    with pytest.raises(PumpStalled, match="7 byte"):
        asyncio.run(go())


def test_a_runtime_that_never_goes_quiet_stalls_the_pump_and_is_named():
    """A livelocked task keeps the loop's ready queue full: the pump gives up once the wait has
    used its CPU budget, and says which coroutine kept it busy."""
    clock, sim, bus = SimClock(), FakeSim(), Bus()
    pump = LockstepPump(
        sim, clock, [PumpedPort("create", FakeSerial(), lambda: 0)], bus, stall_timeout_s=0.2
    )

    async def spinner():
        while True:
            await asyncio.sleep(0)

    async def go():
        async def task():
            await clock.sleep(1.0)

        spin = asyncio.ensure_future(spinner())
        t = asyncio.ensure_future(task())
        try:
            await pump.run(t.done)
        finally:
            spin.cancel()

    with pytest.raises(PumpStalled, match="always ready: .*spinner"):
        asyncio.run(go())


def test_a_starved_wait_is_not_a_stall_until_it_has_used_its_cpu(monkeypatch):
    """Wall time alone (a niced run on a loaded machine) does not make a stall; CPU spent or
    ten times the limit of wall time does."""
    import runtime.lockstep as lockstep

    clock, sim, bus = SimClock(), FakeSim(), Bus()
    pump = LockstepPump(sim, clock, [], bus, stall_timeout_s=1.0)
    now = {"wall": 100.0, "cpu": 5.0}
    monkeypatch.setattr(lockstep.time, "monotonic", lambda: now["wall"])
    monkeypatch.setattr(lockstep.time, "process_time", lambda: now["cpu"])
    c0 = lockstep.compile_seconds()  # what this process compiled before: not this wait's
    now["wall"] += 5.0  # 5 s of wall, 0.1 s of CPU: starved, not stalled
    now["cpu"] += 0.1
    assert not pump._settle_stalled(100.0, 5.0, c0)
    now["cpu"] += 1.0  # the wait has now used more CPU than the limit
    assert pump._settle_stalled(100.0, 5.0, c0)
    now["cpu"] = 5.1
    now["wall"] = 100.0 + 10.5  # ten times the limit of wall time
    assert pump._settle_stalled(100.0, 5.0, c0)


def test_numba_compiling_is_not_a_stall(monkeypatch):
    """A fresh install's first run compiles kernels inside the wait: that time is left out."""
    from numba.core import event

    import runtime.lockstep as lockstep

    clock, sim, bus = SimClock(), FakeSim(), Bus()
    pump = LockstepPump(sim, clock, [], bus, stall_timeout_s=1.0)
    now = {"wall": 100.0, "cpu": 5.0}
    monkeypatch.setattr(lockstep.time, "monotonic", lambda: now["wall"])
    monkeypatch.setattr(lockstep.time, "process_time", lambda: now["cpu"])
    c0 = lockstep.compile_seconds()
    with event.trigger_event("numba:compile", data={"dispatcher": None, "args": ()}):
        now["wall"] += 30.0  # 30 s of wall and CPU spent compiling
        now["cpu"] += 30.0
        assert not pump._settle_stalled(100.0, 5.0, c0)
    assert not pump._settle_stalled(100.0, 5.0, c0)
    now["cpu"] += 1.5  # then a real livelock's spinning
    now["wall"] += 1.5
    assert pump._settle_stalled(100.0, 5.0, c0)
