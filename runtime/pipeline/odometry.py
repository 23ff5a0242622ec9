"""Dead-reckoned odometry: the Create's distance plus the gyro's yaw (or the Create's angle).

Updated on every Create sensor frame, in arrival order.  The heading change of a frame is the
gyro's integrated yaw since the previous frame when the gyro is healthy, else the Create's
reported angle (which the Create 1 gets badly wrong on slow turns -- why the thesis added a gyro).
``create_angle_used`` tells the executor that part of a motion was measured without the gyro,
so the filter can widen its heading noise.
"""

from __future__ import annotations

import math

from runtime.clock import sleep_aligned
from runtime.messages import CreateSensors, Odometry


class OdometryFuser:
    """``publish_period_s``: Odometry messages go on the bus at most this often (clock time),
    each carrying the increments summed since the previous one, and at every motion boundary
    (:meth:`take_delta`), so the recorded path is exact while the recorder writes ~20 poses a
    second instead of one per 15 ms stream frame (the raw frames are recorded anyway)."""

    def __init__(self, gyro=None, bus=None, publish_period_s: float = 0.05) -> None:
        self.gyro = gyro
        self.bus = bus
        self.publish_period_s = publish_period_s
        self._pub_t = -1e9
        self._pub_lin = 0.0
        self._pub_ang = 0.0
        self._pub_t_last = 0.0
        self.x = self.y = self.theta = 0.0
        self.lin_total = 0.0  # m, signed sum
        self.ang_total = 0.0  # rad, signed sum
        self.create_angle_used = False  # since the last take_delta()
        self.source = "gyro" if gyro is not None else "create"
        self._last_gyro_yaw = gyro.yaw if gyro is not None else 0.0
        self._mark_lin = 0.0
        self._mark_ang = 0.0
        self.frames = 0

    def on_create(self, s: CreateSensors) -> None:
        d_lin = s.distance_mm / 1000.0
        gyro_ok = self.gyro is not None and self.gyro.healthy
        if gyro_ok:
            d_ang = self.gyro.yaw - self._last_gyro_yaw
            source = "gyro"
        else:
            d_ang = math.radians(s.angle_deg)
            source = "create"
            self.create_angle_used = True
        if self.gyro is not None:
            self._last_gyro_yaw = self.gyro.yaw
        self.source = source
        mid = self.theta + 0.5 * d_ang
        self.x += d_lin * math.cos(mid)
        self.y += d_lin * math.sin(mid)
        self.theta = (self.theta + d_ang + math.pi) % (2.0 * math.pi) - math.pi
        self.lin_total += d_lin
        self.ang_total += d_ang
        self.frames += 1
        self._pub_t_last = s.t
        if s.t - self._pub_t >= self.publish_period_s - 1e-9:
            self._publish(s.t)

    def _publish(self, t: float) -> None:
        d_lin = self.lin_total - self._pub_lin
        d_ang = self.ang_total - self._pub_ang
        self._pub_lin, self._pub_ang, self._pub_t = self.lin_total, self.ang_total, t
        if self.bus is not None:
            self.bus.publish(Odometry(t, self.x, self.y, self.theta, d_lin, d_ang, self.source))

    def take_delta(self) -> tuple[float, float, bool]:
        """(d_lin, d_ang, create_angle_used) since the previous call: one filter predict."""
        if self.lin_total != self._pub_lin or self.ang_total != self._pub_ang:
            self._publish(self._pub_t_last)
        d_lin = self.lin_total - self._mark_lin
        d_ang = self.ang_total - self._mark_ang
        used = self.create_angle_used
        self._mark_lin, self._mark_ang = self.lin_total, self.ang_total
        self.create_angle_used = False
        return d_lin, d_ang, used


class AngleFallback:
    """While the gyro is unhealthy, make the Create report less often (see
    :meth:`runtime.drivers.create.CreateDriver.set_polling`); back to streaming when it returns.
    :meth:`check` runs every ``period_s``: from :meth:`run`'s own task, or as a callback of
    :class:`runtime.periodic.PeriodicChecks`."""

    def __init__(self, gyro, create, poll_s: float = 0.1, period_s: float = 0.1) -> None:
        self.gyro = gyro
        self.create = create
        self.poll_s = poll_s
        self.period_s = period_s
        self.stream_period = create.poll_period_s
        self.fell_back = False

    def check(self) -> None:
        gyro, create = self.gyro, self.create
        if not gyro.calibrated:
            return
        if not gyro.healthy and not self.fell_back and not create.polling:
            create.set_polling(True, self.poll_s)
            self.fell_back = True
        elif gyro.healthy and self.fell_back:
            create.set_polling(False, self.stream_period)
            self.fell_back = False

    async def run(self, clock) -> None:
        while True:
            await sleep_aligned(clock, self.period_s)
            self.check()
