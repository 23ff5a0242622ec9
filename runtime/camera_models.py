"""Camera models and the five-camera rig of thesis §5.2 (fig. 5.2–5.3).

The thesis robot carried five webcams at equal 72° intervals on top of an iRobot Create: three
Microsoft LifeCam HD-3000 (MLC3000) and two Logitech C310 (LC310), each with a horizontal field
of view "limited to 60° or less".  The thesis does not say which mount holds which model; we
alternate them, MLC3000 at yaw 0° (straight ahead), 144° and 288°, LC310 at 72° and 216°, so the
forward camera is the wider MLC3000 and the two LC310 are never adjacent.

Numbers the thesis leaves open and we chose (all fields are configurable):

* Resolution 640×480 for both (the MJPG mode the cameras were run in on the robot).
* Horizontal FOV: MLC3000 57°, LC310 50° (the C310's datasheet diagonal of 60° at 4:3 gives
  ≈50° horizontal; the LifeCam's 68.5° diagonal is for 16:9 and its 4:3 mode crops it to ≈57°).
* Lens height above the floor 0.11 m for both (a webcam clipped to the top of the 7.6 cm Create).
  With a level camera and the tag centre at 0.30 m this height is what sets the thesis's
  r = 0.7 m: closer than that the tag's top edge leaves the vertical field of view
  (``robot-sim calibrate`` shows it).
* Sensor noise (read noise and shot-noise gain, in 8-bit grey levels), exposure time (for motion
  blur) and MJPG quality.  The LC310 is a little noisier and compresses harder.
* The default detector profile is the model name: the codec's per-camera detector parameters
  (thesis §3.3.3: σ, t_w, t_c estimated for each camera).
* No lens distortion (``dist`` is all zero): the thesis does not calibrate its webcams.

On hardware the intrinsics come from a calibration (``rctag calibrate-camera``, named per camera
in ``robot.yaml``): :func:`with_intrinsics` returns the model with the measured fx, fy, cx, cy
and distortion, and ``hfov`` then follows from the calibrated fx, 2·atan(width / 2 / fx).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np


@dataclass(frozen=True)
class CameraModel:
    """A pinhole webcam: geometry, mounting height, noise and its detector profile."""

    name: str
    width: int = 640
    height: int = 480
    hfov_deg: float = 57.0
    mount_height: float = 0.11  # lens centre above the floor, m
    read_noise: float = 2.0  # grey levels (σ) at unit gain
    shot_gain: float = 0.08  # variance per grey level of signal (photon noise)
    exposure_s: float = 0.02  # exposure time: how far the image smears while the robot moves
    jpeg_quality: int = 80  # MJPG quality of the webcam stream
    detector_profile: str = ""  # codec.Detector profile; "" means "same as name"
    dist: tuple[float, float, float, float, float] = (0.0, 0.0, 0.0, 0.0, 0.0)
    # Calibrated intrinsics in pixels (None: the nominal pinhole from hfov_deg, square pixels,
    # the principal point at the image centre).  Set them with :func:`with_intrinsics`.
    fx_px: float | None = None
    fy_px: float | None = None
    cx_px: float | None = None
    cy_px: float | None = None

    @property
    def calibrated(self) -> bool:
        """True when fx, fy, cx, cy come from a calibration, not from ``hfov_deg``."""
        return self.fx_px is not None

    @property
    def hfov(self) -> float:
        """Horizontal field of view in radians (of the pinhole part, when calibrated)."""
        if self.fx_px is not None:
            return 2.0 * math.atan((self.width / 2.0) / self.fx_px)
        return math.radians(self.hfov_deg)

    @property
    def fx(self) -> float:
        if self.fx_px is not None:
            return self.fx_px
        return (self.width / 2.0) / math.tan(math.radians(self.hfov_deg) / 2.0)

    @property
    def fy(self) -> float:
        return self.fy_px if self.fy_px is not None else self.fx  # nominal: square pixels

    @property
    def cx(self) -> float:
        return self.cx_px if self.cx_px is not None else (self.width - 1) / 2.0

    @property
    def cy(self) -> float:
        return self.cy_px if self.cy_px is not None else (self.height - 1) / 2.0

    @property
    def vfov(self) -> float:
        """Vertical field of view in radians."""
        return 2.0 * math.atan((self.height / 2.0) / self.fy)

    @property
    def K(self) -> np.ndarray:
        """3×3 intrinsic matrix."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    @property
    def profile(self) -> str:
        return self.detector_profile or self.name

    def to_dict(self) -> dict:
        return {
            "name": self.name,
            "width": self.width,
            "height": self.height,
            "hfov_deg": round(math.degrees(self.hfov), 6),
            "vfov_deg": round(math.degrees(self.vfov), 3),
            "fx": round(self.fx, 3),
            "fy": round(self.fy, 3),
            "cx": self.cx,
            "cy": self.cy,
            "mount_height": self.mount_height,
            "read_noise": self.read_noise,
            "shot_gain": self.shot_gain,
            "exposure_s": self.exposure_s,
            "jpeg_quality": self.jpeg_quality,
            "detector_profile": self.profile,
            "dist": list(self.dist),
            "calibrated": self.calibrated,
        }


MLC3000 = CameraModel(
    name="MLC3000",
    hfov_deg=57.0,
    mount_height=0.11,
    read_noise=2.0,
    shot_gain=0.08,
    exposure_s=0.02,
    jpeg_quality=80,
)
LC310 = CameraModel(
    name="LC310",
    hfov_deg=50.0,
    mount_height=0.11,
    read_noise=2.5,
    shot_gain=0.10,
    exposure_s=0.025,
    jpeg_quality=75,
)
MODELS: dict[str, CameraModel] = {m.name: m for m in (MLC3000, LC310)}


@dataclass(frozen=True)
class CameraMount:
    """One camera on the robot: its model and where it points (yaw from the robot's heading)."""

    index: int
    model: CameraModel
    yaw: float  # radians, counter-clockwise from the robot's forward axis
    offset: float = 0.0  # lens distance from the robot's centre along ``yaw``, m

    @property
    def mount_height(self) -> float:
        return self.model.mount_height


@dataclass(frozen=True)
class CameraRig:
    mounts: tuple[CameraMount, ...] = field(default_factory=tuple)

    def __len__(self) -> int:
        return len(self.mounts)

    def __getitem__(self, i: int) -> CameraMount:
        return self.mounts[i]

    def __iter__(self):
        return iter(self.mounts)

    def camera_pose(self, robot_pose, index: int) -> tuple[float, float, float, float]:
        """World (x, y, z, yaw) of camera ``index`` for robot pose (x, y, theta)."""
        m = self.mounts[index]
        x, y, th = (float(v) for v in robot_pose)
        yaw = th + m.yaw
        return (
            x + m.offset * math.cos(yaw),
            y + m.offset * math.sin(yaw),
            m.model.mount_height,
            yaw,
        )


RIG_MODEL_ORDER = ("MLC3000", "LC310", "MLC3000", "LC310", "MLC3000")


def thesis_rig(
    models: dict[str, CameraModel] | None = None,
    order: tuple[str, ...] = RIG_MODEL_ORDER,
    offset: float = 0.12,
) -> CameraRig:
    """The five-camera rig: yaw 0, 72, 144, 216, 288° with the models in ``order``.

    ``offset`` puts each lens 0.12 m out from the robot's centre (the webcams sat near the rim of
    the 0.17 m-radius Create).  Pass ``models`` to override individual camera models.
    """
    models = {**MODELS, **(models or {})}
    n = len(order)
    mounts = tuple(
        CameraMount(i, models[name], math.radians(360.0 * i / n), offset)
        for i, name in enumerate(order)
    )
    return CameraRig(mounts)


def with_height(model: CameraModel, mount_height: float) -> CameraModel:
    return replace(model, mount_height=float(mount_height))


def with_intrinsics(
    model: CameraModel,
    width: int,
    height: int,
    fx: float,
    fy: float,
    cx: float,
    cy: float,
    dist: tuple[float, ...] = (0.0, 0.0, 0.0, 0.0, 0.0),
) -> CameraModel:
    """``model`` with calibrated intrinsics (pixels) for ``width``×``height`` frames.

    ``hfov_deg`` is set to the calibrated angle of view too, so code that reads the field and
    code that reads :attr:`CameraModel.hfov` agree.
    """
    d = tuple(float(v) for v in dist)
    if len(d) != 5:
        raise ValueError(f"dist must hold 5 coefficients (k1 k2 p1 p2 k3), got {len(d)}")
    return replace(
        model,
        width=int(width),
        height=int(height),
        hfov_deg=math.degrees(2.0 * math.atan((width / 2.0) / float(fx))),
        fx_px=float(fx),
        fy_px=float(fy),
        cx_px=float(cx),
        cy_px=float(cy),
        dist=d,  # type: ignore[arg-type]
    )


__all__ = [
    "LC310",
    "MLC3000",
    "MODELS",
    "RIG_MODEL_ORDER",
    "CameraModel",
    "CameraMount",
    "CameraRig",
    "thesis_rig",
    "with_height",
    "with_intrinsics",
]
