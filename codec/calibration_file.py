"""The camera calibration file (``cam.yaml``) that ``rctag calibrate-camera`` writes.

It holds what a pinhole camera with OpenCV's five-coefficient distortion model needs (the
model of ``cv2.calibrateCamera`` / ``cv2.projectPoints``) and how it was measured::

    format: rctag-camera-calibration/1
    image_width: 640
    image_height: 480
    camera_matrix: {fx: 610.9, fy: 606.0, cx: 321.7, cy: 238.2}     # pixels
    distortion: {k1: -0.077, k2: 0.057, p1: 0.001, p2: -0.001, k3: -0.08}
    rms_reprojection_px: 0.06
    views_used: 12
    board: {type: chessboard, cols: 9, rows: 6, square_m: 0.025}
    std_dev: {fx: 0.4, fy: 0.4, cx: 0.3, cy: 0.3}                    # OpenCV's estimates
    per_view: [{image: a.png, points: 54, rms_px: 0.05}, ...]
    skipped: [{image: b.png, reason: board not found}, ...]

Only ``image_width``, ``image_height``, ``camera_matrix`` and ``distortion`` are required, so a
calibration made with another tool can be typed in.  The loader treats the file as untrusted:
the bounded YAML reader (size, depth, alias expansion), pydantic with no NaN/inf and no unknown
fields, then :func:`intrinsics_problem`, which also refuses what no real lens gives (a principal
point outside the image, an angle of view above ~170° or below ~1°, fy/fx far from 1, huge
distortion).  Every problem is one :class:`~plumbing.errors.InputError` naming the file and the
field.  ``runtime.robot_config`` loads these files for the cameras of ``robot.yaml``.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field

from plumbing.errors import InputError

FORMAT = "rctag-camera-calibration/1"
MAX_SIDE_PX = 16384
MAX_VIEWS = 2000
# fx between 0.05 and 50 image widths: a horizontal angle of view between ~169° and ~1.1°.
# Outside that a pinhole model is wrong (fisheye) or the numbers are not a webcam's.
MIN_F_PER_WIDTH, MAX_F_PER_WIDTH = 0.05, 50.0
MAX_ASPECT = 2.0  # fy/fx in [1/2, 2]: pixels are square to a few per cent on every webcam
MAX_RADIAL = 100.0  # |k1|, |k2|, |k3|: strong wide-angle lenses reach a few units
MAX_TANGENTIAL = 0.5  # |p1|, |p2|: decentering is ~1e-3 on real lenses

_STRICT = ConfigDict(extra="forbid", allow_inf_nan=False)


class CameraMatrix(BaseModel):
    model_config = _STRICT
    fx: float
    fy: float
    cx: float
    cy: float


class Distortion(BaseModel):
    """OpenCV's k1 k2 p1 p2 k3 (radial k, tangential p)."""

    model_config = _STRICT
    k1: float = 0.0
    k2: float = 0.0
    p1: float = 0.0
    p2: float = 0.0
    k3: float = 0.0

    def as_tuple(self) -> tuple[float, float, float, float, float]:
        return (self.k1, self.k2, self.p1, self.p2, self.k3)


class BoardInfo(BaseModel):
    model_config = _STRICT
    type: Literal["chessboard", "charuco"]
    cols: int = Field(ge=2, le=64)
    rows: int = Field(ge=2, le=64)
    square_m: float = Field(gt=0.0, le=10.0)
    marker_m: float | None = Field(None, gt=0.0, le=10.0)
    dictionary: str | None = Field(None, max_length=64)


class ViewInfo(BaseModel):
    model_config = _STRICT
    image: str = Field(max_length=4096)
    points: int = Field(ge=0, le=100_000)
    rms_px: float = Field(ge=0.0)


class SkippedPhoto(BaseModel):
    model_config = _STRICT
    image: str = Field(max_length=4096)
    reason: str = Field(max_length=500)


class StdDev(BaseModel):
    model_config = _STRICT
    fx: float = Field(ge=0.0)
    fy: float = Field(ge=0.0)
    cx: float = Field(ge=0.0)
    cy: float = Field(ge=0.0)


class CameraCalibration(BaseModel):
    """The calibration file's content (see the module doc)."""

    model_config = _STRICT
    format: Literal["rctag-camera-calibration/1"] = FORMAT
    image_width: int = Field(ge=8, le=MAX_SIDE_PX, strict=True)
    image_height: int = Field(ge=8, le=MAX_SIDE_PX, strict=True)
    camera_matrix: CameraMatrix
    distortion: Distortion
    rms_reprojection_px: float | None = Field(None, ge=0.0)
    views_used: int | None = Field(None, ge=0, le=MAX_VIEWS)
    board: BoardInfo | None = None
    std_dev: StdDev | None = None
    per_view: list[ViewInfo] = Field(default_factory=list, max_length=MAX_VIEWS)
    skipped: list[SkippedPhoto] = Field(default_factory=list, max_length=MAX_VIEWS)

    @property
    def hfov_deg(self) -> float:
        """Horizontal angle of view of the pinhole part: 2·atan(width / 2 / fx)."""
        return math.degrees(2.0 * math.atan(self.image_width / 2.0 / self.camera_matrix.fx))

    def to_yaml_dict(self) -> dict:
        return self.model_dump(mode="json", exclude_none=True)


def intrinsics_problem(
    width: int,
    height: int,
    fx: float,
    fy: float,
    cx: float,
    cy: float,
    dist: tuple[float, ...] | list[float],
) -> tuple[str, str] | None:
    """``(field, problem)`` for intrinsics no real camera of ``width``×``height`` has, else None.

    Fields are named as in the calibration file (``camera_matrix.fx``, ``distortion.k1``).
    """
    values = {"fx": fx, "fy": fy, "cx": cx, "cy": cy}
    for name, v in values.items():
        if not math.isfinite(v):
            return f"camera_matrix.{name}", f"must be a finite number, got {v}"
    lo, hi = MIN_F_PER_WIDTH * width, MAX_F_PER_WIDTH * width
    for name in ("fx", "fy"):
        v = values[name]
        if v <= 0:
            return f"camera_matrix.{name}", f"must be > 0 px, got {v:g}"
        if not lo <= v <= hi:
            return (
                f"camera_matrix.{name}",
                f"{v:g} px is not a pinhole webcam's focal length for a {width}-px-wide image "
                f"(allowed {lo:g}..{hi:g} px)",
            )
    if not 1.0 / MAX_ASPECT <= fy / fx <= MAX_ASPECT:
        return "camera_matrix.fy", f"fy/fx = {fy / fx:.3g} is far from square pixels"
    if not 0.0 <= cx <= width:
        return "camera_matrix.cx", f"{cx:g} px is outside the {width}-px-wide image"
    if not 0.0 <= cy <= height:
        return "camera_matrix.cy", f"{cy:g} px is outside the {height}-px-high image"
    dist = tuple(dist)
    if len(dist) != 5:
        return "distortion", f"expected 5 coefficients (k1 k2 p1 p2 k3), got {len(dist)}"
    for name, v in zip(("k1", "k2", "p1", "p2", "k3"), dist):
        bound = MAX_TANGENTIAL if name.startswith("p") else MAX_RADIAL
        if not math.isfinite(v):
            return f"distortion.{name}", f"must be a finite number, got {v}"
        if abs(v) > bound:
            return f"distortion.{name}", f"|{name}| = {abs(v):g} is absurd (allowed <= {bound:g})"
    return None


def check_calibration(cal: CameraCalibration, source: str | Path) -> CameraCalibration:
    """``cal`` when its intrinsics are plausible; one InputError naming the field otherwise."""
    k = cal.camera_matrix
    bad = intrinsics_problem(
        cal.image_width, cal.image_height, k.fx, k.fy, k.cx, k.cy, cal.distortion.as_tuple()
    )
    if bad is not None:
        raise InputError(source, bad[1], bad[0])
    return cal


def load_camera_calibration(
    path: str | Path, width: int | None = None, height: int | None = None
) -> CameraCalibration:
    """The calibration file at ``path``, checked; with ``width``/``height`` (the camera's
    configured frame size) a calibration made at another resolution is refused, since the
    intrinsics scale with it."""
    # placement's bounded reader and pydantic adapter, imported here so that importing codec
    # alone never pulls in placement (placement imports codec at its top).
    from placement.validation import validate
    from plumbing.yaml_input import read_yaml

    path = Path(path)
    data = read_yaml(path, "camera calibration")
    cal = check_calibration(validate(CameraCalibration, data, path), path)
    for field, want, got in (
        ("image_width", width, cal.image_width),
        ("image_height", height, cal.image_height),
    ):
        if want is not None and want != got:
            raise InputError(
                path,
                f"calibrated at {cal.image_width}x{cal.image_height}, but the camera is "
                f"configured for {width}x{height} (recalibrate at that resolution)",
                field,
            )
    return cal


def write_camera_calibration(path: str | Path, cal: CameraCalibration) -> Path:
    """Write ``cal`` as YAML atomically (no half file on any failure)."""
    import yaml

    from plumbing.atomic import write_atomic

    check_calibration(cal, path)
    text = "# written by rctag calibrate-camera: OpenCV pinhole model + k1 k2 p1 p2 k3\n"
    text += yaml.safe_dump(cal.to_yaml_dict(), sort_keys=False, allow_unicode=True)

    def _w(tmp: Path) -> None:
        tmp.write_text(text, encoding="utf-8")

    return write_atomic(path, _w)


__all__ = [
    "FORMAT",
    "BoardInfo",
    "CameraCalibration",
    "CameraMatrix",
    "Distortion",
    "SkippedPhoto",
    "StdDev",
    "ViewInfo",
    "check_calibration",
    "intrinsics_problem",
    "load_camera_calibration",
    "write_camera_calibration",
]
