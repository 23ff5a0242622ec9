"""The fast engine: ``robot-run``'s robot with a detection model in place of cameras + detector.

One call of :func:`simulate_run` is one run of the waypoint procedure, driven by the same
runtime code as ``robot-run`` (:func:`runtime.pipeline.session.run_session`):

* the :class:`~runtime.navigation.procedure.Navigator`, the
  :class:`~runtime.navigation.executor.Executor` (its one motion loop, its dispatch of the
  navigator's actions, its filter calls), the :class:`~runtime.pipeline.odometry.OdometryFuser`,
  the Create and gyro drivers (the gyro's bias calibration and integration), the watchdog and
  the gyro fallback, the :class:`~runtime.lockstep.LockstepPump` and the
  :class:`~runtime.clock.SimClock`, with the robot file's parameters
  (:func:`runtime.robot_config.default_robot_config` unless given);
* the world and the device models: :class:`~runtime.simscore.fast_robot.FastRobot` holds the
  simulator's World, Create emulator and gyro emulator, seeded as ``robot-run`` seeds them.

What differs, and only this:

* the sensor path: :class:`~runtime.simscore.observer.FastObserver` draws each snapshot from
  the detection model (:class:`~runtime.simscore.sensor.FastSensor`, the table fitted through
  the renderer and the real detector) instead of rendering five frames and detecting tags;
* the serial framing: stream frames and gyro lines reach the drivers as decoded values
  (:mod:`runtime.simscore.fast_robot`), not as bytes through pseudo-terminals;
* the physics step: ``physics_dt`` (default 30 ms, one control period; the Create's stream
  frame comes once per step, so every 30 ms instead of 15 ms) instead of the full simulator's
  5 ms; the gyro is still sampled every 10 ms.

``tests/runtime/test_engines_agree.py`` checks that the two engines agree statistically on
waypoints reached and waypoint error; ``python -m runtime.simscore.bench --engines`` reports
both and the speed ratio.
"""

from __future__ import annotations

import asyncio
import contextlib
import time
from dataclasses import dataclass, field

import numpy as np

from runtime.bus import Bus
from runtime.clock import SimClock
from runtime.lockstep import LockstepPump, PumpedPort
from runtime.navigation.executor import Executor, MotionParams, RunOutcome
from runtime.navigation.procedure import Navigator, NavParams
from runtime.periodic import PeriodicChecks
from runtime.pipeline.odometry import OdometryFuser
from runtime.pipeline.robot_drivers import build_drivers, start_heading
from runtime.pipeline.watchdog import Watchdog
from runtime.sim.config import SimConfig
from runtime.simscore.event_loop import new_event_loop
from runtime.simscore.fast_robot import FastRobot, UnframedLink
from runtime.simscore.observer import FastObserver

DEFAULT_PHYSICS_DT = 0.03
MAX_BATCH_S = 0.1  # the pump steps at most this far between wake-ups (robot-run: 20 x 5 ms)


@dataclass
class WaypointOutcome:
    index: int
    error_m: float | None
    bumps: int
    legs: int
    estimate: tuple[float, float, float] | None = None
    truth: tuple[float, float, float] | None = None


@dataclass
class SimRunResult:
    ok: bool
    reason: str
    failed_at: int
    reached: int  # waypoints reached, the start included (Tables E.1-E.6 count rows)
    n_waypoints: int
    waypoints: list[WaypointOutcome] = field(default_factory=list)
    bumps: int = 0
    legs: int = 0
    observations: int = 0
    sim_s: float = 0.0
    wall_s: float = 0.0
    filter_s: float = 0.0

    @property
    def errors(self) -> list[float | None]:
        return [w.error_m for w in self.waypoints]

    def to_dict(self, poses: bool = False) -> dict:
        """The run as a JSON row; ``poses``: each waypoint's estimate and true pose at arrival
        too (``runtime.compare.error_parts`` splits the error with them)."""
        out = {
            "ok": self.ok,
            "reason": self.reason,
            "failed_at": self.failed_at,
            "reached": self.reached,
            "n_waypoints": self.n_waypoints,
            "bumps": self.bumps,
            "legs": self.legs,
            "observations": self.observations,
            "sim_s": round(self.sim_s, 3),
            "wall_s": round(self.wall_s, 4),
            "filter_s": round(self.filter_s, 4),
            "waypoints": [
                {
                    "waypoint": w.index,
                    "error_m": None if w.error_m is None else round(w.error_m, 4),
                    "bumps": w.bumps,
                    "legs": w.legs,
                }
                for w in self.waypoints
            ],
        }
        if poses:
            for row, w in zip(out["waypoints"], self.waypoints):
                row["estimate"] = None if w.estimate is None else [float(v) for v in w.estimate]
                row["truth"] = None if w.truth is None else [float(v) for v in w.truth]
        return out


class _TimedFilter:
    """The filter, with the wall time spent in it summed (the benchmark's ``filter_s``)."""

    def __init__(self, filt) -> None:
        self._f = filt
        self.seconds = 0.0

    def _timed(self, fn, *a, **kw):
        t0 = time.perf_counter()
        try:
            return fn(*a, **kw)
        finally:
            self.seconds += time.perf_counter() - t0

    def predict(self, *a, **kw):
        return self._timed(self._f.predict, *a, **kw)

    def update(self, *a, **kw):
        return self._timed(self._f.update, *a, **kw)

    def update_bump(self, *a, **kw):
        return self._timed(self._f.update_bump, *a, **kw)

    def estimate(self):
        return self._timed(self._f.estimate)

    def __getattr__(self, name):
        return getattr(self._f, name)


def _result(outcome: RunOutcome, n_waypoints: int, sim_s: float, wall_s: float, filter_s: float):
    records = [
        WaypointOutcome(r.index, r.error_m, r.bumps, r.legs, r.estimate, r.truth)
        for r in outcome.waypoints
    ]
    return SimRunResult(
        ok=bool(outcome.ok),
        reason=outcome.reason,
        failed_at=int(outcome.failed_at),
        reached=sum(1 for r in records if r.error_m is not None),
        n_waypoints=n_waypoints,
        waypoints=records,
        bumps=outcome.bumps,
        legs=outcome.legs,
        observations=outcome.observations,
        sim_s=sim_s,
        wall_s=wall_s,
        filter_s=filter_s,
    )


def simulate_run(
    site,
    filt,
    sensor,
    rig,
    seed: int,
    sim_cfg: SimConfig | None = None,
    nav: NavParams | None = None,
    motion: MotionParams | None = None,
    physics_dt: float = DEFAULT_PHYSICS_DT,
    max_sim_s: float = 3600.0,
    waypoints=None,
    route_limit: int | None = None,
    world_hook: dict | None = None,
    robot=None,
    filter_name: str = "fast",
) -> SimRunResult:
    """One run; ``filt`` must already be reset at the site's start.  ``world_hook`` (a dict)
    receives the simulated robot as ``"world"`` (its ``truth_pose()``: the oracle filter).
    ``robot``: a :class:`~runtime.robot_config.RobotConfig` (default: the thesis robot, as
    ``robot-run``'s)."""
    wall0 = time.perf_counter()
    if robot is None:
        from runtime.robot_config import default_robot_config

        robot = default_robot_config()
    ss = np.random.SeedSequence([int(seed), 0x5C0E])
    sense_rng = np.random.Generator(np.random.SFC64(ss.spawn(2)[1]))
    sim = FastRobot(site, None, sim_cfg or SimConfig(), seed=int(seed), physics_dt=physics_dt)
    if world_hook is not None:
        world_hook["world"] = sim
    wps = site.waypoints if waypoints is None else waypoints
    if route_limit is not None:
        wps = wps[: max(2, int(route_limit))]
    timed = _TimedFilter(filt)
    loop = new_event_loop()  # no I/O polls: the devices are in this process
    try:
        outcome, n_wp, sim_s = loop.run_until_complete(
            _run(
                sim, robot, timed, sensor, rig, sense_rng, wps, nav, motion, max_sim_s, filter_name
            )
        )
    finally:
        loop.close()
    return _result(outcome, n_wp, sim_s, time.perf_counter() - wall0, timed.seconds)


async def _run(sim, robot, filt, sensor, rig, sense_rng, wps, nav, motion, max_sim_s, name):
    """The runtime side, wired as :func:`runtime.pipeline.session.run_session` wires it for a
    simulated run (no recorders, no status line, no signal handlers)."""
    clock = SimClock()
    bus = Bus()
    checks = PeriodicChecks(clock)  # the supervisors' shared 0.1 s grid, as robot-run's
    create, gyro = build_drivers(robot, sim.create_serial, sim.gyro_serial, clock, None, checks)
    odom = OdometryFuser(gyro, None)
    create.listeners.append(odom.on_create)
    watchdog = Watchdog(create, clock, None, timeout_s=robot.watchdog_s)
    observer = FastObserver(sensor, sim, clock, sense_rng, robot.detector.family)
    navigator = Navigator(wps, nav or robot.navigation.params())
    executor = Executor(
        navigator,
        create,
        odom,
        filt,
        observer,
        clock,
        bus,
        rig,
        filter_name=name,
        motion=motion or robot.motion.params(),
        truth=sim.truth_pose,
        watchdog=watchdog,
        publish_particles_every=1 << 30,  # particles are for the recording only
    )
    background: list[asyncio.Task] = []

    async def main() -> RunOutcome:
        background.append(asyncio.ensure_future(checks.run()))
        await create.start()
        background.extend(watchdog.supervise(checks))
        background.extend(await start_heading(gyro, create, clock, None, checks))
        return await executor.run()

    create_link = UnframedLink(sim.create.unframed, create.accept)
    ports = [PumpedPort("create", sim.create_serial, lambda: create_link.poll() + create.poll())]
    if gyro is not None:
        gyro_link = UnframedLink(sim.gyro.unframed, gyro.accept)
        ports.append(PumpedPort("gyro", sim.gyro_serial, gyro_link.poll))
    batch = max(1, int(round(MAX_BATCH_S / sim.tick_s)))
    pump = LockstepPump(sim, clock, ports, bus, None, tick=sim.tick_s, max_batch=batch)
    main_task = asyncio.ensure_future(main())
    pump_task = asyncio.ensure_future(pump.run(main_task.done, max_sim_s=max_sim_s))
    try:
        await asyncio.wait({main_task, pump_task}, return_when=asyncio.FIRST_COMPLETED)
        if main_task.done():
            outcome = main_task.result()
        else:
            pump_task.result()  # raises PumpStalled
            main_task.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await main_task
            outcome = executor.interrupted(f"simulated time limit {max_sim_s} s")
    finally:
        for t in [pump_task, *background]:
            t.cancel()
        create.cancel_tasks()
        if gyro is not None:
            gyro.cancel_tasks()
        await asyncio.gather(pump_task, *background, return_exceptions=True)
    return outcome, len(navigator.waypoints), clock.now()
