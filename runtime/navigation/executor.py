"""Carry out the :class:`~runtime.navigation.procedure.Navigator`'s actions on the robot.

The same code drives hardware and the simulator: Drive (137) commands through the Create
driver, closed on the odometry (the Create's distance, the gyro's yaw), all timing on the run's
clock.  After every motion the odometry of that motion goes to ``filter.predict``; a bump goes to
``filter.update_bump``; a snapshot's detections go to ``filter.update_markers`` with the field
of view of the cameras that delivered a frame.  Every estimate is published on the bus.

Motion control (our choice; the thesis does not say): a motion runs at its cruise speed, slows to
``creep`` for its last ``slow_zone``, and stops ``lead`` early to allow for the command latency;
then the robot settles for ``settle_s`` so the odometry includes the stop.  Forward drives stop
at once on a bump; back-offs ignore the (still pressed) bumper.  While the watchdog reports
stale sensor data the robot is stopped and the motion waits for data to come back.

Replay contract: every filter call is mirrored by a :class:`~runtime.messages.NavEvent`, in call
order, so a recording re-runs the filter exactly (same config, same seed, after
``filter.reset(site.start)``): ``predict`` (``d_lin``, ``d_ang``, ``source`` -> ``predict(d_lin,
d_ang, angle_source=source)``), ``bump`` (``left``, ``right`` -> ``update_bump``) and ``observe``
(``ids``, ``cameras`` -> ``update_markers(ids, CameraFov of those cameras' mount yaws and half
FOVs)``; an ``observe`` with no cameras made no update).
"""

from __future__ import annotations

import asyncio
import contextlib
import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from runtime.clock import sleep_aligned
from runtime.localization.config import DEFAULT_FILTER
from runtime.localization.sighting import Observation, Sighting, camera_views
from runtime.messages import FilterEstimate, GroundTruth, LogLine, NavEvent
from runtime.navigation.procedure import (
    Arrived,
    Drive,
    Finished,
    MotionResult,
    Navigator,
    Snapshot,
    Turn,
)
from runtime.protocols import create_oi as oi


@dataclass(frozen=True)
class MotionParams:
    drive_mm_s: int = 300
    creep_mm_s: int = 80
    slow_zone_m: float = 0.10
    turn_wheel_mm_s: int = 120  # wheel speed of an in-place turn: ω = 2v / wheel base ≈ 53 °/s
    turn_creep_mm_s: int = 40
    turn_slow_zone_deg: float = 10.0
    control_period_s: float = 0.03  # two Create stream periods
    settle_s: float = 0.15
    timeout_factor: float = 3.0  # a motion taking this many times its nominal time is aborted
    camera_settle_s: float = 0.1  # wait after stopping before grabbing frames (motion blur)
    max_cruise_sleep_s: float = 0.5  # longest sleep while cruising (bumps wake it earlier)


def observation_of(snapshot, views) -> Observation:
    """The filter's :class:`Observation` of a snapshot: every tag read (ID, camera, pixel
    corners), the cameras that delivered a frame, and the rig's camera models."""
    sightings = tuple(
        Sighting(int(d.tag_id), int(td.camera), tuple(float(v) for v in np.ravel(d.corners)))
        for td in snapshot.detections
        for d in td.detections
    )
    return Observation(sightings, tuple(int(c) for c in snapshot.cameras_ok), tuple(views))


def _turn_rate(wheel_mm_s: float) -> float:
    """Yaw rate (rad/s) of an in-place turn at this wheel speed: 2v / wheel base."""
    return 2.0 * wheel_mm_s / oi.WHEEL_BASE_MM


def _drive_rate(wheel_mm_s: float) -> float:
    """Forward speed (m/s) of a straight drive at this wheel speed."""
    return wheel_mm_s / 1000.0


@dataclass(frozen=True)
class _Motion:
    """One turn or drive, as :meth:`Executor._move` carries it out."""

    label: str  # for the timeout warning
    total: Callable[[], float]  # the odometry total it is closed on (rad or m)
    remaining: Callable[[float], float]  # what is left to go at that total
    size: float  # |angle| or |distance|
    cruise_mm_s: int
    creep_mm_s: int
    slow_zone: float  # rad or m before the end where it creeps
    rate: Callable[[float], float]  # progress per second at a wheel speed (mm/s)
    command: Callable[[int], object]  # send the motion at a wheel speed (mm/s)
    bumps: str  # "new": a switch closing during it, "any": any pressed, "none": ignored


class RunAborted(RuntimeError):
    """The run cannot go on (wheel drop, the Create's link lost for good)."""


@dataclass
class WaypointRecord:
    index: int
    target: tuple[float, float]
    error_m: float | None = None  # true (sim) or hand-measured (hardware) distance
    bumps: int = 0
    legs: int = 0
    observations: int = 0
    estimate: tuple[float, float, float] | None = None
    truth: tuple[float, float, float] | None = None
    t: float = 0.0


@dataclass
class RunOutcome:
    ok: bool
    reason: str
    waypoints: list[WaypointRecord] = field(default_factory=list)
    failed_at: int = -1
    legs: int = 0
    bumps: int = 0
    observations: int = 0
    sim_time_s: float = 0.0


class Executor:
    def __init__(
        self,
        navigator: Navigator,
        create,
        odom,
        filt,
        observer,
        clock,
        bus,
        rig,
        filter_name: str = DEFAULT_FILTER,
        motion: MotionParams | None = None,
        truth=None,
        measure=None,
        watchdog=None,
        publish_particles_every: int = 1,
    ) -> None:
        self.nav = navigator
        self.create = create
        self.odom = odom
        self.filter = filt
        self.observer = observer
        self.clock = clock
        self.bus = bus
        self.rig = rig
        self.filter_name = filter_name
        self.motion = motion or MotionParams()
        self.truth = truth  # () -> (x, y, theta) in simulation
        self.measure = measure  # async (waypoint index) -> float | None on hardware
        self.watchdog = watchdog
        self.publish_particles_every = max(1, publish_particles_every)
        self.records: list[WaypointRecord] = []
        self.current_action = None
        self._estimates = 0
        self.estimate_log: list[tuple[float, float, float, float]] = []  # t, x, y, theta
        self.filter_timing: list[dict] = []  # the filter's own ms per step, for the benchmark
        # Set when a bumper or wheel-drop switch changes: a long cruise sleep ends at once.
        self._alert = asyncio.Event()
        self._switches = None
        self._camera_views = None
        self._lost = False
        self.lost_events = 0  # times the filter said it was lost (Estimate.lost)
        self._mean: np.ndarray | None = None  # the last published estimate's mean, while valid
        create.listeners.append(self._on_create)

    # -- helpers -------------------------------------------------------------------------------
    def _on_create(self, m) -> None:
        sw = (m.bump_left, m.bump_right, m.wheel_drop)
        if sw != self._switches:
            if self._switches is not None:
                self._alert.set()
            self._switches = sw

    async def _cruise(self, dt: float) -> None:
        """Sleep up to ``dt`` while cruising; a bumper or wheel drop ends the sleep at once.

        Waking only near the end of a motion (instead of every control period) lets the
        simulator's pump take few, large steps; the motion still ends at the control period's
        resolution, in the creep phase.
        """
        self._alert.clear()
        with contextlib.suppress(TimeoutError):
            await self.clock.wait_for(self._alert.wait(), dt)

    def _publish_estimate(self) -> np.ndarray:
        e = self.filter.estimate()
        self.filter_timing.append(dict(e.timing))
        self._estimates += 1
        with_p = self._estimates % self.publish_particles_every == 0
        t = self.clock.now()
        self.bus.publish(
            FilterEstimate(
                t,
                self.filter_name,
                np.asarray(e.mean, dtype=float).copy(),
                np.asarray(e.cov, dtype=float).copy(),
                float(e.ess),
                float(e.spread),
                np.asarray(e.particles, dtype=np.float32).copy() if with_p else None,
                np.asarray(e.weights, dtype=np.float32).copy() if with_p else None,
                dict(e.timing),
            )
        )
        m = np.asarray(e.mean, dtype=float)
        self._mean = m  # the filter's estimate until its next predict/update
        self.estimate_log.append((t, float(m[0]), float(m[1]), float(m[2])))
        lost = bool(getattr(e, "lost", False))
        if lost != self._lost:
            # say it when the filter gets lost (cloud split or spread) and when it recovers
            self._lost = lost
            self.lost_events += int(lost)
            text = f"localization lost: {e.lost_reason}" if lost else "localization recovered"
            self._log("warn" if lost else "info", text)
        if self.truth is not None:
            x, y, th = self.truth()
            self.bus.publish(GroundTruth(t, float(x), float(y), float(th)))
        return m

    def _event(self, kind: str, waypoint: int = -1, **detail) -> None:
        self.bus.publish(NavEvent(self.clock.now(), kind, waypoint, detail))

    def _predict(self) -> None:
        d_lin, d_ang, create_angle = self.odom.take_delta()
        if d_lin == 0.0 and d_ang == 0.0:
            return
        source = "create" if create_angle else "gyro"
        self._mean = None
        self.filter.predict(d_lin, d_ang, angle_source=source)
        self._event("predict", self.nav.state.waypoint, d_lin=d_lin, d_ang=d_ang, source=source)

    async def _wait_fresh(self) -> None:
        """Hold still while the sensor watchdog reports stale data."""
        if self.watchdog is None or not self.watchdog.stale:
            return
        self.create.stop()
        while self.watchdog.stale:
            if self.create.lost:
                raise RunAborted(self._lost_reason())
            await self.clock.sleep(0.05)

    def _check_abort(self) -> None:
        last = self.create.last
        if last is not None and last.wheel_drop:
            self.create.stop()
            raise RunAborted("wheel drop")
        if self.create.lost:
            raise RunAborted(self._lost_reason())

    def _lost_reason(self) -> str:
        return getattr(self.create, "lost_reason", "") or "the Create's serial link is lost"

    async def _settle(self) -> None:
        self.create.stop()
        await self.clock.sleep(self.motion.settle_s)

    # -- motions -------------------------------------------------------------------------------
    async def turn(self, angle: float) -> MotionResult:
        """Turn in place by ``angle`` (rad, CCW positive), closed on the odometry's yaw."""
        mp = self.motion
        ccw = angle > 0
        target = self.odom.ang_total + angle
        return await self._move(
            _Motion(
                f"turn of {math.degrees(angle):.1f} deg",
                lambda: self.odom.ang_total,
                lambda total: (target - total) * (1 if ccw else -1),
                abs(angle),
                mp.turn_wheel_mm_s,
                mp.turn_creep_mm_s,
                math.radians(mp.turn_slow_zone_deg),
                _turn_rate,
                lambda speed: self.create.turn(speed, ccw),
                "new",
            )
        )

    async def drive(self, distance: float, stop_on_bump: bool = True) -> MotionResult:
        """Drive straight by ``distance`` (m, negative backwards), closed on the odometry."""
        mp = self.motion
        sign = 1.0 if distance >= 0 else -1.0
        start = self.odom.lin_total
        return await self._move(
            _Motion(
                f"drive of {distance:.2f} m",
                lambda: self.odom.lin_total,
                lambda total: abs(distance) - (total - start) * sign,
                abs(distance),
                mp.drive_mm_s,
                mp.creep_mm_s,
                mp.slow_zone_m,
                _drive_rate,
                lambda speed: self.create.straight(int(sign * speed)),
                "any" if stop_on_bump else "none",
            )
        )

    async def _move(self, m: _Motion) -> MotionResult:
        """The one motion loop of turns and drives: cruise, creep for the last ``slow_zone``,
        stop ``lead`` early for the command latency, abort on a bump or a timeout, settle."""
        mp = self.motion
        start = m.total()
        cruise_rate = m.rate(m.cruise_mm_s)
        timeout = mp.timeout_factor * m.size / cruise_rate + 2.0
        t0 = self.clock.now()
        bl = br = False
        cmd = None
        # A turn counts a bump only when a switch closes during it: one still pressed from the
        # motion before (the robot backs off first, but may not clear the wall) is not new.
        last = self.create.last
        held = (last.bump_left, last.bump_right) if last is not None else (False, False)
        while True:
            self._check_abort()
            await self._wait_fresh()
            remaining = m.remaining(m.total())
            last = self.create.last
            if m.bumps == "new" and last is not None:
                held = (held[0] and last.bump_left, held[1] and last.bump_right)
                new_l, new_r = last.bump_left and not held[0], last.bump_right and not held[1]
                if new_l or new_r:
                    bl, br = new_l, new_r
                    break
            elif m.bumps == "any" and last is not None and (last.bump_left or last.bump_right):
                bl, br = last.bump_left, last.bump_right
                break
            speed = m.cruise_mm_s if remaining > m.slow_zone else m.creep_mm_s
            lead = m.rate(speed) * mp.control_period_s * 0.5
            if remaining <= lead:
                break
            if self.clock.now() - t0 > timeout:
                self._log("warn", f"{m.label} timed out")
                break
            if cmd != speed or (self.watchdog is not None and self.watchdog.tripped):
                m.command(speed)
                cmd = speed
                if self.watchdog is not None:
                    self.watchdog.tripped = False
            cruise = (remaining - m.slow_zone) / cruise_rate * 0.8
            if speed == m.cruise_mm_s and cruise > 2 * mp.control_period_s:
                await self._cruise(min(cruise, mp.max_cruise_sleep_s))
            else:
                await sleep_aligned(self.clock, mp.control_period_s)
        await self._settle()
        return MotionResult(m.total() - start, bl, br)

    async def snapshot(self, index: int) -> None:
        await self.clock.sleep(self.motion.camera_settle_s)
        res = await self.observer.snapshot(index)
        self._predict()
        obs = observation_of(res, self._views())
        if obs.fov() is None:
            # No camera delivered a frame: no evidence either way (an empty FOV would not be
            # "saw nothing" but "looked nowhere"), so the filter is not updated.
            self._log("warn", f"snapshot {index}: no camera delivered a frame")
            self._event("observe", self.nav.state.waypoint, snapshot=index, ids=[], cameras=[])
            self._publish_estimate()
            return
        self._mean = None
        info = self.filter.update(obs)
        detail = dict(
            snapshot=index,
            ids=obs.ids,
            cameras=list(obs.cameras),
            sightings=[[s.tag_id, s.camera, *s.corners] for s in obs.sightings],
            unknown=list(getattr(info, "unknown_ids", []) or []),
        )
        if getattr(info, "refused", 0):
            detail["refused"] = int(info.refused)
            self._log("warn", f"snapshot {index}: {info.refused} sighting(s) refused by the model")
        self._event("observe", self.nav.state.waypoint, **detail)
        self._publish_estimate()

    def _views(self):
        if self._camera_views is None:
            self._camera_views = camera_views(self.rig)
        return self._camera_views

    # -- the run ---------------------------------------------------------------------------------
    async def run(self) -> RunOutcome:
        waypoints = self.nav.waypoints
        self._event("start", 0, waypoints=len(waypoints), filter=self.filter_name)
        est = self._publish_estimate()
        result = None
        try:
            while True:
                action = self.nav.next(est, result)
                self.current_action = action
                result = None
                if isinstance(action, Turn):
                    self._event(
                        "turn", self.nav.state.waypoint, angle=action.angle, purpose=action.purpose
                    )
                    result = await self.turn(action.angle)
                    self._after_motion(result)
                elif isinstance(action, Drive):
                    if action.purpose == "leg":
                        self._event("leg", self.nav.state.waypoint, distance=action.distance)
                    result = await self.drive(action.distance, stop_on_bump=action.distance > 0)
                    self._after_motion(result)
                elif isinstance(action, Snapshot):
                    await self.snapshot(action.index)
                elif isinstance(action, Arrived):
                    await self._arrived(action.waypoint)
                elif isinstance(action, Finished):
                    self.create.stop()
                    self._event(
                        "done" if action.ok else "failure",
                        action.waypoint,
                        reason=action.reason,
                    )
                    return self._outcome(
                        action.ok, action.reason, -1 if action.ok else action.waypoint
                    )
                # The navigator's view: the estimate published after the filter's last call
                # (estimate() is a pure summary; computing it twice cost a range-bearing run
                # ~14 ms per action).
                est = self._mean
                if est is None:
                    est = np.asarray(self.filter.estimate().mean, dtype=float)
        except RunAborted as err:
            self.create.stop()
            self._event("failure", self.nav.state.waypoint, reason=str(err))
            return self._outcome(False, str(err), self.nav.state.waypoint)
        finally:
            self.create.stop()

    def _after_motion(self, r: MotionResult) -> None:
        self._predict()
        if r.bumped:
            self._mean = None
            self.filter.update_bump(r.bump_left, r.bump_right)
            self._event(
                "bump",
                self.nav.state.waypoint,
                left=r.bump_left,
                right=r.bump_right,
                count=self.nav.state.stats[self.nav.state.waypoint].bumps + 1,
            )
        self._publish_estimate()

    async def _arrived(self, i: int) -> None:
        ws = self.nav.state.stats[i]
        target = tuple(float(v) for v in self.nav.waypoints[i])
        mean = self._mean  # the estimate just published, as the navigator saw it
        if mean is None:
            mean = self.filter.estimate().mean
        est = tuple(float(v) for v in np.asarray(mean))
        rec = WaypointRecord(
            i,
            target,
            bumps=ws.bumps,
            legs=ws.legs,
            observations=ws.observations,
            estimate=est,
            t=self.clock.now(),
        )
        if self.truth is not None:
            tx, ty, tth = (float(v) for v in self.truth())
            rec.truth = (tx, ty, tth)
            rec.error_m = 0.0 if i == 0 else math.hypot(tx - target[0], ty - target[1])
        elif self.measure is not None and i > 0:
            self.create.stop()
            rec.error_m = await self.measure(i)
        elif i == 0:
            rec.error_m = 0.0
        self.records.append(rec)
        self._event(
            "waypoint",
            i,
            error_m=rec.error_m,
            bumps=rec.bumps,
            legs=rec.legs,
            estimate=list(est),
            target=list(target),
        )

    def _outcome(self, ok: bool, reason: str, failed_at: int) -> RunOutcome:
        st = self.nav.state
        if not ok and 0 <= failed_at < len(st.stats):
            # The failing leg's bumps count too (Tables E.4-E.6 list them on the failed row).
            ws = st.stats[failed_at]
            if not any(r.index == failed_at for r in self.records):
                self.records.append(
                    WaypointRecord(
                        failed_at,
                        tuple(float(v) for v in self.nav.waypoints[failed_at]),
                        None,
                        ws.bumps,
                        ws.legs,
                        ws.observations,
                    )
                )
        return RunOutcome(
            ok,
            reason,
            list(self.records),
            failed_at,
            st.legs,
            st.bumps,
            st.observations,
            self.clock.now(),
        )

    def interrupted(self, reason: str) -> RunOutcome:
        """The outcome of a run stopped from outside (a signal, a time limit) where it stands:
        failed at the current waypoint, with that waypoint's bumps on its row."""
        return self._outcome(False, reason, self.nav.state.waypoint)

    def _log(self, level: str, text: str) -> None:
        self.bus.publish(LogLine(self.clock.now(), level, "executor", text))
