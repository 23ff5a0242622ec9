"""Measure how far dead reckoning drifts with the simulator's error model (thesis Table E.1).

The thesis's robot without markers navigated by the Create's distance and the gyro's heading;
Table E.1 lists its error at each waypoint: ~0.2-0.5 m by waypoint 3 (~7 m of travel) and
2.7 m by waypoint 14 (~45 m, the one run that got that far).  :func:`measure_drift` reproduces
that experiment on the simulator's sensor outputs:

* the ECS route (or any site's route) in a wall-free copy of its map, so no bump interferes;
* the gyro's bias is estimated while standing still for ``calib_s`` after the Nano's banner;
* heading = integral of the gyro lines (parsed from the exact bytes the emulator prints);
  distance = the encoder distance the Create reports (packet 19, remainder kept);
* the robot turns in place toward the next waypoint as it believes it, then drives at
  ``speed`` with a proportional heading correction, and every ``observe_every_m`` it pauses and
  turns 36 deg left and back (thesis fig. 5.3) -- which is what makes gyro scale error matter;
* at each waypoint it believes it has reached, the truth error is recorded.

This is deliberately not the runtime: it is a fixed reference driver for the error model, so
the drift figures stay comparable however the runtime evolves.
"""

from __future__ import annotations

import math
import statistics

import numpy as np

from placement.occupancy import OccupancyMap
from runtime.protocols import gyro_line as gl
from runtime.sim.config import SimConfig
from runtime.sim.gyro_emulator import GyroEmulator
from runtime.sim.world import World


class _Rig:
    """World + gyro stepped directly (no pty), with a dead-reckoning estimate."""

    def __init__(self, site, config: SimConfig, seed: int):
        ss = np.random.SeedSequence(seed)
        s_world, s_gyro, *_ = ss.spawn(5)  # same split as SimRobot
        free = np.ones(site.map.shape, dtype=bool)
        occ = OccupancyMap.from_free_mask(free, site.map.resolution, site.map.origin)
        self.world = World(occ, site.start, config, np.random.default_rng(s_world))
        self.gyro = GyroEmulator(config.gyro, np.random.default_rng(s_gyro))
        self.dt = config.tick_s
        self.t = 0.0
        self.reader = gl.LineReader()
        self.bias_dps = 0.0
        self.x, self.y, self.th = site.start
        self.gyro.reset(0.0)
        self._last_t_us: int | None = None

    def tick(self) -> None:
        self.world.step(self.dt)
        out = self.gyro.tick(self.t, self.dt, self.world.yaw_rate)
        self.t += self.dt
        ds = 0.5 * (self.world.enc_left + self.world.enc_right)
        dth = 0.0
        for kind, item in self.reader.feed(out):
            if kind != "sample":
                continue
            if self._last_t_us is not None:
                period = ((item.t_us - self._last_t_us) % gl.T_US_MODULO) / 1e6
                dth += math.radians(item.rate_dps - self.bias_dps) * period
            self._last_t_us = item.t_us
        mid = self.th + 0.5 * dth
        self.x += ds * math.cos(mid)
        self.y += ds * math.sin(mid)
        self.th += dth

    def calibrate(self, seconds: float) -> None:
        self.world.set_wheel_command(0.0, 0.0)
        boot = self.gyro.config.boot_delay_s + 0.05
        while self.t < boot:
            self.tick()
        rates = []
        n = int(seconds / self.dt)
        for _ in range(n):
            self.world.step(self.dt)
            out = self.gyro.tick(self.t, self.dt, self.world.yaw_rate)
            self.t += self.dt
            for kind, item in self.reader.feed(out):
                if kind == "sample":
                    rates.append(item.rate_dps)
                    self._last_t_us = item.t_us
        self.bias_dps = float(np.mean(rates)) if rates else 0.0

    def turn_to(self, heading: float, rate: float = math.radians(60)) -> None:
        b = self.world.config.wheel_base_m
        for _ in range(int(30 / self.dt)):
            err = math.atan2(math.sin(heading - self.th), math.cos(heading - self.th))
            if abs(err) < math.radians(0.5):
                break
            w = max(-rate, min(rate, 3.0 * err))
            w = math.copysign(max(abs(w), math.radians(8)), w)
            self.world.set_wheel_command(-w * b / 2, w * b / 2)
            self.tick()
        self.world.set_wheel_command(0.0, 0.0)
        self.settle()

    def settle(self, seconds: float = 0.3) -> None:
        self.world.set_wheel_command(0.0, 0.0)
        for _ in range(int(seconds / self.dt)):
            self.tick()

    def drive_to(self, gx: float, gy: float, speed: float, observe_every_m: float) -> None:
        b = self.world.config.wheel_base_m
        since_obs = 0.0
        for _ in range(int(600 / self.dt)):
            dx, dy = gx - self.x, gy - self.y
            dist = math.hypot(dx, dy)
            if dist < 0.02:
                break
            want = math.atan2(dy, dx)
            err = math.atan2(math.sin(want - self.th), math.cos(want - self.th))
            if abs(err) > math.radians(20) and dist > 0.1:
                self.turn_to(want)
                continue
            v = min(speed, 1.5 * dist + 0.03)
            w = 2.0 * err if dist > 0.1 else 0.0
            self.world.set_wheel_command(v - w * b / 2, v + w * b / 2)
            x0, y0 = self.x, self.y
            self.tick()
            since_obs += math.hypot(self.x - x0, self.y - y0)
            if observe_every_m and since_obs >= observe_every_m:
                since_obs = 0.0
                self.observe()
        self.settle()

    def observe(self) -> None:
        """Thesis fig. 5.3: stop, turn 36 deg left, look, turn back."""
        h = self.th
        self.settle(0.2)
        self.turn_to(h + math.radians(36))
        self.settle(0.5)
        self.turn_to(h)


def drift_run(
    site,
    config: SimConfig | None = None,
    seed: int = 0,
    speed: float = 0.3,
    observe_every_m: float = 1.0,
    calib_s: float = 3.0,
) -> dict:
    """One dead-reckoning run along ``site``'s route; errors (m) at every waypoint."""
    cfg = config or SimConfig()
    rig = _Rig(site, cfg, seed)
    rig.calibrate(calib_s)
    wps = np.asarray(site.waypoints, dtype=float)
    errors = [math.hypot(rig.world.x - wps[0, 0], rig.world.y - wps[0, 1])]
    travelled = [0.0]
    for gx, gy in wps[1:]:
        rig.drive_to(float(gx), float(gy), speed, observe_every_m)
        errors.append(math.hypot(rig.world.x - gx, rig.world.y - gy))
        travelled.append(rig.world.odometer)
    return {"seed": seed, "errors_m": errors, "travelled_m": travelled, "sim_time_s": rig.t}


def measure_drift(site=None, config: SimConfig | None = None, seeds=range(5), **kw) -> dict:
    """Median and spread of the waypoint errors over several seeds (see the module doc)."""
    if site is None:
        from runtime.sim.default_world import default_site_and_placement

        site, _, _ = default_site_and_placement()
    return summarize([drift_run(site, config, s, **kw) for s in seeds])


def summarize(runs: list[dict]) -> dict:
    """Per-waypoint median / min / max error over runs of :func:`drift_run`."""
    n = len(runs[0]["errors_m"])
    med = [statistics.median(r["errors_m"][i] for r in runs) for i in range(n)]
    return {
        "waypoints": n,
        "seeds": [r["seed"] for r in runs],
        "median_error_m": med,
        "max_error_m": [max(r["errors_m"][i] for r in runs) for i in range(n)],
        "min_error_m": [min(r["errors_m"][i] for r in runs) for i in range(n)],
        "travelled_m": [statistics.median(r["travelled_m"][i] for r in runs) for i in range(n)],
        "thesis_table_e1_run1_m": THESIS_E1_RUN1,
        "runs": runs,
    }


# Table E.1, run 1 (the only no-marker run that reached waypoint 14).
THESIS_E1_RUN1 = [0.0, 0.27, 0.37, 0.31, 0.35, 0.4, 0.58, 0.66, 1.0, 0.93, 1.54, 1.83, 2.28, 2.72]

__all__ = ["THESIS_E1_RUN1", "drift_run", "measure_drift", "summarize"]
