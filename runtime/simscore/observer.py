"""The fast engine's observer: a snapshot from the detection model instead of rendered frames.

It stands where :class:`runtime.pipeline.observer.Observer` stands in ``robot-run`` and returns
the same :class:`~runtime.pipeline.observer.SnapshotResult`, so the executor turns it into the
filter's observation with the same code.  The tags read and their pixel corners come from
:meth:`runtime.simscore.sensor.FastSensor.read_sightings` at the robot's true pose (the
detection table fitted through the renderer and the detector); every camera delivers a frame.
Like the simulator's cameras (which render on the spot) a snapshot takes no simulated time.
"""

from __future__ import annotations

import numpy as np

from runtime.messages import TagDetection, TagDetections
from runtime.pipeline.observer import SnapshotResult


class FastObserver:
    def __init__(self, sensor, robot, clock, rng: np.random.Generator, family: str) -> None:
        self.sensor = sensor
        self.robot = robot
        self.clock = clock
        self.rng = rng
        self.family = family
        self.cameras = list(range(len(sensor.mounts)))
        self.snapshots = 0

    async def snapshot(self, index: int) -> SnapshotResult:
        t = self.clock.now()
        _ids, sightings = self.sensor.read_sightings(
            self.rng, self.robot.truth_pose(), self.cameras
        )
        per_cam: dict[int, list] = {c: [] for c in self.cameras}
        for s in sightings:
            corners = np.asarray(s.corners, dtype=np.float32).reshape(4, 2)
            per_cam[s.camera].append(TagDetection(s.tag_id, self.family, corners, 0, 1.0))
        res = SnapshotResult(index, t, cameras_ok=list(self.cameras))
        for c in self.cameras:
            res.detections.append(TagDetections(t, c, self.snapshots, tuple(per_cam[c]), index))
        self.snapshots += 1
        return res


__all__ = ["FastObserver"]
