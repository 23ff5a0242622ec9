"""Observation snapshots: grab a frame from every camera, detect tags off the event loop, publish.

A snapshot grabs the five frames back to back (the robot stands still), then sends each frame to
the worker pool, where the tag detector and the JPEG encoder run (both release the GIL, so the
event loop keeps serving the serial ports).  For every frame the bus gets a
:class:`~runtime.messages.CameraFrame` (the JPEG the recorder stores) and a
:class:`~runtime.messages.TagDetections`.  The snapshot's result lists the detected IDs and the
cameras that actually delivered a frame: a dead camera saw nothing, so the filter's blind-spot
rule must leave it out (:meth:`Snapshot.fov`).  A camera that kept its own MJPG bytes (the
simulator's: :class:`~runtime.drivers.camera.Grab` ``jpeg``) has them recorded as they are.
"""

from __future__ import annotations

import asyncio
import time
from dataclasses import dataclass, field

import cv2
import numpy as np

from runtime.drivers.camera import Grab
from runtime.messages import CameraFrame, LogLine, TagDetection, TagDetections


@dataclass
class SnapshotResult:
    index: int
    t: float
    detections: list[TagDetections] = field(default_factory=list)
    cameras_ok: list[int] = field(default_factory=list)

    @property
    def ids(self) -> list[int]:
        return sorted({d.tag_id for td in self.detections for d in td.detections})

    def fov(self, rig, max_range: float | None = None):
        """The CameraFov of the cameras that delivered a frame (None if none did)."""
        from runtime.localization.fov import CameraFov

        ok = [rig[i] for i in self.cameras_ok]
        if not ok:
            return None
        return CameraFov(tuple(m.yaw for m in ok), tuple(m.model.hfov / 2.0 for m in ok), max_range)


def _detect_and_encode(
    detector, frame: np.ndarray, jpeg_quality: int, encode: bool, jpeg: bytes | None = None
):
    """Detect; and, when recording, the frame's JPEG: the camera's own bytes when it kept them
    (a webcam streams MJPG: compressing the decoded frame again would only lose quality and
    time), else encoded here.  Returns (detections, jpeg, detect s, encode s, thread CPU s)."""
    c0 = time.thread_time()
    t0 = time.perf_counter()
    dets = detector.detect(frame)
    t1 = time.perf_counter()
    if not encode:
        jpeg = b""
    elif jpeg is None:
        ok, buf = cv2.imencode(".jpg", frame, [cv2.IMWRITE_JPEG_QUALITY, int(jpeg_quality)])
        jpeg = buf.tobytes() if ok else b""
    return dets, jpeg, t1 - t0, time.perf_counter() - t1, time.thread_time() - c0


class Observer:
    def __init__(
        self,
        cameras: list,
        detectors: list,
        jobs,
        bus,
        clock,
        jpeg_quality: int = 80,
        record_frames: bool = True,
    ) -> None:
        self.cameras = cameras
        self.detectors = detectors
        self.jobs = jobs
        self.bus = bus
        self.clock = clock
        self.jpeg_quality = jpeg_quality
        self.record_frames = record_frames
        self.snapshots = 0
        self.errors = 0
        self.frame_seq = [0] * len(cameras)
        self.detect_s: list[float] = []
        self.encode_s: list[float] = []  # frames this process compressed itself
        self.latency_s: list[float] = []
        self.work_cpu_s = 0.0  # thread CPU time of detection + encoding
        self.snapshot_wall_s = 0.0  # wall time from the grabs to the last result, summed

    async def snapshot(self, index: int) -> SnapshotResult:
        t = self.clock.now()
        wall0 = time.perf_counter()
        try:
            return await self._snapshot(index, t)
        finally:
            self.snapshot_wall_s += time.perf_counter() - wall0

    async def _snapshot(self, index: int, t: float) -> SnapshotResult:
        # All cameras at once (each waits for its first frame after ``t``), so the frames of
        # one snapshot are taken close together.  Simulated cameras render on the spot, at the
        # same simulated instant.  Each frame goes to detection as soon as it is there, not
        # after the last camera's: the worker pool's threads then never wait for a slow
        # frame of another camera.
        outcomes = await asyncio.gather(
            *(self._grab_and_process(c, t, index) for c in self.cameras)
        )
        res = SnapshotResult(index, t)
        done = []
        for g, d in outcomes:
            if not g.ok or g.frame is None:
                continue
            res.cameras_ok.append(g.camera)
            done.append(d)
        if done:
            # Published in camera order, not completion order, so a recording is reproducible.
            for d in done:
                if isinstance(d, BaseException):
                    # A detector error loses that frame, not the run; the camera then counts as
                    # blind for this snapshot.
                    self.errors += 1
                    self.bus.publish(LogLine(t, "error", "detector", f"{type(d).__name__}: {d}"))
                    continue
                res.detections.append(self._publish(*d, index))
            ok = {td.camera for td in res.detections}
            res.cameras_ok = [c for c in res.cameras_ok if c in ok]
        self.snapshots += 1
        return res

    async def _grab_and_process(self, camera, t: float, snap_index: int):
        """(grab, detection result or the detector's exception); no detection without a frame."""
        g: Grab = await camera.grab(after_t=t)
        if not g.ok or g.frame is None:
            return g, None
        try:
            return g, await self._process(g, snap_index)
        except Exception as err:  # noqa: BLE001 -- handled like gather(return_exceptions=True)
            return g, err

    async def _process(self, g: Grab, snap_index: int):
        wall0 = time.perf_counter()
        dets, jpeg, t_det, t_enc, cpu = await self.jobs.run(
            _detect_and_encode,
            self.detectors[g.camera],
            g.frame,
            self.jpeg_quality,
            self.record_frames,
            g.jpeg,
        )
        self.work_cpu_s += cpu
        return g, dets, jpeg, t_det, t_enc, time.perf_counter() - wall0

    def _publish(self, g: Grab, dets, jpeg, t_det, t_enc, latency, snap_index) -> TagDetections:
        self.detect_s.append(t_det)
        if g.jpeg is None:
            self.encode_s.append(t_enc)
        self.latency_s.append(latency)
        seq = self.frame_seq[g.camera]
        self.frame_seq[g.camera] += 1
        h, w = g.frame.shape[:2]
        if self.record_frames:
            self.bus.publish(
                CameraFrame(g.t, g.camera, seq, jpeg, int(w), int(h), snapshot=snap_index)
            )
        td = TagDetections(
            t=g.t,
            camera=g.camera,
            frame_seq=seq,
            detections=tuple(
                TagDetection(
                    int(d.tag_id),
                    str(d.family),
                    np.asarray(d.corners, dtype=np.float32),
                    int(d.corrected_bytes),
                    float(d.quality),
                )
                for d in dets
            ),
            snapshot=snap_index,
            latency_s=latency,
        )
        self.bus.publish(td)
        return td
