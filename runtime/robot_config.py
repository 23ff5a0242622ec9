"""The robot file (``robot.yaml``): serial ports, cameras, gyro, detector, motion and navigation.

``robot-run --robot robot.yaml`` drives real hardware with it; without ``--robot`` the run uses
:func:`default_robot_config` (the thesis robot, §5.2) on the simulator, whose ports and cameras
replace the device names.  See ``robot.example.yaml`` at the repository root.

Validated with pydantic; a bad file raises :class:`plumbing.errors.InputError` naming the file, the
field and the problem (``robot.yaml: cameras.2.model: unknown camera model 'C920' ...``).

A camera may name its calibration file (``calibration: cam0.yaml``, relative to the robot file's
folder, written by ``rctag calibrate-camera``).  :func:`load_robot_config` reads it with
:func:`codec.calibration_file.load_camera_calibration` and copies the measured intrinsics into
the camera's ``intrinsics`` field, so the rig (:meth:`RobotConfig.rig`) uses the calibrated fx,
fy, cx, cy and distortion instead of the model's nominal ones, and a recording, which stores the
validated config, replays with the same intrinsics without the calibration file beside it.
"""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from codec.calibration_file import intrinsics_problem, load_camera_calibration
from placement.validation import validate
from plumbing.errors import InputError
from plumbing.yaml_input import read_yaml
from runtime.camera_models import (
    MODELS,
    RIG_MODEL_ORDER,
    CameraModel,
    CameraMount,
    CameraRig,
    with_intrinsics,
)
from runtime.navigation.executor import MotionParams
from runtime.navigation.procedure import NavParams

# allow_inf_nan=False: a NaN otherwise fails every bound with a misleading "should be <= 360".
_STRICT = ConfigDict(extra="forbid", allow_inf_nan=False)


class CreateSpec(BaseModel):
    model_config = _STRICT
    port: str = Field(min_length=1)
    baud: int = Field(57600, gt=0)
    mode: Literal["safe", "full"] = "safe"
    sensors: Literal["stream", "query"] = "stream"
    reconnect_attempts: int = Field(20, ge=0, le=10_000)
    # Start + Stream re-sent after each second without a valid sensor frame, then the run ends.
    restart_attempts: int = Field(5, ge=0, le=10_000)


class GyroSpec(BaseModel):
    model_config = _STRICT
    enabled: bool = True
    port: str = Field("", description="empty: no gyro (the Create's angle only)")
    baud: int = Field(115200, gt=0)
    calibration_s: float = Field(2.0, gt=0.0, le=60.0)
    reconnect_attempts: int = Field(20, ge=0, le=10_000)


class Intrinsics(BaseModel):
    """Calibrated pinhole intrinsics (pixels) and OpenCV's k1 k2 p1 p2 k3 distortion."""

    model_config = _STRICT
    fx: float
    fy: float
    cx: float
    cy: float
    dist: tuple[float, float, float, float, float] = (0.0, 0.0, 0.0, 0.0, 0.0)


class CameraSpec(BaseModel):
    model_config = _STRICT
    device: str | int = Field(description="/dev/v4l/by-path/... or a V4L2 index")
    driver: str = Field("v4l2", description="camera driver that opens `device` (plug-ins too)")
    model: str
    mount_yaw_deg: float = Field(ge=-360.0, le=360.0)
    offset_m: float = Field(0.12, ge=0.0, le=1.0)
    width: int = Field(640, gt=0, le=4096)
    height: int = Field(480, gt=0, le=4096)
    fps: float = Field(30.0, gt=0.0, le=240.0)
    calibration: str | None = Field(
        None, min_length=1, max_length=4096, description="rctag calibrate-camera output"
    )
    intrinsics: Intrinsics | None = Field(
        None, description="filled from `calibration` when the file is loaded; or typed in"
    )

    @field_validator("calibration")
    @classmethod
    def _calibration_path(cls, v: str | None) -> str | None:
        if v is not None and (not v.strip() or "\0" in v):
            raise ValueError("must be a file name (relative to the robot file's folder)")
        return v

    @model_validator(mode="after")
    def _plausible_intrinsics(self):
        k = self.intrinsics
        if k is not None:
            bad = intrinsics_problem(self.width, self.height, k.fx, k.fy, k.cx, k.cy, k.dist)
            if bad is not None:
                field = bad[0].replace("camera_matrix.", "").replace("distortion.", "dist.")
                raise ValueError(f"intrinsics.{field}: {bad[1]}")
        return self

    def camera_model(self) -> CameraModel:
        """This camera's model: the named one at this frame size, with the calibrated
        intrinsics when there are any (else the nominal pinhole of the model's hfov_deg)."""
        base = MODELS[self.model]
        if (base.width, base.height) != (self.width, self.height):
            base = replace(base, width=self.width, height=self.height)
        k = self.intrinsics
        if k is None:
            return base
        return with_intrinsics(base, self.width, self.height, k.fx, k.fy, k.cx, k.cy, k.dist)

    @field_validator("device")
    @classmethod
    def _device(cls, v: str | int) -> str | int:
        if isinstance(v, int) and not 0 <= v < 1024:
            raise ValueError(f"a V4L2 index must be 0..1023, got {v}")
        if isinstance(v, str) and (not v.strip() or "\0" in v):
            raise ValueError("must be a device path or a V4L2 index")
        return v

    @field_validator("driver")
    @classmethod
    def _known_driver(cls, v: str) -> str:
        from runtime.drivers.camera import CAMERA_DRIVERS

        problem = CAMERA_DRIVERS.problem(v)
        if problem is not None:
            raise ValueError(problem)
        return v

    @field_validator("model")
    @classmethod
    def _known_model(cls, v: str) -> str:
        if v not in MODELS:
            raise ValueError(f"unknown camera model {v!r} (known: {', '.join(MODELS)})")
        return v


class DetectorSpec(BaseModel):
    model_config = _STRICT
    family: str = "rctag"
    profile: str = Field("camera", description="'camera': each camera's model profile")
    strict: bool = False
    params: dict = Field(default_factory=dict)
    workers: int = Field(2, ge=1, le=64)
    jpeg_quality: int = Field(80, ge=10, le=100)


class MotionSpec(BaseModel):
    model_config = _STRICT
    drive_mm_s: int = Field(300, gt=0, le=500)
    creep_mm_s: int = Field(80, gt=0, le=500)
    slow_zone_m: float = Field(0.10, ge=0.0, le=2.0)
    turn_wheel_mm_s: int = Field(120, gt=0, le=500)
    turn_creep_mm_s: int = Field(40, gt=0, le=500)
    turn_slow_zone_deg: float = Field(10.0, ge=0.0, le=180.0)
    control_period_s: float = Field(0.03, gt=0.0, le=1.0)
    settle_s: float = Field(0.15, ge=0.0, le=10.0)
    camera_settle_s: float = Field(0.1, ge=0.0, le=10.0)
    max_cruise_sleep_s: float = Field(0.5, gt=0.0, le=10.0)

    def params(self) -> MotionParams:
        return MotionParams(**self.model_dump())


class NavigationSpec(BaseModel):
    model_config = _STRICT
    observe_every_m: float = Field(1.0, gt=0.0, le=100.0)
    observe_turn_deg: float = Field(36.0, ge=0.0, le=180.0)
    max_bumps: int = Field(10, ge=1, le=10_000)
    max_distance_m: float = Field(4.0, gt=0.0, le=1000.0)
    reach_tolerance_m: float = Field(0.20, gt=0.0, le=10.0)
    fine_tolerance_m: float = Field(0.02, gt=0.0, le=10.0)
    max_corrections: int = Field(2, ge=0, le=100)
    reverse_within_m: float = Field(0.10, ge=0.0, le=2.0)
    backoff_m: float = Field(0.10, ge=0.0, le=2.0)
    max_legs: int = Field(12, ge=1, le=1000)
    min_turn_deg: float = Field(1.0, ge=0.0, le=90.0)
    observe_at_start: bool = False
    observe_at_leg_end: bool = True

    def params(self) -> NavParams:
        return NavParams(**self.model_dump())


class RobotConfig(BaseModel):
    model_config = _STRICT
    name: str = "robot"
    create: CreateSpec
    gyro: GyroSpec = GyroSpec(enabled=False)
    cameras: list[CameraSpec] = Field(min_length=1, max_length=16)
    detector: DetectorSpec = DetectorSpec()
    motion: MotionSpec = MotionSpec()
    navigation: NavigationSpec = NavigationSpec()
    watchdog_s: float = Field(0.5, gt=0.0, le=60.0)

    @model_validator(mode="after")
    def _gyro_port(self):
        if self.gyro.enabled and not self.gyro.port:
            raise ValueError("gyro.port is required when the gyro is enabled")
        # Two readers on one device would fight over its frames (the second open fails).
        seen: dict[str, int] = {}
        for i, c in enumerate(self.cameras):
            key = str(c.device)
            if key in seen:
                raise ValueError(
                    f"duplicate camera: cameras.{i}.device {c.device!r} is also "
                    f"cameras.{seen[key]}.device"
                )
            seen[key] = i
        if self.gyro.enabled and self.gyro.port == self.create.port and self.create.port != "sim":
            raise ValueError("gyro.port and create.port name the same serial port")
        return self

    def rig(self) -> CameraRig:
        return CameraRig(
            tuple(
                CameraMount(i, c.camera_model(), math.radians(c.mount_yaw_deg), c.offset_m)
                for i, c in enumerate(self.cameras)
            )
        )

    def detector_profile(self, i: int) -> str | None:
        p = self.detector.profile
        if p == "camera":
            return MODELS[self.cameras[i].model].profile
        return p or None


def default_robot_config() -> RobotConfig:
    """The thesis robot (§5.2): Create 1, ITG-3200 gyro, five webcams at 72°."""
    cams = [
        CameraSpec(device=i, model=m, mount_yaw_deg=72.0 * i) for i, m in enumerate(RIG_MODEL_ORDER)
    ]
    return RobotConfig(
        name="thesis-create-sim",
        create=CreateSpec(port="sim"),
        gyro=GyroSpec(enabled=True, port="sim"),
        cameras=cams,
    )


def load_robot_config(path: str | Path) -> RobotConfig:
    """The robot file at ``path``; any problem is one InputError naming file and field."""
    path = Path(path)
    # Bounded size, depth and alias expansion: plain safe_load raises RecursionError on deep
    # nesting and ValueError on a 5000-digit integer (tracebacks, not one-line errors).
    data = read_yaml(path, "robot")
    cfg = validate(RobotConfig, data, path)
    _load_calibrations(cfg, path)
    _check_detector(cfg, path)
    return cfg


def _load_calibrations(cfg: RobotConfig, source: Path) -> None:
    """Read each camera's calibration file into its ``intrinsics`` (the file wins over any
    typed-in intrinsics).  A missing file is one line naming ``cameras.N.calibration``; a bad
    one is the calibration loader's line (its file and field) saying which camera named it."""
    for i, cam in enumerate(cfg.cameras):
        if cam.calibration is None:
            continue
        where = f"cameras.{i}.calibration"
        cal_path = source.parent / cam.calibration
        try:
            missing = not cal_path.exists()
        except (OSError, ValueError):  # a name too long: the loader says what is wrong
            missing = False
        if missing:
            raise InputError(source, f"{cal_path}: calibration file not found", where)
        try:
            cal = load_camera_calibration(cal_path, cam.width, cam.height)
        except InputError as err:
            raise InputError(
                err.source, f"{err.problem} (named by {source} {where})", err.field
            ) from None
        k = cal.camera_matrix
        cfg.cameras[i] = cam.model_copy(
            update={
                "intrinsics": Intrinsics(
                    fx=k.fx, fy=k.fy, cx=k.cx, cy=k.cy, dist=cal.distortion.as_tuple()
                )
            }
        )


def check_hardware_ports(cfg: RobotConfig, source) -> None:
    """Hardware runs: the serial ports the file names exist and are character devices.

    Checked before anything is recorded or moved, so a typo or an unplugged cable is one
    line naming the field (exit 2), not a recording with a SerialException.  Cameras are not
    checked: a missing camera is a fault the run survives (logged and retried by
    runtime/drivers/camera.py).
    """
    import stat

    ports = [("create.port", cfg.create.port)]
    if cfg.gyro.enabled:
        ports.append(("gyro.port", cfg.gyro.port))
    for field, port in ports:
        try:
            st = Path(port).stat()
        except FileNotFoundError:
            raise InputError(
                source, f"{port}: no such serial device (plugged in?)", field
            ) from None
        except (OSError, ValueError) as err:
            raise InputError(source, f"{port}: cannot be opened ({err})", field) from None
        if not stat.S_ISCHR(st.st_mode):
            raise InputError(source, f"{port}: not a serial (character) device", field)


def _check_detector(cfg: RobotConfig, source) -> None:
    """Build the detectors once so a bad family/profile/param is reported before any motion."""
    from codec import Detector

    for i in range(len(cfg.cameras)):
        try:
            Detector(
                cfg.detector.family,
                cfg.detector_profile(i),
                cfg.detector.strict,
                **cfg.detector.params,
            )
        except InputError as err:
            raise InputError(source, err.problem, f"detector.{err.field or 'params'}") from None
