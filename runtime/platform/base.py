"""The seam between the robot's software and what it runs on.

A run's wiring (:mod:`runtime.pipeline.session`) is the same in simulation and on the robot: the
same drivers, detector, filter, navigator and recorders.  What differs sits behind a
:class:`Platform`:

- the **serial ports**: a :class:`~runtime.drivers.serial_port.CountingSerial` on the
  simulator's pseudo-terminal or on the robot file's USB-serial adapter;
- the **cameras**: the simulator's rendered views or threaded webcam readers;
- the **clock**: :class:`~runtime.clock.SimClock` or :class:`~runtime.clock.WallClock`;
- the **I/O scheduling** (:meth:`Platform.run`): the lock-step pump of :mod:`runtime.lockstep`
  moves simulated time and reads the ports; on hardware the event loop reads them as bytes
  arrive.

Two more things only one side has: the simulator knows the true pose (``truth``, for the filter's
oracle, the waypoint errors and the recording), and on hardware an operator can type the
hand-measured distance at a waypoint (``measure``).
"""

from __future__ import annotations

import asyncio
from collections.abc import Awaitable, Callable, Coroutine
from typing import Protocol, runtime_checkable

from runtime.clock import Clock
from runtime.drivers.serial_port import CountingSerial

Truth = Callable[[], tuple[float, float, float]]
Measure = Callable[[int], Awaitable[float | None]]


@runtime_checkable
class Platform(Protocol):
    name: str  # "sim" | "hardware": the run summary's and the recording's mode
    clock: Clock
    truth: Truth | None  # the true pose (simulation only)
    measure: Measure | None  # ask the operator for waypoint i's measured error (hardware)

    def serial_port(self, name: str, baudrate: int) -> CountingSerial:
        """The (not yet opened) port of device ``name`` ("create" or "gyro")."""
        ...

    def serve(self, port: CountingSerial, poll: Callable[[], int]) -> None:
        """Have ``poll`` (a driver's read-and-parse) called whenever ``port`` has bytes."""
        ...

    def cameras(self, on_log: Callable[[str, str], None]) -> list:
        """The camera devices in rig order (``grab``, ``close``, ``frames``, ``failures``...)."""
        ...

    def background(self) -> list[Coroutine]:
        """Tasks of the platform itself that run beside the robot's (none on hardware)."""
        ...

    async def run(self, main: asyncio.Task, status: Callable[[], None]) -> list[str]:
        """Drive the I/O until ``main`` is done; returns why it was cut short, if it was.

        ``status`` is called about twice per wall second (it keeps its own rate).
        """
        ...

    def deliver_stop(self) -> None:
        """Let the devices take the last commands (the Drive 0 of the shutdown) before closing."""
        ...

    def timings(self) -> dict:
        """The I/O scheduler's own figures for the run summary."""
        ...

    def close(self) -> None: ...
