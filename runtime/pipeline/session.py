"""One run of the robot: devices, bus, detection pool, filter, navigator and recorders, wired up.

``await run_session(opts)`` runs the thesis's waypoint procedure and returns a
:class:`RunReport`.  In simulation (``opts.sim``) the devices are a :class:`SimRobot` behind two
pseudo-terminals plus the simulator's cameras, the clock is a :class:`SimClock` and the
:class:`~runtime.lockstep.LockstepPump` moves time; on hardware the same drivers open the robot
file's ports and webcams and the clock is the wall clock.

Stopping is layered so the motors stop whatever happens: the executor stops after every motion
and on every exit path; :func:`run_session` sends Drive 0 in its ``finally``; SIGINT/SIGTERM
cancel the run (which runs that ``finally``); the watchdog stops the robot when sensor data stops;
the Create driver stops on a wheel drop.
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
import math
import signal
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from serial import SerialException

from runtime.bus import Bus
from runtime.clock import SimClock, WallClock, sleep_aligned
from runtime.drivers.camera import SimCameraDevice, ThreadedCamera
from runtime.drivers.create import CreateDriver
from runtime.drivers.gyro import GyroDriver
from runtime.drivers.serial_port import CountingSerial
from runtime.lockstep import LockstepPump, PumpedPort
from runtime.messages import GroundTruth, LogLine
from runtime.navigation.executor import Executor, RunOutcome
from runtime.navigation.procedure import Navigator
from runtime.pipeline.jobs import JobPool
from runtime.pipeline.observer import Observer
from runtime.pipeline.odometry import OdometryFuser, angle_fallback
from runtime.pipeline.sinks import ProcessSinks, ThreadedSink
from runtime.pipeline.watchdog import Watchdog
from runtime.robot_config import RobotConfig

log = logging.getLogger(__name__)


@dataclass
class RunOptions:
    placement: object  # placement.Placement
    robot: RobotConfig
    filter_config: object = "thesis"  # name, dict, path or FilterConfig
    filter_name: str = "thesis"
    seed: int = 0
    sim: bool = True
    sim_config: object = None  # runtime.sim.config.SimConfig
    camera_unplug: dict = field(default_factory=dict)  # {camera index: (t_unplug, t_replug|None)}
    realtime: bool = False
    tick_s: float = 0.005
    mcap_path: Path | None = None
    rrd_path: Path | None = None
    rerun: str = "file"  # file | spawn | connect | off
    rerun_url: str | None = None
    attachments: dict = field(default_factory=dict)
    measure: bool = False
    max_sim_s: float | None = None  # safety bound on simulated time
    status: Callable[[dict], None] | None = None  # called about twice per wall second
    route_limit: int | None = None  # use only the first N waypoints (tests, short runs)
    record_frames: bool = True
    handle_signals: bool = True
    sink_mode: str = "process"  # process | thread: where the recorder and Rerun logger run
    foxglove: tuple[str, int] | None = None  # (host, port): serve the run live to Foxglove


@dataclass
class RunReport:
    outcome: RunOutcome
    filter_name: str
    seed: int
    sim: bool
    wall_s: float
    sim_s: float
    realtime_factor: float
    mcap_path: str | None = None
    rrd_path: str | None = None
    drops: dict = field(default_factory=dict)
    counters: dict = field(default_factory=dict)
    timings: dict = field(default_factory=dict)
    estimates: list = field(default_factory=list)
    interrupted: str | None = None
    # A device failure that ended the run (the Create silent or its link gone for good): a
    # runtime error, not a run that failed as the thesis defines it.
    fault: str | None = None


def _median_ms(xs) -> float | None:
    return round(float(np.median(xs)) * 1000.0, 3) if len(xs) else None


class _Sinks:
    """The recorder and the Rerun logger (either may be missing): in a child process
    (``sink_mode="process"``, the default) or each on its own thread (``"thread"``)."""

    def __init__(self) -> None:
        self.mcap = None  # truthy when an MCAP is being written
        self.rerun = None
        self.threads: list = []
        self.stats: dict = {}

    closed = False

    def close(self) -> None:
        self.closed = True
        for t in self.threads:
            try:
                st = t.close()
            except Exception as err:  # noqa: BLE001 -- a sink failing must not hide the run
                log.error("closing the %s sink failed: %s", getattr(t, "name", "?"), err)
                continue
            if isinstance(t, ProcessSinks):
                self.stats.update(st)
            else:
                self.stats[t.name] = st

    def dropped(self) -> dict:
        out = {}
        for t in self.threads:
            if t.dropped:
                out[getattr(t, "name", "sinks")] = t.dropped
        return out

    def counts(self) -> dict:
        st = self.stats.get("mcap", {})
        return dict(st.get("topics", {})) if isinstance(st, dict) else {}


def _start_sinks(opts: RunOptions, bus: Bus, site, rig) -> _Sinks:
    from runtime.pipeline import sinks as sk

    sinks = _Sinks()
    meta = {
        "filter": opts.filter_name,
        "seed": str(opts.seed),
        "mode": "sim" if opts.sim else "hardware",
        "robot": opts.robot.name,
    }
    specs: dict = {}
    if opts.mcap_path is not None:
        specs["mcap"] = (
            sk.make_mcap,
            (opts.mcap_path, site, opts.placement, rig, dict(opts.attachments), meta),
        )
    if opts.rerun != "off":
        if opts.rerun == "file":
            target = f"save:{opts.rrd_path}" if opts.rrd_path is not None else "off"
        elif opts.rerun == "connect":
            target = f"connect:{opts.rerun_url}" if opts.rerun_url else "connect"
        else:
            target = opts.rerun
        if target != "off":
            # spawn/connect keep the .rrd too (rrd_path set): the live view leaves its file
            also = str(opts.rrd_path) if opts.rerun != "file" and opts.rrd_path else None
            specs["rerun"] = (sk.make_rerun, (target, site, opts.placement, rig, also))
    if opts.foxglove is not None:
        specs["foxglove"] = (sk.make_foxglove, (*opts.foxglove, site, opts.placement, rig, meta))
    if not specs:
        return sinks
    sinks.mcap = "mcap" in specs or None
    sinks.rerun = "rerun" in specs or None
    if opts.sink_mode == "process":
        ps = ProcessSinks(specs)
        bus.taps.append(ps.tap)
        sinks.threads.append(ps)
        return sinks
    for name, (factory, args) in specs.items():
        obj = factory(*args)
        t = ThreadedSink(obj, name, flush_period_s=1.0 if name == "mcap" else None)
        bus.taps.append(t.tap)
        sinks.threads.append(t)
    return sinks


def _sim_cameras(opts: RunOptions, sim, rig, clock, on_log, jobs) -> list[SimCameraDevice]:
    from runtime.sim.camera_device import SimCamera

    devs = []
    for mount in rig:
        i = mount.index
        unplug = opts.camera_unplug.get(i)

        def factory(i=i, unplug=unplug):
            kw = {}
            if unplug is not None:
                kw["unplug_at"] = unplug[0]
                if len(unplug) > 1 and unplug[1] is not None:
                    kw["replug_at"] = unplug[1]
            return SimCamera(sim, rig, i, seed=opts.seed, **kw)

        devs.append(SimCameraDevice(i, factory, clock, on_log=on_log, pool=jobs))
    return devs


def _hw_cameras(robot: RobotConfig, clock, on_log) -> list[ThreadedCamera]:
    devs = []
    for i, c in enumerate(robot.cameras):
        cam = ThreadedCamera(i, c.device, clock, c.width, c.height, c.fps, on_log=on_log)
        cam.start()
        devs.append(cam)
    return devs


def _detectors(robot: RobotConfig) -> list:
    from codec import Detector

    d = robot.detector
    return [
        Detector(d.family, robot.detector_profile(i), d.strict, **d.params)
        for i in range(len(robot.cameras))
    ]


async def _ask_operator(i: int) -> float | None:
    """Hardware ``--measure``: pause and ask for the hand-measured distance to waypoint i."""
    loop = asyncio.get_running_loop()
    prompt = f"\nwaypoint {i}: measured distance to the waypoint in metres (empty: skip)? "
    while True:
        text = await loop.run_in_executor(None, input, prompt)
        text = text.strip()
        if not text:
            return None
        try:
            v = float(text)
        except ValueError:
            continue
        if math.isfinite(v) and v >= 0:
            return v


async def run_session(opts: RunOptions) -> RunReport:
    wall0 = time.perf_counter()
    placement = opts.placement
    site = placement.site
    robot = opts.robot
    rig = robot.rig()
    bus = Bus()
    # First: the recording process starts (and imports) while the robot is being set up.
    sinks = _start_sinks(opts, bus, site, rig)
    try:
        return await _run(opts, bus, sinks, rig, wall0)
    except BaseException:
        if not sinks.closed:
            sinks.close()
        raise


async def _run(opts: RunOptions, bus: Bus, sinks, rig, wall0: float) -> RunReport:
    from runtime.localization import make_filter

    placement = opts.placement
    site = placement.site
    robot = opts.robot
    clock = SimClock() if opts.sim else WallClock()
    jobs = JobPool(robot.detector.workers)

    def on_log(level: str, text: str) -> None:
        bus.publish(LogLine(clock.now(), level, "camera", text))

    sim = None
    if opts.sim:
        from runtime.sim.robot import SimRobot

        sim = SimRobot(site, placement, opts.sim_config, seed=opts.seed)
        create_path, gyro_path = sim.create_port_path, sim.gyro_port_path
    else:
        create_path, gyro_path = robot.create.port, robot.gyro.port

    create_port = CountingSerial(create_path, robot.create.baud, "create")
    create = CreateDriver(
        create_port,
        clock,
        bus,
        mode=robot.create.mode,
        sensors=robot.create.sensors,
        reconnect_attempts=robot.create.reconnect_attempts,
        fresh_s=robot.watchdog_s,
        restart_attempts=robot.create.restart_attempts,
    )
    gyro = None
    if robot.gyro.enabled:
        gyro_port = CountingSerial(gyro_path, robot.gyro.baud, "gyro")
        gyro = GyroDriver(
            gyro_port,
            clock,
            bus,
            calibration_s=robot.gyro.calibration_s,
            reconnect_attempts=robot.gyro.reconnect_attempts,
        )
    odom = OdometryFuser(gyro, bus)
    create.listeners.append(odom.on_create)
    watchdog = Watchdog(create, clock, bus, timeout_s=robot.watchdog_s)

    cameras = (
        _sim_cameras(opts, sim, rig, clock, on_log, jobs)
        if opts.sim
        else _hw_cameras(robot, clock, on_log)
    )
    observer = Observer(
        cameras,
        _detectors(robot),
        jobs,
        bus,
        clock,
        jpeg_quality=robot.detector.jpeg_quality,
        record_frames=opts.record_frames,
    )
    filt = make_filter(
        opts.filter_config, site, placement.markers, seed=opts.seed,
        truth=sim.truth_pose if sim is not None else None,
    )  # fmt: skip
    filt.reset(site.start)
    waypoints = site.waypoints if opts.route_limit is None else site.waypoints[: opts.route_limit]
    nav = Navigator(waypoints, robot.navigation.params())
    executor = Executor(
        nav,
        create,
        odom,
        filt,
        observer,
        clock,
        bus,
        rig,
        filter_name=opts.filter_name,
        motion=robot.motion.params(),
        truth=sim.truth_pose if sim is not None else None,
        measure=_ask_operator if (opts.measure and sim is None) else None,
        watchdog=watchdog,
    )

    background: list[asyncio.Task] = []
    interrupted: list[str] = []

    async def publish_truth() -> None:
        # Simulation only: the true pose at 10 Hz for the recording (never read by the robot).
        while True:
            x, y, th = sim.truth_pose()
            bus.publish(GroundTruth(clock.now(), float(x), float(y), float(th)))
            await sleep_aligned(clock, 0.1)

    async def main() -> RunOutcome:
        if sim is not None:
            background.append(asyncio.ensure_future(publish_truth()))
        await create.start()
        background.append(asyncio.ensure_future(watchdog.run()))
        if gyro is not None:
            try:
                await gyro.start()
            except (TimeoutError, OSError, SerialException) as err:
                bus.publish(
                    LogLine(
                        clock.now(), "warn", "gyro", f"no gyro ({err}); using the Create's angle"
                    )
                )
                gyro.calibrated = True  # nothing to calibrate: the fallback below takes over
            background.append(asyncio.ensure_future(angle_fallback(gyro, create, clock)))
        else:
            create.set_polling(True, 0.1)  # no gyro at all: the Create's angle, reported slowly
        return await executor.run()

    pump = None
    loop = asyncio.get_running_loop()
    main_task = asyncio.ensure_future(main())

    def _on_signal(name: str) -> None:
        interrupted.append(name)
        create.stop()
        main_task.cancel()

    installed = []
    if opts.handle_signals:
        for sig in (signal.SIGINT, signal.SIGTERM):
            with contextlib.suppress(NotImplementedError, RuntimeError, ValueError):
                loop.add_signal_handler(sig, _on_signal, sig.name)
                installed.append(sig)

    status_state = {"last": 0.0}

    def status_tick() -> None:
        if opts.status is None:
            return
        now = time.perf_counter()
        if now - status_state["last"] < 0.5:
            return
        status_state["last"] = now
        st = nav.state
        opts.status(
            {
                "waypoint": st.waypoint,
                "waypoints": len(nav.waypoints),
                "legs": st.legs,
                "bumps": st.bumps,
                "observations": st.observations,
                "sim_s": clock.now(),
                "wall_s": now - status_state.get("t0", wall0),
                "action": type(executor.current_action).__name__
                if executor.current_action is not None
                else "start",
            }
        )

    outcome: RunOutcome | None = None
    cpu1 = None
    t_loop0 = time.perf_counter()
    cpu0 = time.process_time()
    status_state["t0"] = t_loop0  # the status line's speed: simulated s per wall s of the run
    t_loop1 = None
    try:
        if sim is not None:
            ports = [PumpedPort("create", create_port, create.poll)]
            if gyro is not None:
                ports.append(PumpedPort("gyro", gyro.port, gyro.poll))
            pump = LockstepPump(
                sim, clock, ports, bus, jobs, tick=opts.tick_s, realtime=opts.realtime
            )

            # Bus subscribers of the recorder/logger are ours to wait for; nothing else.
            def done() -> bool:
                # Every pump step: status_tick keeps to its wall-clock rate itself.  (Counting
                # steps instead gave one line per 6-20 s with --realtime, where a step is one
                # control period of sim time and takes that long in wall time.)
                status_tick()
                return main_task.done()

            pump_task = asyncio.ensure_future(pump.run(done, max_sim_s=opts.max_sim_s))
            try:
                await asyncio.wait({main_task, pump_task}, return_when=asyncio.FIRST_COMPLETED)
            except asyncio.CancelledError:
                interrupted.append("cancelled")
                main_task.cancel()
            if pump_task.done() and not main_task.done():
                pump_task.result()  # raises PumpStalled
                main_task.cancel()  # max_sim_s reached
                interrupted.append(f"simulated time limit {opts.max_sim_s} s")
                # Let it finish cancelling: result() of a task still cancelling raises
                # InvalidStateError (``--max-sim-s`` ended a run in that one-line error).
                await asyncio.wait({main_task}, timeout=5.0)
            elif not pump_task.done():
                pump_task.cancel()
                with contextlib.suppress(asyncio.CancelledError):
                    await pump_task
        else:
            for drv in (create, gyro):
                if drv is not None:
                    # Event-driven reads on every (re)opened fd.
                    drv.port.on_open.append(lambda fd, d=drv: loop.add_reader(fd, d.poll))
                    drv.port.on_close.append(loop.remove_reader)

            async def status_loop():
                while True:
                    status_tick()
                    await asyncio.sleep(0.5)

            background.append(asyncio.ensure_future(status_loop()))
            with contextlib.suppress(asyncio.CancelledError):
                await asyncio.wait({main_task})
        t_loop1 = time.perf_counter()
        cpu1 = time.process_time()
        try:
            outcome = main_task.result()
        except asyncio.CancelledError:
            outcome = executor._outcome(
                False, f"interrupted ({', '.join(interrupted)})", nav.state.waypoint
            )
            bus.publish(LogLine(clock.now(), "warn", "run", outcome.reason))
    finally:
        create.stop()  # Drive 0 whatever happened
        if sim is not None:
            with contextlib.suppress(Exception):
                sim.poll_input()  # the emulator takes the stop before it is torn down
        for t in background:
            t.cancel()
        for sig in installed:
            loop.remove_signal_handler(sig)
        if not main_task.done():
            main_task.cancel()
            with contextlib.suppress(BaseException):
                await main_task
        for drv in (create, gyro):
            if drv is not None:
                for t in drv._tasks:
                    t.cancel()
        await asyncio.get_running_loop().run_in_executor(None, sinks.close)
        for cam in cameras:
            cam.close()
        jobs.shutdown()
        with contextlib.suppress(Exception):
            await create.close()
        if gyro is not None:
            with contextlib.suppress(Exception):
                await gyro.close()
        if sim is not None:
            sim.close()

    wall = time.perf_counter() - wall0
    loop_wall = (t_loop1 or time.perf_counter()) - t_loop0
    counters = {
        "create_frames": create.frames,
        "create_corrupt_frames": create.corrupt_frames,
        "create_skipped_bytes": create.parser.stats.skipped_bytes,
        "create_reconnects": create.port.reconnects,
        "create_polling": create.polling,
        "create_restarts": create.restarts,
        "create_blind_refusals": create.blind_refusals,
        "gyro_samples": gyro.samples if gyro else 0,
        "gyro_bad_lines": gyro.errors if gyro else 0,
        "gyro_reconnects": gyro.port.reconnects if gyro else 0,
        "watchdog_trips": watchdog.trips,
        "snapshots": observer.snapshots,
        "frames": sum(c.frames for c in cameras),
        "camera_failures": {c.index: c.failures for c in cameras if c.failures},
        "camera_reopens": {c.index: c.reopens for c in cameras if c.reopens},
        "bus_published": bus.published,
    }
    if sinks.mcap is not None:
        counters["mcap_messages"] = sinks.counts()
    counters["sinks"] = sinks.stats
    timings = {
        "startup_s": round(t_loop0 - wall0, 3),
        "run_wall_s": round(loop_wall, 3),
        # CPU seconds of this process (all its threads) in the run loop: what the run costs
        # independently of how busy the machine is.
        "run_cpu_s": round((cpu1 or time.process_time()) - cpu0, 3),
        "detect_ms_median": _median_ms(observer.detect_s),
        "encode_ms_median": _median_ms(observer.encode_s),
        "frame_to_detection_ms_median": _median_ms(observer.latency_s),
    }
    for key in ("predict", "update", "resample", "estimate"):
        xs = [ft[key] for ft in executor.filter_timing if key in ft]
        if xs:
            timings[f"filter_{key}_ms_median"] = round(float(np.median(xs)), 3)
    if pump is not None:
        ps = pump.stats
        timings.update(
            {
                "pump_ticks": ps.ticks,
                "pump_steps": ps.steps,
                "pump_drain_waits": ps.drain_waits,
                "pump_step_s": round(ps.step_s, 3),
                "pump_drain_s": round(ps.drain_s, 3),
                "pump_settle_s": round(ps.settle_s, 3),
            }
        )
    sim_s = clock.now()
    return RunReport(
        outcome=outcome,
        filter_name=opts.filter_name,
        seed=opts.seed,
        sim=opts.sim,
        wall_s=wall,
        sim_s=sim_s,
        realtime_factor=sim_s / loop_wall if loop_wall > 0 else float("nan"),
        mcap_path=str(opts.mcap_path) if sinks.mcap is not None else None,
        rrd_path=str(opts.rrd_path) if sinks.rerun is not None and opts.rrd_path else None,
        drops={**bus.drops(), **sinks.dropped()},
        counters=counters,
        timings=timings,
        estimates=list(executor.estimate_log),
        interrupted=", ".join(interrupted) or None,
        fault=create.lost_reason if create.lost else None,
    )
