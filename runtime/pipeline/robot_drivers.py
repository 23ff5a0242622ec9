"""The robot's device drivers, built and started one way for every run.

``robot-run`` (:mod:`runtime.pipeline.session`, on a platform's serial ports) and the fast
engine (:mod:`runtime.simscore.closed_loop`, on the simulator's unframed links) drive the same
robot: the same Create and gyro drivers with the robot file's parameters, and the same heading
source at start-up (the calibrated gyro, else the Create's angle).  Both call these two
functions, so the two engines cannot drift apart in how the robot is wired.
"""

from __future__ import annotations

import asyncio

from serial import SerialException

from runtime.bus import Bus
from runtime.drivers.create import CreateDriver
from runtime.drivers.gyro import GyroDriver
from runtime.messages import LogLine
from runtime.periodic import PeriodicChecks
from runtime.pipeline.odometry import AngleFallback
from runtime.robot_config import RobotConfig


def build_drivers(
    robot: RobotConfig,
    create_port,
    gyro_port,
    clock,
    bus: Bus | None,
    checks: PeriodicChecks | None = None,
) -> tuple[CreateDriver, GyroDriver | None]:
    """The Create's driver on ``create_port`` and the gyro's on ``gyro_port`` (None when the
    robot file has no gyro; ``gyro_port`` is then not used), with the robot file's settings.
    ``checks``: the run's periodic checks, which the drivers' link supervisors join."""
    create = CreateDriver(
        create_port,
        clock,
        bus,
        mode=robot.create.mode,
        sensors=robot.create.sensors,
        reconnect_attempts=robot.create.reconnect_attempts,
        fresh_s=robot.watchdog_s,
        restart_attempts=robot.create.restart_attempts,
        checks=checks,
    )
    gyro = None
    if robot.gyro.enabled:
        gyro = GyroDriver(
            gyro_port,
            clock,
            bus,
            calibration_s=robot.gyro.calibration_s,
            reconnect_attempts=robot.gyro.reconnect_attempts,
            checks=checks,
        )
    return create, gyro


async def start_heading(
    gyro: GyroDriver | None,
    create: CreateDriver,
    clock,
    bus: Bus | None,
    checks: PeriodicChecks | None = None,
) -> list[asyncio.Task]:
    """Start the heading source: the calibrated gyro, else the Create's angle.  The check that
    has the Create report its angle slowly while the gyro is unhealthy joins ``checks``, or
    runs in a background task, which is returned."""
    if gyro is None:
        create.set_polling(True, 0.1)  # no gyro at all: the Create's angle, reported slowly
        return []
    try:
        await gyro.start()
    except (TimeoutError, OSError, SerialException) as err:
        if bus is not None:
            text = f"no gyro ({err}); using the Create's angle"
            bus.publish(LogLine(clock.now(), "warn", "gyro", text))
        gyro.calibrated = True  # nothing to calibrate: the fallback below takes over
    fallback = AngleFallback(gyro, create)
    if checks is not None and checks.period_s == fallback.period_s:
        checks.add(fallback.check)
        return []
    return [asyncio.ensure_future(fallback.run(clock))]
