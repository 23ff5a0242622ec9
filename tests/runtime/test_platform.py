"""The platform seam: the simulator and the robot offer the same interface (ports, cameras, clock,
``run``, ``close``), each schedules the I/O its own way, and the run's counters come from what
:class:`RunStats` was told.  The whole runs through each platform are in test_run_sim.py and
test_run_hardware_path.py; here each platform is driven on its own."""

import ast
import asyncio
import inspect
import os
import tty
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from placement.placement_file import load_placement
from runtime.bus import Bus
from runtime.clock import SimClock, WallClock
from runtime.messages import (
    CreateSensors,
    FilterEstimate,
    GroundTruth,
    GyroSample,
    LogLine,
    TagDetections,
)
from runtime.pipeline import session
from runtime.pipeline.short_site import write_short_site
from runtime.platform import HardwarePlatform, Platform, RunStats, SimPlatform
from runtime.robot_config import RobotConfig, default_robot_config


@pytest.fixture(scope="module")
def placement(tmp_path_factory):
    return load_placement(write_short_site(tmp_path_factory.mktemp("site")))


@pytest.fixture
def sim_platform(placement):
    robot = default_robot_config()
    p = SimPlatform(placement.site, placement, robot.rig(), Bus(), max_sim_s=60.0)
    yield p
    p.close()


def _protocol_methods() -> list[str]:
    return [n for n, v in vars(Platform).items() if inspect.isfunction(v) and not n.startswith("_")]


def test_both_platforms_offer_the_whole_protocol_with_the_same_signatures(sim_platform):
    hw = HardwarePlatform(default_robot_config())
    assert isinstance(sim_platform, Platform) and isinstance(hw, Platform)
    assert {"serial_port", "serve", "cameras", "run", "close"} <= set(_protocol_methods())
    for name in _protocol_methods():
        want = list(inspect.signature(getattr(Platform, name)).parameters)
        for p in (sim_platform, hw):
            got = ["self", *inspect.signature(getattr(p, name)).parameters]
            assert got == want, (type(p).__name__, name)
    assert (sim_platform.name, hw.name) == ("sim", "hardware")
    assert isinstance(sim_platform.clock, SimClock) and isinstance(hw.clock, WallClock)
    # Only the simulator knows the truth; only an operator measures by hand.
    assert sim_platform.truth is not None and hw.truth is None
    assert sim_platform.measure is None
    assert hw.measure is None and HardwarePlatform(default_robot_config(), True).measure


def test_the_simulator_moves_its_clock_and_reads_the_ports_in_lock_step(sim_platform):
    p = sim_platform
    port = p.serial_port("gyro", default_robot_config().gyro.baud)
    assert port.path == p.robot.gyro_port_path
    read: list[bytes] = []
    p.serve(port, lambda: read.append(port.read_available()) or 0)
    steps = []
    truths = []
    p.bus.taps.append(lambda m: truths.append(m.t) if isinstance(m, GroundTruth) else None)

    async def main():
        port.open()  # the emulated Nano boots (about 1.5 s) and starts streaming
        await p.clock.sleep(2.5)
        return p.clock.now()

    async def go():
        task = asyncio.ensure_future(main())
        beside = [asyncio.ensure_future(c) for c in p.background()]
        try:
            return await p.run(task, lambda: steps.append(1)), task.result()
        finally:
            for b in beside:
                b.cancel()

    cut, t_end = asyncio.run(go())
    port.close()
    assert cut == [] and t_end == pytest.approx(2.5)
    assert b"".join(read) and port.bytes_read == sum(map(len, read))  # the pump polled it
    t = p.timings()
    assert t["pump_ticks"] * p.tick_s == pytest.approx(2.5) and t["pump_steps"] == len(steps)
    assert truths == pytest.approx([0.1 * i for i in range(len(truths))]) and len(truths) >= 25
    assert len(p.cameras(lambda *a: None)) == len(p.rig)


def test_the_simulated_time_limit_cuts_the_run_short_and_says_so(placement):
    p = SimPlatform(placement.site, placement, default_robot_config().rig(), Bus(), max_sim_s=0.5)

    async def go():
        task = asyncio.ensure_future(p.clock.sleep(10.0))
        return await p.run(task, lambda: None), task

    try:
        cut, task = asyncio.run(go())
    finally:
        p.close()
    assert cut == ["simulated time limit 0.5 s"] and task.cancelled()
    assert p.clock.now() == pytest.approx(0.5)


def test_hardware_reads_a_port_when_its_bytes_arrive(tmp_path):
    master, slave = os.openpty()
    tty.setraw(slave)
    d = default_robot_config().model_dump()
    d["create"]["port"] = os.ttyname(slave)
    for i, c in enumerate(d["cameras"]):
        c["device"] = str(tmp_path / f"no-such-video{i}")
    p = HardwarePlatform(RobotConfig.model_validate(d))
    got = bytearray()
    status = []

    async def go():
        port = p.serial_port("create", 57600)
        arrived = asyncio.Event()

        def poll() -> int:  # called by the event loop only: nobody else reads the port
            got.extend(port.read_available())
            if len(got) >= 5:
                arrived.set()
            return 0

        p.serve(port, poll)

        async def main():
            port.open()
            os.write(master, b"hello")
            await asyncio.wait_for(arrived.wait(), 10.0)
            port.close()

        task = asyncio.ensure_future(main())
        cut = await p.run(task, lambda: status.append(1))
        task.result()
        return cut

    try:
        cut = asyncio.run(go())
        cams = p.cameras(lambda *a: None)
        try:
            assert len(cams) == 5 and not any(c.up for c in cams)
        finally:
            for c in cams:
                c.close()
    finally:
        os.close(master)
        os.close(slave)
    assert cut == [] and bytes(got) == b"hello"
    assert status  # the status loop ticked while the run was on
    assert p.timings() == {}


def _est(timing: dict) -> FilterEstimate:
    return FilterEstimate(0.0, "f", np.zeros(3), np.eye(3), 1.0, 0.0, timing_ms=timing)


def test_run_stats_count_from_the_messages_and_the_loop_events():
    walls = iter([10.0, 12.5, 20.0, 21.0, 22.0])
    cpus = iter([1.0, 4.25])
    stats = RunStats(wall0=9.0, wall=lambda: next(walls), cpu=lambda: next(cpus))
    sensors = CreateSensors(0.0, False, False, False, 0, 0, 2)
    msgs = [
        sensors,
        GyroSample(0.0, 1, 0.0, 0, 25.0),
        sensors,
        TagDetections(0.1, 0, 0, (), latency_s=0.010),
        TagDetections(0.1, 1, 0, (), latency_s=0.030),
        TagDetections(0.1, 2, 0, (), latency_s=0.020),
        _est({"predict": 1.0, "update": 2.0}),
        _est({"predict": 3.0}),
        LogLine(0.2, "info", "x", "y"),
        sensors,
        GyroSample(0.3, 2, 0.0, 0, 25.0),
    ]
    stats.loop_started()  # wall 10.0, cpu 1.0
    for m in msgs:
        stats.tap(m)
    stats.loop_ended()  # wall 12.5, cpu 4.25
    create = SimpleNamespace(
        corrupt_frames=4,
        parser=SimpleNamespace(stats=SimpleNamespace(skipped_bytes=7)),
        port=SimpleNamespace(reconnects=1),
        polling=True,
        restarts=2,
        blind_refusals=3,
    )
    cams = [
        SimpleNamespace(index=0, frames=5, failures=0, reopens=0),
        SimpleNamespace(index=1, frames=2, failures=3, reopens=1),
    ]
    observer = SimpleNamespace(snapshots=2, detect_s=[0.004, 0.002], encode_s=[])
    c = stats.counters(create, None, SimpleNamespace(trips=1), observer, cams)
    assert c == {
        "create_frames": 3,
        "create_corrupt_frames": 4,
        "create_skipped_bytes": 7,
        "create_reconnects": 1,
        "create_polling": True,
        "create_restarts": 2,
        "create_blind_refusals": 3,
        "gyro_samples": 2,
        "gyro_bad_lines": 0,
        "gyro_reconnects": 0,
        "watchdog_trips": 1,
        "snapshots": 2,
        "frames": 7,
        "camera_failures": {1: 3},
        "camera_reopens": {1: 1},
        "bus_published": len(msgs),
    }
    t = stats.timings(observer, {"pump_ticks": 9})
    assert t == {
        "startup_s": 1.0,
        "run_wall_s": 2.5,
        "run_cpu_s": 3.25,
        "detect_ms_median": 3.0,
        "encode_ms_median": None,
        "frame_to_detection_ms_median": 20.0,
        "filter_predict_ms_median": 2.0,
        "filter_update_ms_median": 2.0,
        "pump_ticks": 9,
    }
    assert list(t)[-1] == "pump_ticks"  # the scheduler's figures come last, as in the summary
    assert stats.loop_wall_s() == 2.5 and stats.wall_s() == 11.0  # wall 20.0 - 9.0


def test_a_bus_tap_counts_what_the_bus_counts():
    bus, stats = Bus(), RunStats()
    bus.taps.append(stats.tap)
    bus.subscribe("slow", maxsize=1)  # drops do not hide a message from the count
    for i in range(5):
        bus.publish(LogLine(float(i), "info", "t", "x"))
    assert stats.published == bus.published == 5


def test_the_run_wiring_has_no_simulation_branch():
    tree = ast.parse(Path(session.__file__).read_text())
    run = next(n for n in tree.body if getattr(n, "name", "") == "_run")
    branches = [
        ast.unparse(n.test)
        for n in ast.walk(run)
        if isinstance(n, (ast.If, ast.IfExp)) and "sim" in ast.unparse(n.test)
    ]
    assert branches == []
    assert run.end_lineno - run.lineno + 1 <= 80
