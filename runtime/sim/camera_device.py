"""The simulated webcam: ``read() -> (ok, BGR frame)`` and ``release()``, like ``cv2.VideoCapture``.

``SimCamera(sim, rig, index, seed=0, unplug_at=None, replug_at=None)`` renders camera ``index``
of ``rig`` at the simulated robot's *true* pose and current velocity, at the moment ``read()`` is
called (simulated time: ``sim.now``).  ``sim`` is a :class:`runtime.sim.robot.SimRobot` (or
anything with ``truth_pose()`` and ``now`` and a ``world``/``placement``), or a bare ``World``.

The frame went through the webcam's MJPG compression and is decoded again, as
``cv2.VideoCapture`` returns it; ``last_jpeg`` keeps the compressed bytes (what came over USB),
so the recorder stores them instead of compressing the decoded frame a second time.  No
shortcut: the runtime learns about markers only by running the detector on these pixels.

Fault injection (a USB webcam pulled out and put back):

* from ``unplug_at`` (simulated seconds) until ``replug_at`` the device is gone:
  ``isOpened()`` is False and ``read()`` returns ``(False, None)`` — or raises ``OSError``
  when ``raise_on_unplug`` is set, as some V4L2 backends do (``select() timeout``/``ENODEV``);
* a reader that releases and reopens the camera after ``replug_at`` gets frames again;
* ``drop_prob``: each read fails on its own with this probability (a flaky USB link; seeded);
* ``faults``: the same settings as one object or dict — ``unplug_at``/``replug_at``/
  ``drop_prob``/``raise_on_unplug``, or a port-style ``disconnect_at_s``/``reconnect_after_s``.

Scenes are built once per simulated robot and shared by its cameras (building one renders every
marker's paper texture; the five cameras must not pay that five times).
"""

from __future__ import annotations

import contextlib
import math
import weakref

import numpy as np

from runtime.camera_models import CameraRig, thesis_rig
from runtime.sim.camera_render import CameraRenderer, Scene, SceneConfig, build_scene

_SCENES: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def scene_for(sim, cfg: SceneConfig | None = None) -> Scene:
    """The (cached) render scene of a SimRobot or World."""
    key = getattr(sim, "world", sim)
    try:
        cached = _SCENES.get(key)
    except TypeError:
        cached = None
    if cached is not None and (cfg is None or cached.cfg == cfg):
        return cached
    world = key
    occ = getattr(world, "map", None)
    markers = getattr(world, "markers", None)
    site = getattr(sim, "site", None)
    if occ is None and site is not None:
        occ = site.map
    if markers is None:
        markers = getattr(sim, "markers", [])
    mm = getattr(site, "marker_model", None)
    scene = build_scene(
        occ,
        list(markers or []),
        tag_size=mm.tag_size if mm is not None else 0.155,
        tag_height=mm.mount_height if mm is not None else 0.30,
        cfg=cfg,
    )
    with contextlib.suppress(TypeError):  # objects without weak references are not cached
        _SCENES[key] = scene
    return scene


class SimCamera:
    """One simulated webcam of the rig (see module docstring)."""

    def __init__(
        self,
        sim,
        rig: CameraRig | None = None,
        index: int = 0,
        seed: int = 0,
        unplug_at: float | None = None,
        replug_at: float | None = None,
        raise_on_unplug: bool = False,
        scene: Scene | None = None,
        scene_cfg: SceneConfig | None = None,
        jpeg: bool = True,
        drop_prob: float = 0.0,
        faults=None,
    ) -> None:
        if faults is not None:
            unplug_at, replug_at, drop_prob, raise_on_unplug = _fault_settings(
                faults, unplug_at, replug_at, drop_prob, raise_on_unplug
            )
        if isinstance(rig, int):  # SimCamera(sim, index, rig) also accepted
            rig, index = (index if isinstance(index, CameraRig) else None), rig
        self.sim = sim
        self.rig = rig if rig is not None else thesis_rig()
        if not 0 <= int(index) < len(self.rig):
            raise ValueError(f"camera index {index} not in 0..{len(self.rig) - 1}")
        self.index = int(index)
        self.mount = self.rig[self.index]
        self.scene = scene if scene is not None else scene_for(sim, scene_cfg)
        # Each camera's noise is its own stream: seed and index together.
        ss = np.random.SeedSequence([int(seed), self.index, 0x5CA3])
        self.renderer = CameraRenderer(
            self.scene, self.mount.model, seed=int(ss.generate_state(1)[0]), jpeg=jpeg
        )
        self.unplug_at = unplug_at
        self.replug_at = replug_at
        self.raise_on_unplug = raise_on_unplug
        if not 0.0 <= float(drop_prob) <= 1.0:
            raise ValueError(f"drop_prob must be in [0, 1], got {drop_prob}")
        self.drop_prob = float(drop_prob)
        self._fault_rng = np.random.default_rng([int(seed), self.index, 0xD209])
        self.dropped = 0
        self.frames = 0
        self._released = False
        self.last_info = None
        self.last_jpeg: bytes | None = None  # the MJPG bytes of the last frame read

    # --- cv2.VideoCapture-like interface -------------------------------------------------------
    def _now(self) -> float:
        now = getattr(self.sim, "now", 0.0)
        return float(now() if callable(now) else now)

    def unplugged(self) -> bool:
        t = self._now()
        if self.unplug_at is None or t < self.unplug_at:
            return False
        return self.replug_at is None or t < self.replug_at

    def isOpened(self) -> bool:  # noqa: N802 -- cv2.VideoCapture's name
        return not self._released and not self.unplugged()

    def read(self) -> tuple[bool, np.ndarray | None]:
        if self._released:
            return False, None
        if self.unplugged():
            if self.raise_on_unplug:
                raise OSError(19, f"camera {self.index}: No such device (unplugged)")
            return False, None
        if self.drop_prob and self._fault_rng.random() < self.drop_prob:
            self.dropped += 1
            return False, None
        pose = self._truth_pose()
        x, y, z, yaw = self.rig.camera_pose(pose, self.index)
        frame, info = self.renderer.render(
            x,
            y,
            yaw,
            velocity=self._velocity(),
            mount_yaw=self.mount.yaw,
            cam_z=z,
            with_info=True,
        )
        self.last_info = info
        self.last_jpeg = self.renderer.last_jpeg
        self.frames += 1
        return True, frame

    def release(self) -> None:
        self._released = True

    def get(self, prop: int) -> float:
        """The few ``cv2.CAP_PROP_*`` a reader asks for: width (3), height (4), fps (5)."""
        m = self.mount.model
        return {3: float(m.width), 4: float(m.height), 5: 30.0}.get(int(prop), 0.0)

    # --- robot state ---------------------------------------------------------------------------
    def _truth_pose(self):
        if hasattr(self.sim, "truth_pose"):
            return self.sim.truth_pose()
        w = self.sim
        return (w.x, w.y, w.theta)

    def _velocity(self) -> tuple[float, float]:
        w = getattr(self.sim, "world", self.sim)
        vl = float(getattr(w, "v_left", 0.0))
        vr = float(getattr(w, "v_right", 0.0))
        om = float(getattr(w, "yaw_rate", 0.0))
        v = 0.5 * (vl + vr)
        if not (math.isfinite(v) and math.isfinite(om)):
            return 0.0, 0.0
        return v, om


def _fault_settings(faults, unplug_at, replug_at, drop_prob, raise_on_unplug):
    get = faults.get if isinstance(faults, dict) else lambda k, d=None: getattr(faults, k, d)
    unplug_at = get("unplug_at", get("disconnect_at_s", unplug_at))
    replug_at = get("replug_at", replug_at)
    after = get("reconnect_after_s", None)
    if replug_at is None and after is not None and unplug_at is not None:
        replug_at = unplug_at + after
    return (
        unplug_at,
        replug_at,
        get("drop_prob", drop_prob),
        bool(get("raise_on_unplug", raise_on_unplug)),
    )


__all__ = ["SimCamera", "scene_for"]
