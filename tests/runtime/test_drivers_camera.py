"""Camera readers: the hardware reader thread keeps the newest frame and reopens a camera that
stops delivering; the simulator's camera device survives an unplug.  Also the robot file."""

import asyncio
import math
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from plumbing.errors import InputError
from runtime.clock import SimClock, WallClock
from runtime.drivers.camera import SimCameraDevice, ThreadedCamera
from runtime.robot_config import load_robot_config

ROOT = Path(__file__).resolve().parents[2]


class FakeCapture:
    """Stands in for cv2.VideoCapture: frames numbered in pixel (0, 0); fails after ``n_ok``."""

    def __init__(self, n_ok, counter):
        self.n_ok, self.counter = n_ok, counter
        self.read_count = 0
        self.released = False

    def read(self):
        time.sleep(0.002)
        self.read_count += 1
        if self.read_count > self.n_ok:
            return False, None
        with self.counter["lock"]:
            self.counter["frame"] += 1
            k = self.counter["frame"]
        img = np.zeros((4, 4, 3), np.uint8)
        img[0, 0, 0] = k % 256
        return True, img

    def release(self):
        self.released = True


def test_threaded_reader_keeps_the_newest_frame_and_reopens_after_a_failure():
    counter = {"frame": 0, "lock": threading.Lock()}
    opened = []

    def opener(device, w, h, fps):
        cap = FakeCapture(20, counter)
        opened.append(cap)
        return cap

    clock = WallClock()
    cam = ThreadedCamera(0, "/dev/fake", clock, reopen_period_s=0.01, opener=opener)
    cam.start()
    try:
        deadline = time.monotonic() + 5
        while cam.reopens < 2 and time.monotonic() < deadline:
            time.sleep(0.01)
        t_req = clock.now()
        g = asyncio.run(cam.grab(after_t=t_req, timeout=1.0))
        newest_after = cam.frames
    finally:
        cam.close()
    assert cam.reopens >= 2 and cam.failures >= 2
    assert all(c.released for c in opened[:-1])
    # A frame captured after the request, the newest one at that moment (nothing queued).
    assert g.ok and g.t >= t_req
    assert g.frame[0, 0, 0] == g.seq % 256
    assert newest_after - g.seq <= 2


def test_sim_camera_device_logs_failures_and_reopens_after_replug():
    class Unpluggable:
        def __init__(self, clock):
            self.clock = clock

        def isOpened(self):
            return not (1.0 <= self.clock.now() < 2.0)

        def read(self):
            return (True, np.zeros((2, 2, 3), np.uint8)) if self.isOpened() else (False, None)

        def release(self):
            pass

    clock = SimClock()
    logs = []
    dev = SimCameraDevice(
        0,
        lambda: Unpluggable(clock),
        clock,
        reopen_period_s=0.5,
        on_log=lambda lvl, t: logs.append(lvl),
    )

    async def go():
        oks = []
        for t in (0.5, 1.2, 1.8, 2.4, 2.6):
            clock.set_time(t)
            oks.append((await dev.grab()).ok)
        return oks

    assert asyncio.run(go()) == [True, False, False, True, True]
    assert dev.failures >= 2 and dev.reopens == 1
    assert "warn" in logs


def test_robot_example_yaml_is_the_thesis_robot():
    cfg = load_robot_config(ROOT / "robot.example.yaml")
    rig = cfg.rig()
    assert len(rig) == 5
    assert [round(math.degrees(m.yaw)) for m in rig] == [0, 72, 144, 216, 288]
    assert [m.model.name for m in rig].count("MLC3000") == 3
    assert cfg.create.baud == 57600 and cfg.gyro.enabled
    assert cfg.detector_profile(1) == "LC310"


@pytest.mark.parametrize(
    "text, field",
    [
        ("create: {port: x}\ncameras: []\n", "cameras"),
        (
            "create: {port: x, mode: turbo}\n"
            "cameras: [{device: 0, model: LC310, mount_yaw_deg: 0}]",
            "create.mode",
        ),
        (
            "create: {port: x}\ngyro: {enabled: true}\n"
            "cameras: [{device: 0, model: LC310, mount_yaw_deg: 0}]",
            "gyro",
        ),
        (
            "create: {port: x}\ncameras: [{device: 0, model: LC310, mount_yaw_deg: 0}]\n"
            "detector: {params: {bogus: 1}}",
            "detector",
        ),
        (
            "create: {port: x}\ncameras: [{device: 0, model: LC310, mount_yaw_deg: 0}]\nwat: 1",
            "wat",
        ),
    ],
)
def test_bad_robot_files_name_the_field(tmp_path, text, field):
    p = tmp_path / "robot.yaml"
    p.write_text(text)
    with pytest.raises(InputError) as e:
        load_robot_config(p)
    assert str(e.value).startswith(f"{p}: ") and field in str(e.value)


def test_sim_camera_grab_carries_the_webcams_own_mjpg_bytes():
    """The recorder stores the bytes the simulated webcam compressed (no second encode): they
    decode to exactly the frame the detector sees."""
    import cv2

    from placement.placement_file import load_placement
    from runtime.camera_models import thesis_rig
    from runtime.sim.camera_device import SimCamera
    from runtime.sim.robot import SimRobot

    pl = load_placement("cd.yaml")
    clock = SimClock()
    with SimRobot(pl.site, pl, seed=0) as sim:
        dev = SimCameraDevice(0, lambda: SimCamera(sim, thesis_rig(), 0, seed=0), clock)
        g = asyncio.run(dev.grab())
        assert g.ok and isinstance(g.jpeg, bytes) and g.jpeg[:2] == b"\xff\xd8"
        decoded = cv2.imdecode(np.frombuffer(g.jpeg, np.uint8), cv2.IMREAD_GRAYSCALE)
        assert np.array_equal(decoded, g.frame[:, :, 0])
        assert len(dev.read_s) == 1 and dev.read_cpu_s > 0.0 and dev.jpeg_s > 0.0
        raw = SimCamera(sim, thesis_rig(), 1, seed=0, jpeg=False)  # no MJPG, no bytes
        dev2 = SimCameraDevice(1, lambda: raw, clock)
        assert asyncio.run(dev2.grab()).jpeg is None


def test_a_capture_without_bytes_gives_a_grab_without_jpeg():
    dev = SimCameraDevice(
        0, lambda: FakeCapture(5, {"frame": 0, "lock": threading.Lock()}), SimClock()
    )
    g = asyncio.run(dev.grab())
    assert g.ok and g.jpeg is None
