"""The real robot as a :class:`~runtime.platform.base.Platform`.

The robot file names the Create's and the gyro's USB-serial adapters and the webcams; time is
the wall clock; the event loop reads each serial port as its bytes arrive
(``loop.add_reader`` on every (re)opened file descriptor) and each webcam has its own reader
thread.  With ``--measure`` the operator types the hand-measured distance at each waypoint.
"""

from __future__ import annotations

import asyncio
import contextlib
import math
from collections.abc import Callable, Coroutine

from runtime.clock import WallClock
from runtime.drivers.camera import ThreadedCamera
from runtime.drivers.serial_port import CountingSerial
from runtime.robot_config import RobotConfig

STATUS_PERIOD_S = 0.5


async def ask_operator(i: int) -> float | None:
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


class HardwarePlatform:
    name = "hardware"
    truth = None  # nobody knows the true pose of a real robot

    def __init__(self, robot: RobotConfig, measure: bool = False) -> None:
        self.robot = robot
        self.clock = WallClock()
        self.measure = ask_operator if measure else None

    def serial_port(self, name: str, baudrate: int) -> CountingSerial:
        path = {"create": self.robot.create.port, "gyro": self.robot.gyro.port}[name]
        return CountingSerial(path, baudrate, name)

    def serve(self, port: CountingSerial, poll: Callable[[], int]) -> None:
        # Event-driven reads on every (re)opened fd.
        loop = asyncio.get_running_loop()
        port.on_open.append(lambda fd: loop.add_reader(fd, poll))
        port.on_close.append(loop.remove_reader)

    def cameras(self, on_log: Callable[[str, str], None]) -> list[ThreadedCamera]:
        devs = []
        for i, c in enumerate(self.robot.cameras):
            cam = ThreadedCamera(
                i, c.device, self.clock, c.width, c.height, c.fps, opener=c.driver, on_log=on_log
            )
            cam.start()
            devs.append(cam)
        return devs

    def background(self) -> list[Coroutine]:
        return []

    async def run(self, main: asyncio.Task, status: Callable[[], None]) -> list[str]:
        async def status_loop() -> None:
            while True:
                status()
                await asyncio.sleep(STATUS_PERIOD_S)

        ticker = asyncio.ensure_future(status_loop())
        try:
            with contextlib.suppress(asyncio.CancelledError):
                await asyncio.wait({main})
        finally:
            ticker.cancel()
        return []

    def deliver_stop(self) -> None:
        pass  # the kernel delivers what was written

    def timings(self) -> dict:
        return {}

    def close(self) -> None:
        pass  # the ports and cameras are closed by their drivers
