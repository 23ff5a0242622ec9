"""Webcams: one reader per camera that keeps the newest frame, and the simulator's cameras.

Hardware (:class:`ThreadedCamera`): a camera *driver* opens the device, by default ``v4l2``:
``cv2.VideoCapture(device, cv2.CAP_V4L2)`` in MJPG with ``CAP_PROP_BUFFERSIZE = 1``; the capture
is read continuously by one thread per camera so a grab always gets a fresh frame instead of
one that sat in the driver's queue.  Drivers are named in :data:`CAMERA_DRIVERS` (the
entry-point group ``rctag_robot.camera_drivers``, :mod:`plumbing.registry`): each is
``open(device, width, height, fps)`` returning a capture with ``read() -> (ok, frame)`` and
``release()`` like ``cv2.VideoCapture``, or None when the device does not open; a robot file's
camera picks one with ``driver:``.  ``grab(after_t)`` waits for a frame
captured after ``after_t`` (the moment the robot stopped), so the five frames of an observation
are taken close together.

Simulation (:class:`SimCameraDevice`): wraps the simulator's ``SimCamera`` (same ``read()`` /
``release()`` interface as ``cv2.VideoCapture``), which renders on demand at the current
simulated time; no thread, so a simulated run stays deterministic.

Both: a camera that fails (``read()`` returns ``ok=False`` or raises, or the device vanished) is
logged, released and reopened after ``reopen_period_s`` while the others go on; a snapshot
simply lacks its frame, and the filter's blind-spot rule then leaves that camera out.
"""

from __future__ import annotations

import contextlib
import logging
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from plumbing.registry import Registry

log = logging.getLogger(__name__)


@dataclass
class Grab:
    camera: int
    ok: bool
    frame: np.ndarray | None
    t: float  # clock time of capture
    seq: int = -1
    jpeg: bytes | None = None  # the camera's own MJPG bytes of ``frame``, when it kept them


def open_v4l2(device: str | int, width: int, height: int, fps: float):
    """Open a webcam the way the robot does: V4L2, MJPG, newest-frame-only buffering."""
    import cv2

    cap = cv2.VideoCapture(device, cv2.CAP_V4L2)
    if not cap.isOpened():
        cap.release()
        return None
    cap.set(cv2.CAP_PROP_FOURCC, cv2.VideoWriter_fourcc(*"MJPG"))
    cap.set(cv2.CAP_PROP_FRAME_WIDTH, width)
    cap.set(cv2.CAP_PROP_FRAME_HEIGHT, height)
    cap.set(cv2.CAP_PROP_FPS, fps)
    cap.set(cv2.CAP_PROP_BUFFERSIZE, 1)
    return cap


CAMERA_DRIVER_GROUP = "rctag_robot.camera_drivers"
CAMERA_DRIVERS: Registry[Callable[..., object]] = Registry(
    CAMERA_DRIVER_GROUP, "camera driver", {"v4l2": "runtime.drivers.camera:open_v4l2"}
)


class CameraHealth:
    """Shared failure bookkeeping of both kinds of camera."""

    def __init__(self, index: int, on_log: Callable[[str, str], None] | None = None) -> None:
        self.index = index
        self.frames = 0
        self.failures = 0
        self.reopens = 0
        self.up = False
        self.on_log = on_log

    def _log(self, level: str, text: str) -> None:
        getattr(log, "warning" if level == "warn" else level)("camera %d: %s", self.index, text)
        if self.on_log is not None:
            self.on_log(level, f"camera {self.index}: {text}")


class SimCameraDevice(CameraHealth):
    """The simulator's camera ``index``; ``factory()`` (re)opens it (a ``SimCamera``)."""

    def __init__(
        self,
        index: int,
        factory: Callable[[], object],
        clock,
        reopen_period_s: float = 1.0,
        on_log=None,
        pool=None,
    ) -> None:
        super().__init__(index, on_log)
        self.pool = pool  # a JobPool: render off the event loop, in parallel with detection
        self.factory = factory
        self.clock = clock
        self.reopen_period_s = reopen_period_s
        self.cap = None
        self._next_open = 0.0
        self._seq = 0
        self.read_s: list[float] = []  # wall time of each read (render + MJPG round trip)
        self.read_cpu_s = 0.0  # thread CPU time of the reads
        self.jpeg_s = 0.0  # of which the MJPG round trip (wall)

    def _read(self):
        w0, c0 = time.perf_counter(), time.thread_time()
        ok, frame = self.cap.read()
        self.read_s.append(time.perf_counter() - w0)
        self.read_cpu_s += time.thread_time() - c0
        jpeg = getattr(self.cap, "last_jpeg", None) if ok else None
        if not isinstance(jpeg, bytes):
            return ok, frame, None
        jpeg_s = getattr(getattr(self.cap, "renderer", None), "jpeg_s", None)
        if isinstance(jpeg_s, float):
            self.jpeg_s += jpeg_s
        return ok, frame, jpeg

    def _ensure_open(self) -> bool:
        if self.cap is not None:
            return True
        if self.clock.now() < self._next_open:
            return False
        try:
            cap = self.factory()
            if hasattr(cap, "isOpened") and not cap.isOpened():
                raise OSError("device did not open")
        except Exception as err:  # noqa: BLE001 -- any device error: log and retry later
            self.failures += 1
            self.up = False
            self._next_open = self.clock.now() + self.reopen_period_s
            self._log("warn", f"open failed ({err}); retrying in {self.reopen_period_s} s")
            return False
        if self.frames or self.failures:
            self.reopens += 1
            self._log("info", "reopened")
        self.cap = cap
        self.up = True
        return True

    async def grab(self, after_t: float = 0.0, timeout: float = 1.0) -> Grab:
        t = self.clock.now()
        if not self._ensure_open():
            return Grab(self.index, False, None, t)
        try:
            if self.pool is not None:
                ok, frame, jpeg = await self.pool.run(self._read)
            else:
                ok, frame, jpeg = self._read()
        except Exception as err:  # noqa: BLE001
            ok, frame, jpeg = False, None, None
            self._log("warn", f"read raised {err!r}")
        if not ok or frame is None:
            self.failures += 1
            self.up = False
            self._log("warn", "read failed; releasing and reopening later")
            with contextlib.suppress(Exception):
                self.cap.release()
            self.cap = None
            self._next_open = self.clock.now() + self.reopen_period_s
            return Grab(self.index, False, None, t)
        self.frames += 1
        self._seq += 1
        return Grab(self.index, True, frame, t, self._seq, jpeg)

    def close(self) -> None:
        if self.cap is not None:
            with contextlib.suppress(Exception):
                self.cap.release()
            self.cap = None


class ThreadedCamera(CameraHealth):
    """A hardware webcam read continuously by its own thread, keeping only the newest frame."""

    def __init__(
        self,
        index: int,
        device: str | int,
        clock,
        width: int = 640,
        height: int = 480,
        fps: float = 30.0,
        reopen_period_s: float = 1.0,
        opener: Callable | str = "v4l2",
        on_log=None,
    ) -> None:
        super().__init__(index, on_log)
        self.device = device
        self.clock = clock
        self.width, self.height, self.fps = width, height, fps
        self.reopen_period_s = reopen_period_s
        # a driver's name (CAMERA_DRIVERS), or the open function itself
        if isinstance(opener, str):
            opener = CAMERA_DRIVERS.get(opener, field="driver")
        self.opener = opener
        self._lock = threading.Lock()
        self._newest: Grab | None = None
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._loop, name=f"camera{index}", daemon=True)
        self._seq = 0

    def start(self) -> None:
        self._thread.start()

    def _loop(self) -> None:
        cap = None
        while not self._stop.is_set():
            if cap is None:
                cap = self.opener(self.device, self.width, self.height, self.fps)
                if cap is None:
                    self._log("warn", f"cannot open {self.device}; retrying")
                    self._stop.wait(self.reopen_period_s)
                    continue
                if self.frames or self.failures:
                    self.reopens += 1
                    self._log("info", f"reopened {self.device}")
                self.up = True
            ok, frame = cap.read()
            t = self.clock.now()
            if not ok or frame is None:
                self.failures += 1
                self.up = False
                self._log("warn", f"{self.device} stopped delivering frames; reopening")
                cap.release()
                cap = None
                self._stop.wait(self.reopen_period_s)
                continue
            self._seq += 1
            self.frames += 1
            with self._lock:
                self._newest = Grab(self.index, True, frame, t, self._seq)
        if cap is not None:
            cap.release()

    def newest(self) -> Grab | None:
        with self._lock:
            return self._newest

    async def grab(self, after_t: float = 0.0, timeout: float = 1.0) -> Grab:
        t0 = self.clock.now()
        while True:
            if not self.up:  # unplugged or never opened: don't hold the observation up
                return Grab(self.index, False, None, self.clock.now())
            g = self.newest()
            if g is not None and g.t >= after_t:
                return g
            if self.clock.now() - t0 > timeout:
                return Grab(self.index, False, None, self.clock.now())
            await self.clock.sleep(0.005)

    def close(self) -> None:
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(timeout=2.0)
