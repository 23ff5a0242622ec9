"""The observer's snapshot: each frame is detected as soon as its camera delivered it, results
are published in camera order, a camera's own MJPG bytes are recorded as they are, and a frame
without them is encoded; a detector error costs that frame only."""

import asyncio

import cv2
import numpy as np

from runtime.bus import Bus
from runtime.clock import SimClock
from runtime.drivers.camera import Grab
from runtime.messages import CameraFrame, LogLine, TagDetections
from runtime.pipeline.jobs import JobPool
from runtime.pipeline.observer import Observer


class Camera:
    def __init__(self, index, delay, jpeg=None, ok=True):
        self.index, self.delay, self.jpeg, self.ok = index, delay, jpeg, ok

    async def grab(self, after_t=0.0):
        await asyncio.sleep(self.delay)
        frame = np.full((8, 8, 3), 10 * self.index, np.uint8)
        return Grab(self.index, self.ok, frame if self.ok else None, after_t, 1, self.jpeg)


class Detector:
    def __init__(self, log, fail=False):
        self.log, self.fail = log, fail

    def detect(self, frame):
        self.log.append(int(frame[0, 0, 0]) // 10)
        if self.fail:
            raise ValueError("broken detector")
        return []


def _run(cameras, detectors):
    bus = Bus()
    seen = []
    bus.taps.append(seen.append)
    jobs = JobPool(1)
    obs = Observer(cameras, detectors, jobs, bus, SimClock())
    try:
        res = asyncio.run(obs.snapshot(0))
    finally:
        jobs.shutdown()
    return res, seen, obs


def test_a_fast_camera_is_detected_before_a_slow_one_delivers_and_order_is_kept():
    order = []
    cams = [Camera(0, 0.3), Camera(1, 0.0)]
    res, seen, obs = _run(cams, [Detector(order), Detector(order)])
    assert order == [1, 0]  # camera 1's frame went to detection while camera 0 was still busy
    frames = [m.camera for m in seen if isinstance(m, CameraFrame)]
    dets = [m.camera for m in seen if isinstance(m, TagDetections)]
    assert frames == [0, 1] and dets == [0, 1] and res.cameras_ok == [0, 1]


def test_the_cameras_own_bytes_are_recorded_and_others_encoded():
    own = b"\xff\xd8own-mjpg"
    cams = [Camera(0, 0.0, jpeg=own), Camera(1, 0.0)]
    res, seen, obs = _run(cams, [Detector([]), Detector([])])
    jpegs = {m.camera: m.jpeg for m in seen if isinstance(m, CameraFrame)}
    assert jpegs[0] == own
    decoded = cv2.imdecode(np.frombuffer(jpegs[1], np.uint8), cv2.IMREAD_COLOR)
    assert decoded.shape == (8, 8, 3)
    assert len(obs.encode_s) == 1  # only camera 1's frame was compressed here


def test_a_detector_error_or_a_dead_camera_loses_that_frame_only():
    cams = [Camera(0, 0.0), Camera(1, 0.0, ok=False), Camera(2, 0.0)]
    res, seen, obs = _run(cams, [Detector([]), Detector([]), Detector([], fail=True)])
    assert res.cameras_ok == [0] and obs.errors == 1
    assert any(isinstance(m, LogLine) and "broken detector" in m.text for m in seen)
