"""A fast closed-loop simulation of the thesis's waypoint procedure (no ptys, no rendering).

What is real and what is modelled:

* **real**: the navigator's decision logic (:class:`runtime.navigation.procedure.Navigator`),
  the localization filter (:func:`runtime.localization.make_filter`, any config), the world
  physics (:class:`runtime.sim.world.World`: wheels, slip, wall contact, bumpers) with the same
  :class:`~runtime.sim.config.SimConfig` error model as ``robot-run``;
* **modelled**: the cameras + detector are the fast sensor model (:mod:`.sensor`, the
  calibrated detection table); the serial protocols are skipped — odometry is the encoder travel
  (the Create's distance) and the heading change is the gyro model of
  :mod:`runtime.sim.gyro_emulator` integrated directly (scale error, the bias left after the
  start-up calibration, thermal drift, white noise); the motion control is
  :class:`~runtime.navigation.executor.Executor`'s (cruise, creep zone, lead, settle, timeouts)
  evaluated every ``control_period_s`` on the same :class:`MotionParams`.

The physics steps at ``physics_dt`` (default 10 ms, the live simulator uses 5 ms): at 0.3 m/s
that is 3 mm per step, below the bumper travel, so contacts are found as in ``robot-run``.

One call of :func:`simulate_run` is one run of the procedure; its result has the per-waypoint
error (true distance to the waypoint when the robot declared it reached), bumps per leg, and
the failure, as the live run's summary does.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from runtime.localization.sighting import Observation, camera_views
from runtime.navigation.executor import MotionParams
from runtime.navigation.procedure import (
    Arrived,
    Drive,
    Finished,
    MotionResult,
    Navigator,
    NavParams,
    Snapshot,
    Turn,
)
from runtime.sim.config import SimConfig
from runtime.sim.world import NormalStream, World

WHEEL_BASE_NOMINAL = 0.258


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

    def to_dict(self) -> dict:
        return {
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


class _Gyro:
    """Integrated heading from the gyro model, as the driver delivers it after calibration."""

    def __init__(self, cfg, rng: np.random.Generator, calibration_s: float = 2.0) -> None:
        self.cfg = cfg
        self.rng = rng
        self.scale = 1.0 + (rng.normal(0.0, cfg.scale_sigma) if cfg.scale_sigma else 0.0)
        # The driver averages `calibration_s` of samples standing still: what is left of the
        # offset is the noise of that mean.
        n = max(1, int(calibration_s * cfg.rate_hz))
        self.bias_dps = rng.normal(0.0, cfg.noise_dps / math.sqrt(n)) if cfg.noise_dps else 0.0
        self.t = 0.0
        self._normal = NormalStream(rng)
        self._dt = -1.0

    def measure(self, dtheta: float, dt: float) -> float:
        c = self.cfg
        if dt != self._dt:  # the per-step constants (dt is the physics step: nearly always one)
            self._dt = dt
            self._walk = c.bias_walk_dps_per_sqrt_s * math.sqrt(dt)
            self._white = c.noise_dps * math.sqrt(dt / c.rate_hz)
            self._decay = math.exp(-dt / c.temp_tau_s)
        self.t += dt
        # thermal offset c·ΔT·(1 − e^{−t/τ}), updated by its exact one-step recursion
        self._cool = getattr(self, "_cool", 1.0) * self._decay
        warm = c.temp_coeff_dps_per_c * c.temp_rise_c * (1.0 - self._cool)
        if self._walk:
            self.bias_dps += self._walk * self._normal()
        noise = self._white * self._normal() if self._white else 0.0
        return dtheta * self.scale + math.radians((self.bias_dps + warm) * dt + noise)


class _Robot:
    """World + odometry (encoder distance, gyro heading) + motion control."""

    def __init__(self, site, sim_cfg: SimConfig, motion: MotionParams, rng, physics_dt: float):
        self.world = World(site.map, site.start, sim_cfg, rng)
        self.gyro = _Gyro(sim_cfg.gyro, rng)
        self.mp = motion
        self.dt = physics_dt
        self.t = 0.0
        self.lin_total = 0.0
        self.ang_total = 0.0
        self._mark = (0.0, 0.0)

    def _advance(self, duration: float) -> None:
        w = self.world
        n = max(1, int(round(duration / self.dt)))
        for _ in range(n):
            th0 = w.theta
            w.step(self.dt)
            self.lin_total += 0.5 * (w.enc_left + w.enc_right)
            self.ang_total += self.gyro.measure(w.theta - th0, self.dt)
            self.t += self.dt

    def _command(self, left: float, right: float) -> None:
        self.world.set_wheel_command(left, right)

    def settle(self) -> None:
        self._command(0.0, 0.0)
        self._advance(self.mp.settle_s)

    def take_delta(self) -> tuple[float, float]:
        d = (self.lin_total - self._mark[0], self.ang_total - self._mark[1])
        self._mark = (self.lin_total, self.ang_total)
        return d

    def turn(self, angle: float) -> MotionResult:
        mp, w = self.mp, self.world
        start = self.ang_total
        target = start + angle
        ccw = angle > 0
        omega = 2.0 * mp.turn_wheel_mm_s / 258.0
        timeout = mp.timeout_factor * abs(angle) / omega + 2.0
        t0 = self.t
        held = (w.bump_left, w.bump_right)
        bl = br = False
        while True:
            remaining = (target - self.ang_total) * (1 if ccw else -1)
            held = (held[0] and w.bump_left, held[1] and w.bump_right)
            new_l, new_r = w.bump_left and not held[0], w.bump_right and not held[1]
            if new_l or new_r:
                bl, br = new_l, new_r
                break
            speed = mp.turn_wheel_mm_s
            if remaining < math.radians(mp.turn_slow_zone_deg):
                speed = mp.turn_creep_mm_s
            lead = (2.0 * speed / 258.0) * mp.control_period_s * 0.5
            if remaining <= lead or self.t - t0 > timeout:
                break
            v = speed / 1000.0
            self._command(-v, v) if ccw else self._command(v, -v)
            self._advance(mp.control_period_s)
        self.settle()
        return MotionResult(self.ang_total - start, bl, br)

    def drive(self, distance: float, stop_on_bump: bool) -> MotionResult:
        mp, w = self.mp, self.world
        start = self.lin_total
        sign = 1.0 if distance >= 0 else -1.0
        timeout = mp.timeout_factor * abs(distance) / (mp.drive_mm_s / 1000.0) + 2.0
        t0 = self.t
        bl = br = False
        while True:
            remaining = abs(distance) - (self.lin_total - start) * sign
            if stop_on_bump and (w.bump_left or w.bump_right):
                bl, br = w.bump_left, w.bump_right
                break
            speed = mp.drive_mm_s if remaining > mp.slow_zone_m else mp.creep_mm_s
            lead = speed / 1000.0 * mp.control_period_s * 0.5
            if remaining <= lead or self.t - t0 > timeout:
                break
            v = sign * speed / 1000.0
            self._command(v, v)
            self._advance(mp.control_period_s)
        self.settle()
        return MotionResult(self.lin_total - start, bl, br)


def fov_for(rig):
    from runtime.localization.fov import CameraFov

    return CameraFov(
        tuple(m.yaw for m in rig.mounts), tuple(m.model.hfov / 2.0 for m in rig.mounts), None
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
    physics_dt: float = 0.03,
    max_sim_s: float = 3600.0,
    waypoints=None,
    route_limit: int | None = None,
    world_hook: dict | None = None,
) -> SimRunResult:
    """One closed-loop run; ``filt`` must already be reset at the site's start.  ``world_hook``
    (a dict) receives the simulated world as ``"world"`` (the oracle filter reads its pose)."""
    wall0 = time.perf_counter()
    ss = np.random.SeedSequence([int(seed), 0x5C0E])
    world_rng, sense_rng = (np.random.Generator(np.random.SFC64(s)) for s in ss.spawn(2))
    robot = _Robot(site, sim_cfg or SimConfig(), motion or MotionParams(), world_rng, physics_dt)
    if world_hook is not None:
        world_hook["world"] = robot.world
    wps = site.waypoints if waypoints is None else waypoints
    if route_limit is not None:
        wps = wps[: max(2, int(route_limit))]
    navigator = Navigator(wps, nav or NavParams())
    views = camera_views(rig)
    all_cams = list(range(len(rig.mounts)))
    records: list[WaypointOutcome] = []
    filter_s = 0.0

    changed = [True]  # the estimate only changes after a filter call

    def predict() -> None:
        nonlocal filter_s
        d_lin, d_ang = robot.take_delta()
        if d_lin == 0.0 and d_ang == 0.0:
            return
        t0 = time.perf_counter()
        filt.predict(d_lin, d_ang)
        filter_s += time.perf_counter() - t0
        changed[0] = True

    last_est = [None]

    def estimate() -> np.ndarray:
        nonlocal filter_s
        if not changed[0] and last_est[0] is not None:
            return last_est[0]
        t0 = time.perf_counter()
        m = np.asarray(filt.estimate().mean, dtype=float)
        filter_s += time.perf_counter() - t0
        changed[0] = False
        last_est[0] = m
        return m

    est = estimate()
    result = None
    finished = None
    while True:
        if robot.t > max_sim_s:
            finished = Finished(
                False, f"simulated time limit {max_sim_s} s", navigator.state.waypoint
            )
            break
        action = navigator.next(est, result)
        result = None
        if isinstance(action, Turn):
            result = robot.turn(action.angle)
        elif isinstance(action, Drive):
            result = robot.drive(action.distance, stop_on_bump=action.distance > 0)
        elif isinstance(action, Snapshot):
            robot._advance(robot.mp.camera_settle_s)
            predict()
            _ids, sightings = sensor.read_sightings(sense_rng, robot.world.truth_pose(), all_cams)
            t0 = time.perf_counter()
            filt.update(Observation(tuple(sightings), tuple(all_cams), views))
            filter_s += time.perf_counter() - t0
            changed[0] = True
        elif isinstance(action, Arrived):
            i = action.waypoint
            ws = navigator.state.stats[i]
            tx, ty, tth = robot.world.truth_pose()
            tgt = navigator.waypoints[i]
            err = 0.0 if i == 0 else math.hypot(tx - tgt[0], ty - tgt[1])
            records.append(
                WaypointOutcome(
                    i, err, ws.bumps, ws.legs, tuple(float(v) for v in est), (tx, ty, tth)
                )
            )
        elif isinstance(action, Finished):
            finished = action
            break
        if isinstance(action, Turn | Drive):
            predict()
            if result.bumped:
                t0 = time.perf_counter()
                filt.update_bump(result.bump_left, result.bump_right)
                filter_s += time.perf_counter() - t0
                changed[0] = True
        est = estimate()
    st = navigator.state
    failed_at = -1 if finished.ok else int(finished.waypoint)
    seen = any(r.index == failed_at for r in records)
    if not finished.ok and 0 <= failed_at < len(st.stats) and not seen:
        ws = st.stats[failed_at]
        records.append(WaypointOutcome(failed_at, None, ws.bumps, ws.legs))
    reached = sum(1 for r in records if r.error_m is not None)
    return SimRunResult(
        ok=bool(finished.ok),
        reason=finished.reason,
        failed_at=failed_at,
        reached=reached,
        n_waypoints=len(navigator.waypoints),
        waypoints=records,
        bumps=st.bumps,
        legs=st.legs,
        observations=st.observations,
        sim_s=robot.t,
        wall_s=time.perf_counter() - wall0,
        filter_s=filter_s,
    )
