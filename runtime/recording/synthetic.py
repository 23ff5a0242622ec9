"""A small synthetic world and message stream for the recorders' tests and benchmark.

Not a simulator: the robot drives a straight line at constant speed and every message type is
emitted at a fixed rate with deterministic (seeded) content, so a test knows exactly what a
recording must hold.
"""

from __future__ import annotations

import math
from pathlib import Path

import cv2
import numpy as np

from placement.occupancy import OccupancyMap
from placement.placement_file import Marker, Placement
from placement.site import MarkerModel, Site
from runtime.messages import (
    CameraFrame,
    CreateSensors,
    DriveCommand,
    FilterEstimate,
    GroundTruth,
    GyroSample,
    LogLine,
    NavEvent,
    Odometry,
    TagDetection,
    TagDetections,
)


def make_site(directory: str | Path) -> tuple[Site, Placement]:
    """A 6 m × 5 m walled room with a 3-waypoint route and two markers, saved in ``directory``."""
    from codec import is_valid_id

    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    free = np.ones((100, 120), dtype=bool)
    free[:2, :] = free[-2:, :] = free[:, :2] = free[:, -2:] = False
    occ = OccupancyMap.from_free_mask(free, 0.05, (0.0, 0.0))
    wps = np.array([[1.0, 1.0], [4.5, 1.0], [4.5, 3.5]])
    site = Site("synthetic", occ, wps, (1.0, 1.0, 0.0), MarkerModel())
    site_path = site.save(directory / "site.yaml")
    from placement.site import load_site

    site = load_site(site_path)
    ids = [i for i in range(1, 400) if is_valid_id(i)][:2]
    markers = [Marker(ids[0], 0.15, 2.5, 0.0), Marker(ids[1], 3.0, 4.85, -math.pi / 2)]
    placement = Placement(site, markers, {"algorithm": "manual"})
    placement.save(directory / "placement.yaml")
    from placement.placement_file import load_placement

    return site, load_placement(directory / "placement.yaml")


def jpeg(width: int = 64, height: int = 48, seed: int = 0, quality: int = 80) -> bytes:
    rng = np.random.default_rng(seed)
    img = rng.integers(0, 255, size=(height, width, 3), dtype=np.uint8)
    ok, buf = cv2.imencode(".jpg", img, [cv2.IMWRITE_JPEG_QUALITY, quality])
    assert ok
    return buf.tobytes()


def messages(
    seconds: float,
    *,
    dt: float = 0.02,
    camera_period: float = 0.5,
    cameras: int = 5,
    filters: tuple[str, ...] = ("thesis",),
    n_particles: int = 500,
    frame_size: tuple[int, int] = (64, 48),
    seed: int = 0,
):
    """Yield messages in run-time order: gyro, odometry, truth, Create state every ``dt``;
    frames + detections from every camera and one estimate per filter every ``camera_period``;
    a nav event and a log line every second."""
    rng = np.random.default_rng(seed)
    frames = [jpeg(*frame_size, seed=s) for s in range(4)]
    n = int(round(seconds / dt))
    cam_every = max(1, int(round(camera_period / dt)))
    v = 0.2
    x = y = th = 0.0
    snapshot = 0
    for k in range(n):
        t = round(k * dt, 9)
        d_lin = v * dt if k else 0.0
        d_ang = 0.01 * dt if k else 0.0
        x += d_lin * math.cos(th)
        y += d_lin * math.sin(th)
        th += d_ang
        yield CreateSensors(t, k % 97 == 5, False, False, int(d_lin * 1000), 0, 2, 2000, 2600)
        yield GyroSample(t, k, 0.01 + 1e-3 * math.sin(k), 100 + k % 7, 30.5)
        yield Odometry(t, x, y, th, d_lin, d_ang, "gyro")
        yield GroundTruth(t, 1.0 + x, 1.0 + y, th)
        if k % 50 == 0:
            yield DriveCommand(t, 200, 32767)
            yield NavEvent(t, "observe", k // 50, {"k": k, "why": "1 m"})
            yield LogLine(t, "info", "nav", f"tick {k}")
        if k % cam_every == 0:
            for c in range(cameras):
                seq = k // cam_every
                w, h = frame_size
                yield CameraFrame(t, c, seq, frames[(seq + c) % len(frames)], w, h, snapshot)
                corners = np.array([[1, 2], [11, 2], [11, 12], [1, 12]], np.float32) + c
                det = TagDetection(17 + c, "rctag", corners, c % 3, 0.5 + 0.1 * c)
                yield TagDetections(t + 1e-3, c, seq, (det,) if c % 2 == 0 else (), snapshot, 0.004)
            snapshot += 1
            for i, name in enumerate(filters):
                P = np.column_stack(
                    [
                        1.0 + x + rng.normal(0, 0.1, n_particles),
                        1.0 + y + rng.normal(0, 0.1, n_particles),
                        th + rng.normal(0, 0.05, n_particles),
                    ]
                )
                w = rng.random(n_particles)
                w /= w.sum()
                mean = np.array([1.0 + x + 0.01 * i, 1.0 + y, th])
                cov = np.cov(P.T)
                yield FilterEstimate(
                    t + 2e-3,
                    name,
                    mean,
                    cov,
                    float(1.0 / np.sum(w**2)),
                    0.1 + 0.01 * i,
                    P,
                    w,
                    {"update": 0.5},
                )
