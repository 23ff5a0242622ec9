"""The Create 1 driver against the emulator, over real pyserial on pseudo-terminals, driven by
the lock-step pump: stream parsing, corrupt frames and resync, Query List fallback, a
disconnect with reconnect, the wheel-drop stop and the watchdog."""

import asyncio

import pytest

from runtime.bus import Bus
from runtime.clock import SimClock
from runtime.drivers.create import SENSOR_IDS, CreateDriver
from runtime.drivers.serial_port import CountingSerial
from runtime.lockstep import LockstepPump, PumpedPort
from runtime.messages import CreateSensors, DriveCommand
from runtime.periodic import PeriodicChecks
from runtime.pipeline.watchdog import Watchdog
from runtime.sim.config import SimConfig
from runtime.sim.default_world import corridor_site
from runtime.sim.robot import SimRobot


def sim_config(**faults) -> SimConfig:
    cfg = SimConfig().model_copy(deep=True)
    for k, v in faults.items():
        setattr(cfg.faults.create, k, v)
    return cfg


def run_with_create(cfg, body, seed=0, sensors="stream", max_s=30.0, checks=False):
    """Run ``body(create, clock, sim, bus)`` with a Create driver on a fresh SimRobot;
    ``checks``: its supervisor on the shared periodic checks, as robot-run wires it."""

    async def go():
        sim = SimRobot(corridor_site(), config=cfg, seed=seed)
        clock = SimClock()
        bus = Bus()
        shared = PeriodicChecks(clock) if checks else None
        port = CountingSerial(sim.create_port_path, 57600, "create")
        create = CreateDriver(
            port, clock, bus, sensors=sensors, reconnect_period_s=0.25, checks=shared
        )
        pump = LockstepPump(sim, clock, [PumpedPort("create", port, create.poll)], bus)
        ticker = asyncio.ensure_future(shared.run()) if shared is not None else None

        async def main():
            await create.start()
            return await body(create, clock, sim, bus)

        task = asyncio.ensure_future(main())
        try:
            await pump.run(task.done, max_sim_s=max_s)
            return task.result()
        finally:
            if not task.done():
                task.cancel()
            if ticker is not None:
                ticker.cancel()
            await create.close()
            sim.close()

    return asyncio.run(go())


def test_stream_frames_arrive_every_15ms_and_drive_moves_the_robot():
    async def body(create, clock, sim, bus):
        n0, t0 = create.frames, clock.now()
        create.straight(200)
        await clock.sleep(2.0)
        create.stop()
        await clock.sleep(0.3)
        return create.frames - n0, clock.now() - t0, create.distance_mm_total, sim.truth_pose()

    frames, dt, dist_mm, pose = run_with_create(SimConfig(), body)
    assert abs(frames - dt / 0.015) <= 3
    assert 380 <= dist_mm <= 420  # 2 s at 200 mm/s, give or take acceleration and wheel error
    assert abs(pose[0] - 1.0 - dist_mm / 1000.0) < 0.05


def test_garbage_and_bad_checksums_are_counted_and_the_driver_resyncs():
    cfg = sim_config(garbage_prob=0.2, garbage_max_bytes=12, bad_checksum_prob=0.1)

    async def body(create, clock, sim, bus):
        await clock.sleep(5.0)
        return create.frames, create.corrupt_frames, sim.bad_checksums_sent, create.parser.stats

    frames, corrupt, sent_bad, stats = run_with_create(cfg, body, seed=3)
    assert sent_bad > 10
    assert corrupt >= sent_bad  # every bad checksum caught (garbage may add more)
    assert stats.skipped_bytes > 0
    # Frames keep coming between the corrupt ones: most of the 5.5 s worth survive.
    assert frames > 0.6 * 5.5 / 0.015


@pytest.mark.parametrize("checks", [False, True], ids=["own-task", "shared-checks"])
def test_query_list_polling_when_asked(checks):
    async def body(create, clock, sim, bus):
        create.straight(100)
        await clock.sleep(1.0)
        create.stop()
        await clock.sleep(0.3)
        return create.polling, create.frames, create.distance_mm_total

    polling, frames, dist = run_with_create(SimConfig(), body, sensors="query", checks=checks)
    assert polling is True
    assert frames > 50
    assert 80 <= dist <= 120


@pytest.mark.parametrize("checks", [False, True], ids=["own-task", "shared-checks"])
def test_disconnect_is_survived_by_a_bounded_reconnect(checks):
    cfg = sim_config(disconnect_at_s=1.0, reconnect_after_s=1.0)

    async def body(create, clock, sim, bus):
        wd = Watchdog(create, clock, bus, timeout_s=0.5)
        wd_task = asyncio.ensure_future(wd.run())
        await clock.sleep(1.0)
        create.straight(150)
        seen_stale = False
        while clock.now() < 4.5:
            await clock.sleep(0.05)
            seen_stale = seen_stale or wd.stale
        wd_task.cancel()
        n = create.frames
        await clock.sleep(0.5)
        return seen_stale, wd.trips, create.port.reconnects, create.frames - n

    seen_stale, trips, reconnects, later_frames = run_with_create(cfg, body, checks=checks)
    assert seen_stale and trips == 1
    assert reconnects == 1
    assert later_frames > 25  # the stream is back after the re-plug


@pytest.mark.parametrize("checks", [False, True], ids=["own-task", "shared-checks"])
def test_reconnect_gives_up_after_its_bound(checks):
    cfg = sim_config(disconnect_at_s=0.8)  # never re-plugged

    async def body(create, clock, sim, bus):
        while not create.lost and clock.now() < 20:
            await clock.sleep(0.1)
        return create.lost, clock.now()

    lost, t = run_with_create(cfg, body, checks=checks)
    assert lost
    assert t < 0.8 + 20 * 0.25 + 1.0  # 20 attempts 0.25 s apart


def test_wheel_drop_stops_the_motors():
    cfg = SimConfig.model_validate({"events": [{"t": 1.5, "wheel_drop": ["left"]}]})

    async def body(create, clock, sim, bus):
        sent = []
        bus.taps.append(lambda m: sent.append(m) if isinstance(m, DriveCommand) else None)
        drops = []
        bus.taps.append(
            lambda m: drops.append(m.t) if isinstance(m, CreateSensors) and m.wheel_drop else None
        )
        create.straight(200)
        await clock.sleep(2.0)
        return sent, drops

    sent, drops = run_with_create(cfg, body)
    assert drops and drops[0] >= 1.5
    stops = [m for m in sent if m.velocity_mm_s == 0 and m.t >= drops[0]]
    assert stops and stops[0].t == drops[0]  # stopped on the very frame reporting the drop


def test_fixed_parser_agrees_with_the_protocol_library_on_garbage_and_frames():
    import numpy as np

    from runtime.drivers.create import SENSOR_IDS, FixedStreamParser
    from runtime.protocols import create_oi as oi

    rng = np.random.default_rng(0)
    stream = bytearray()
    for k in range(300):
        vals = {
            i: int(rng.integers(-300, 300)) if i in (19, 20, 23) else int(rng.integers(0, 3))
            for i in range(7, 43)
        }
        frame = bytearray(oi.stream_frame(SENSOR_IDS, vals, include_header=bool(k % 2)))
        r = rng.random()
        if r < 0.1:
            frame[-1] ^= 0x5A  # bad checksum
        elif r < 0.2:
            frame = frame[: len(frame) // 2]  # truncated: the rest is lost
        stream += frame
        if rng.random() < 0.2:
            stream += rng.integers(0, 256, int(rng.integers(1, 12)), dtype=np.uint8).tobytes()
    ours, ref = FixedStreamParser(SENSOR_IDS), oi.StreamParser(SENSOR_IDS)
    got_ours, got_ref = [], []
    for i in range(0, len(stream), 37):  # arbitrary chunking
        got_ours += list(ours.feed(bytes(stream[i : i + 37])))
        got_ref += list(ref.feed(bytes(stream[i : i + 37])))
    assert got_ours == got_ref and len(got_ours) > 200
    assert ours.stats == ref.stats


def test_watchdog_stops_the_motors_when_sensor_data_stops_on_a_live_link():
    """The link stays up but the Create goes quiet (its stream paused, as after a mode change):
    after 0.5 s of clock time without a frame the watchdog sends Drive 0 and the robot stops."""
    from runtime.protocols import create_oi as oi

    async def body(create, clock, sim, bus):
        wd = Watchdog(create, clock, bus, timeout_s=0.5, period_s=0.05)
        wd_task = asyncio.ensure_future(wd.run())
        create.straight(200)
        await clock.sleep(1.0)
        assert not wd.stale and wd.trips == 0  # data flowing: no trip
        create.port.write(oi.pause_resume_stream(False))  # the Create goes quiet
        while not wd.stale and clock.now() < 5.0:
            await clock.sleep(0.01)
        t_trip = clock.now()
        last_frame = create.last_frame_t
        await clock.sleep(0.5)  # the robot decelerates (about 1 cm from 0.2 m/s)
        x0 = sim.truth_pose()[0]
        await clock.sleep(1.0)
        x1 = sim.truth_pose()[0]
        wd_task.cancel()
        return wd.trips, t_trip - last_frame, x1 - x0, create.velocity

    trips, quiet_s, moved, velocity = run_with_create(SimConfig(), body)
    assert trips == 1
    assert 0.5 <= quiet_s <= 0.5 + 0.05 + 0.05  # timeout, one watchdog period, the poll step
    assert velocity == 0
    assert abs(moved) < 0.002  # really stopped (it took the Drive 0); else 0.2 m in 1 s


def test_no_motion_before_the_first_valid_frame_nor_while_data_is_stale():
    """The driver itself refuses to drive blind: Drive 0 goes out instead."""
    from runtime.protocols import create_oi as oi

    async def body(create, clock, sim, bus):
        drives = []
        create.last_frame_t = -1.0  # as before any frame arrived
        ok_blind = create.straight(200)
        v_blind = create.velocity
        await clock.sleep(0.1)  # frames flow again (the stream is on)
        ok_fresh = create.straight(200)
        v_fresh = create.velocity
        create.port.write(oi.pause_resume_stream(False))  # the Create goes quiet
        await clock.sleep(0.8)
        ok_stale = create.straight(200)
        drives.append(create.velocity)
        return ok_blind, v_blind, ok_fresh, v_fresh, ok_stale, drives, create.blind_refusals

    ok_blind, v_blind, ok_fresh, v_fresh, ok_stale, drives, refusals = run_with_create(
        SimConfig(), body
    )
    assert (ok_blind, v_blind) == (False, 0)
    assert (ok_fresh, v_fresh) == (True, 200)
    assert ok_stale is False and drives == [0]
    assert refusals == 2


@pytest.mark.parametrize("checks", [False, True], ids=["own-task", "shared-checks"])
def test_a_create_gone_quiet_gets_start_and_stream_again_then_the_driver_gives_up(checks):
    from runtime.protocols import create_oi as oi

    async def body(create, clock, sim, bus):
        create.restart_attempts = 3
        await clock.sleep(0.5)
        n = create.frames
        sim.create.mode = oi.Mode.OFF  # a brown-out reset: Off mode, the stream forgotten
        sim.create.stream_ids = ()
        await clock.sleep(2.0)
        recovered = create.frames > n and create.restarts == 1 and not create.lost
        # Now a Create that never answers: every restart is ignored.
        sim.create.feed = lambda data: None
        sim.create.stream_ids = ()
        t0 = clock.now()
        while not create.lost and clock.now() < t0 + 20:
            await clock.sleep(0.1)
        return recovered, create.lost, create.lost_reason, clock.now() - t0, create.restarts

    recovered, lost, reason, took, restarts = run_with_create(SimConfig(), body, checks=checks)
    assert recovered  # the reset Create streams again after one Start + Safe + Stream
    assert lost and "no valid sensor data" in reason and "re-sent 3 times" in reason
    assert restarts == 1 + 3
    assert took < (3 + 1) * 1.0 + 0.5  # restart_after_s apart, then one more silent second


def test_query_replies_that_no_create_could_send_are_not_taken_for_data():
    import numpy as np

    from runtime.drivers.create import QUERY_REPLY_LEN

    async def body(create, clock, sim, bus):
        rng = np.random.default_rng(5)
        accepted = 0
        for _ in range(2000):
            create._query_pending = True
            accepted += create._feed_query(rng.bytes(QUERY_REPLY_LEN))
        return accepted, create.query_corrupt

    accepted, corrupt = run_with_create(SimConfig(), body, sensors="query")
    assert accepted == 0 and corrupt == 2000


def test_the_supervisor_polls_at_the_same_instants_in_both_wirings():
    """Query List polling every 0.1 s, a lost link and its reconnect, then a period of its
    own (0.05 s, set between two grid points): the supervisor on the shared checks sends every
    Query List at the instant its own task did."""
    from runtime.protocols import create_oi as oi

    query = oi.query_list(SENSOR_IDS)

    async def body(create, clock, sim, bus):
        times = []
        write = create.port.write

        def spy(data):
            if data == query:
                times.append(round(clock.now(), 6))
            return write(data)

        create.port.write = spy
        create.set_polling(True, 0.1)
        while clock.now() < 3.02:
            await clock.sleep(0.01)
        create.set_polling(True, 0.05)
        while clock.now() < 4.0:
            await clock.sleep(0.01)
        return times, create.port.reconnects

    cfg = sim_config(disconnect_at_s=1.0, reconnect_after_s=1.0)
    own, own_reconnects = run_with_create(cfg, body, checks=False)
    shared, shared_reconnects = run_with_create(cfg, body, checks=True)
    assert own_reconnects == shared_reconnects == 1
    assert len(own) > 30
    assert shared == own
