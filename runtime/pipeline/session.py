"""One run of the robot: devices, bus, detection pool, filter, navigator and recorders, wired up.

``await run_session(opts)`` runs the thesis's waypoint procedure and returns a
:class:`RunReport`.  The wiring is the same in simulation (``opts.sim``) and on hardware; the two
differ only behind the :class:`~runtime.platform.base.Platform`: its serial ports, cameras and
clock, and how it schedules their I/O (the simulator's lock-step pump, or the event loop's
readers).  :class:`~runtime.platform.run_stats.RunStats` collects the summary's counters.

Stopping is layered so the motors stop whatever happens: the executor stops after every motion
and on every exit path; :func:`run_session` sends Drive 0 in its ``finally``; SIGINT/SIGTERM
cancel the run (which runs that ``finally``); the watchdog stops the robot when sensor data stops;
the Create driver stops on a wheel drop.
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
import signal
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from runtime.bus import Bus
from runtime.drivers.create import CreateDriver
from runtime.drivers.gyro import GyroDriver
from runtime.localization.config import DEFAULT_FILTER
from runtime.messages import LogLine
from runtime.navigation.executor import Executor, RunOutcome
from runtime.navigation.procedure import Navigator
from runtime.periodic import PeriodicChecks
from runtime.pipeline.jobs import JobPool
from runtime.pipeline.observer import Observer
from runtime.pipeline.odometry import OdometryFuser
from runtime.pipeline.robot_drivers import build_drivers, start_heading
from runtime.pipeline.sinks import RecordingSinks
from runtime.pipeline.watchdog import Watchdog
from runtime.platform import HardwarePlatform, Platform, RunStats, SimPlatform
from runtime.robot_config import RobotConfig

log = logging.getLogger(__name__)


@dataclass
class RunOptions:
    placement: object  # placement.Placement
    robot: RobotConfig
    # The library default is robot-run's (DEFAULT_FILTER), so a caller that names no filter gets
    # the filter the product ships, not the thesis's baseline.
    filter_config: object = DEFAULT_FILTER  # name, dict, path or FilterConfig
    filter_name: str = DEFAULT_FILTER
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


class _Sinks:
    """The recorder and the Rerun logger (either may be missing): in a child process
    (``sink_mode="process"``, the default) or on a thread (``"thread"``)."""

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
            self.stats.update(st)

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
    rs = RecordingSinks(specs, opts.sink_mode)
    bus.taps.append(rs.tap)
    sinks.threads.append(rs)
    return sinks


def _platform(opts: RunOptions, rig, bus: Bus, jobs: JobPool) -> Platform:
    """The one place where simulation and hardware part ways: everything else is the same."""
    if opts.sim:
        return SimPlatform(
            opts.placement.site, opts.placement, rig, bus, jobs,
            sim_config=opts.sim_config, seed=opts.seed, camera_unplug=opts.camera_unplug,
            tick_s=opts.tick_s, realtime=opts.realtime, max_sim_s=opts.max_sim_s,
        )  # fmt: skip
    return HardwarePlatform(opts.robot, measure=opts.measure)


def _drivers(
    robot: RobotConfig, platform: Platform, bus: Bus
) -> tuple[CreateDriver, GyroDriver | None, PeriodicChecks]:
    """The Create's driver and the gyro's (None if the robot has none), on the platform's
    ports, and the periodic checks their supervisors share (a 0.1 s grid, to be run)."""
    checks = PeriodicChecks(platform.clock)
    gyro_port = platform.serial_port("gyro", robot.gyro.baud) if robot.gyro.enabled else None
    create_port = platform.serial_port("create", robot.create.baud)
    create, gyro = build_drivers(robot, create_port, gyro_port, platform.clock, bus, checks)
    platform.serve(create.port, create.poll)
    if gyro is not None:
        platform.serve(gyro.port, gyro.poll)
    return create, gyro, checks


def _camera_log(bus: Bus, clock) -> Callable[[str, str], None]:
    def on_log(level: str, text: str) -> None:
        bus.publish(LogLine(clock.now(), level, "camera", text))

    return on_log


def _detectors(robot: RobotConfig) -> list:
    from codec import Detector

    d = robot.detector
    return [
        Detector(d.family, robot.detector_profile(i), d.strict, **d.params)
        for i in range(len(robot.cameras))
    ]


def _status_reporter(status, nav: Navigator, clock, executor: Executor) -> Callable[[], None]:
    """``status()`` for the platform's run loop: calls ``status`` at most twice per wall second."""
    if status is None:
        return lambda: None
    t0 = time.perf_counter()  # the status line's speed: simulated s per wall s of the run
    last = [0.0]

    def tick() -> None:
        now = time.perf_counter()
        if now - last[0] < 0.5:
            return
        last[0] = now
        st = nav.state
        action = executor.current_action
        status(
            {
                "waypoint": st.waypoint,
                "waypoints": len(nav.waypoints),
                "legs": st.legs,
                "bumps": st.bumps,
                "observations": st.observations,
                "sim_s": clock.now(),
                "wall_s": now - t0,
                "action": type(action).__name__ if action is not None else "start",
            }
        )

    return tick


def _install_signals(interrupted: list[str], create: CreateDriver, main: asyncio.Task) -> list:
    """SIGINT and SIGTERM stop the motors and cancel the run, saying why in ``interrupted``."""
    loop = asyncio.get_running_loop()

    def on_signal(name: str) -> None:
        interrupted.append(name)
        create.stop()
        main.cancel()

    installed = []
    for sig in (signal.SIGINT, signal.SIGTERM):
        with contextlib.suppress(NotImplementedError, RuntimeError, ValueError):
            loop.add_signal_handler(sig, on_signal, sig.name)
            installed.append(sig)
    return installed


async def _close_devices(create, gyro, cameras, jobs, sinks: _Sinks, platform: Platform) -> None:
    """After the motors stopped: the drivers' tasks, the recorders, the cameras, the ports."""
    for drv in (create, gyro):
        if drv is not None:
            drv.cancel_tasks()
    await asyncio.get_running_loop().run_in_executor(None, sinks.close)
    for cam in cameras:
        cam.close()
    jobs.shutdown()
    with contextlib.suppress(Exception):
        await create.close()
    if gyro is not None:
        with contextlib.suppress(Exception):
            await gyro.close()
    platform.close()


async def run_session(opts: RunOptions) -> RunReport:
    stats = RunStats()
    placement = opts.placement
    site = placement.site
    robot = opts.robot
    rig = robot.rig()
    bus = Bus()
    bus.taps.append(stats.tap)  # first: it counts every message, whatever a later tap does
    # First: the recording process starts (and imports) while the robot is being set up.
    sinks = _start_sinks(opts, bus, site, rig)
    try:
        return await _run(opts, bus, sinks, rig, stats)
    except BaseException:
        if not sinks.closed:
            sinks.close()
        raise


def _timings(stats: RunStats, observer, cameras, platform: Platform, sinks: _Sinks) -> dict:
    """The summary's timings, and where the time went stage by stage (the run's benchmark)."""
    stages = stats.stages(observer, cameras, getattr(platform, "pump", None), sinks)
    return {**stats.timings(observer, platform.timings()), "stages": stages}


async def _run(opts: RunOptions, bus: Bus, sinks, rig, stats: RunStats) -> RunReport:
    from runtime.localization import make_filter

    placement, site, robot = opts.placement, opts.placement.site, opts.robot
    jobs = JobPool(robot.detector.workers)
    platform = _platform(opts, rig, bus, jobs)
    clock = platform.clock
    create, gyro, checks = _drivers(robot, platform, bus)
    odom = OdometryFuser(gyro, bus)
    create.listeners.append(odom.on_create)
    watchdog = Watchdog(create, clock, bus, timeout_s=robot.watchdog_s)
    cameras = platform.cameras(_camera_log(bus, clock))
    observer = Observer(
        cameras, _detectors(robot), jobs, bus, clock,
        jpeg_quality=robot.detector.jpeg_quality, record_frames=opts.record_frames,
    )  # fmt: skip
    filt = make_filter(
        opts.filter_config, site, placement.markers, seed=opts.seed, truth=platform.truth
    )
    filt.reset(site.start)
    waypoints = site.waypoints if opts.route_limit is None else site.waypoints[: opts.route_limit]
    nav = Navigator(waypoints, robot.navigation.params())
    executor = Executor(
        nav, create, odom, filt, observer, clock, bus, rig,
        filter_name=opts.filter_name, motion=robot.motion.params(), truth=platform.truth,
        measure=platform.measure, watchdog=watchdog,
    )  # fmt: skip
    background: list[asyncio.Task] = []
    interrupted: list[str] = []

    async def main() -> RunOutcome:
        background.extend(asyncio.ensure_future(c) for c in [*platform.background(), checks.run()])
        await create.start()
        background.extend(watchdog.supervise(checks))
        background.extend(await start_heading(gyro, create, clock, bus, checks))
        return await executor.run()

    main_task = asyncio.ensure_future(main())
    installed = _install_signals(interrupted, create, main_task) if opts.handle_signals else []
    status = _status_reporter(opts.status, nav, clock, executor)
    outcome: RunOutcome | None = None
    stats.loop_started()
    try:
        interrupted.extend(await platform.run(main_task, status))
        stats.loop_ended()
        try:
            outcome = main_task.result()
        except asyncio.CancelledError:
            outcome = executor.interrupted(f"interrupted ({', '.join(interrupted)})")
            bus.publish(LogLine(clock.now(), "warn", "run", outcome.reason))
    finally:
        create.stop()  # Drive 0 whatever happened
        platform.deliver_stop()
        for t in background:
            t.cancel()
        for sig in installed:
            asyncio.get_running_loop().remove_signal_handler(sig)
        if not main_task.done():
            main_task.cancel()
            with contextlib.suppress(BaseException):
                await main_task
        await _close_devices(create, gyro, cameras, jobs, sinks, platform)

    counters = stats.counters(create, gyro, watchdog, observer, cameras)
    if sinks.mcap is not None:
        counters["mcap_messages"] = sinks.counts()
    counters["sinks"] = sinks.stats
    sim_s, loop_wall = clock.now(), stats.loop_wall_s()
    return RunReport(
        outcome=outcome, filter_name=opts.filter_name, seed=opts.seed, sim=opts.sim,
        wall_s=stats.wall_s(), sim_s=sim_s,
        realtime_factor=sim_s / loop_wall if loop_wall > 0 else float("nan"),
        mcap_path=str(opts.mcap_path) if sinks.mcap is not None else None,
        rrd_path=str(opts.rrd_path) if sinks.rerun is not None and opts.rrd_path else None,
        drops={**bus.drops(), **sinks.dropped()},
        counters=counters,
        timings=_timings(stats, observer, cameras, platform, sinks),
        estimates=list(executor.estimate_log), interrupted=", ".join(interrupted) or None,
        fault=create.lost_reason if create.lost else None,
    )  # fmt: skip
