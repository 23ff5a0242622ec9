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
