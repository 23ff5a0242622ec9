"""Camera calibration from photos of a board: OpenCV's ``calibrateCamera`` (Zhang's method).

:func:`calibrate_photos` reads each photo (the codec's guarded image loader), finds the board
(:class:`codec.calibration_board.BoardDetector`), and fits the pinhole matrix and the
k1 k2 p1 p2 k3 distortion to every view at once with ``cv2.calibrateCameraExtended``, which
also returns the standard deviations of the intrinsics.  The result is a
:class:`codec.calibration_file.CameraCalibration`, the content of ``cam.yaml``.

Refused, each with one :class:`~plumbing.errors.InputError` line:

* photos of different sizes (the intrinsics belong to one frame size);
* fewer than :data:`MIN_VIEWS` photos with the board found (a photo that cannot be read, that
  shows no board, or that shows it where another photo did, is reported and skipped);
* a degenerate fit: the board at one orientation in every view (normals within
  :data:`MIN_NORMAL_SPREAD_DEG`, e.g. all square-on, where focal length and distance cannot be
  told apart), non-finite numbers, intrinsics no real camera has
  (:func:`codec.calibration_file.intrinsics_problem`), or an fx so poorly determined
  (its standard deviation above :data:`MAX_REL_STD_F` of it) that the views were too alike.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from pathlib import Path

import cv2
import numpy as np

from codec.calibration_board import BoardDetector, BoardSpec
from codec.calibration_file import (
    BoardInfo,
    CameraCalibration,
    CameraMatrix,
    Distortion,
    SkippedPhoto,
    StdDev,
    ViewInfo,
    intrinsics_problem,
)
from plumbing.errors import InputError, one_line

MIN_VIEWS = 3
MAX_PHOTOS = 2000
_DIST_NAMES = ("k1", "k2", "p1", "p2", "k3")
MAX_REL_STD_F = 0.05  # fx known to worse than 5 %: the views do not determine it
MIN_NORMAL_SPREAD_DEG = 10.0  # views whose board normals all lie closer: a degenerate set
SAME_POSE_PX = 2.0  # a view whose corners all lie this close to another view's: the same pose


def calibrate_views(
    objects: Sequence[np.ndarray],
    images: Sequence[np.ndarray],
    size: tuple[int, int],
    sources: Sequence[str],
    board: BoardSpec,
    skipped: Sequence[tuple[str, str]] = (),
) -> CameraCalibration:
    """Fit intrinsics to per-view (object points (N,3), image points (N,2)); ``size`` = (w, h)."""
    w, h = size
    if len(objects) < MIN_VIEWS:
        raise InputError(
            "<photos>",
            f"{len(objects)} usable view(s) of the board ({len(skipped)} photo(s) skipped); "
            f"calibration needs at least {MIN_VIEWS} (more, at varied tilts, is better)",
            "views",
        )
    obj = [np.asarray(o, dtype=np.float32).reshape(-1, 1, 3) for o in objects]
    img = [np.asarray(i, dtype=np.float32).reshape(-1, 1, 2) for i in images]
    crit = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 100, 1e-9)
    try:
        rms, K, dist, rvecs, tvecs, std_in, _std_ex, per_view = cv2.calibrateCameraExtended(
            obj, img, (w, h), None, None, criteria=crit
        )
    except cv2.error as exc:
        raise InputError(
            "<photos>", f"OpenCV could not calibrate: {_cv_message(exc)}", "views"
        ) from None
    spread = _normal_spread_deg(rvecs)
    if not spread >= MIN_NORMAL_SPREAD_DEG:  # NaN included
        raise InputError(
            "<photos>",
            f"degenerate calibration: the board faces the camera at the same angle in every "
            f"view (normals within {spread:.1f} deg), so focal length and distance cannot be "
            "told apart; tilt it 20-45 deg in different directions",
            "views",
        )
    K = np.asarray(K, dtype=float)
    dist = np.asarray(dist, dtype=float).reshape(-1)[:5]
    fx, fy, cx, cy = K[0, 0], K[1, 1], K[0, 2], K[1, 2]
    bad = intrinsics_problem(w, h, fx, fy, cx, cy, tuple(dist))
    if bad is not None or not math.isfinite(rms):
        field, problem = bad or ("rms_reprojection_px", f"non-finite RMS error {rms}")
        raise InputError(
            "<photos>", f"degenerate calibration ({problem}); use more views at varied tilts", field
        )
    std = np.asarray(std_in, dtype=float).reshape(-1)[:4]
    if not (np.all(np.isfinite(std)) and std[0] <= MAX_REL_STD_F * fx):
        raise InputError(
            "<photos>",
            f"degenerate calibration: fx = {fx:.1f} px is uncertain by ±{std[0]:.3g} px; the "
            "views are too alike (tilt the board up to 30-45° in different directions)",
            "camera_matrix.fx",
        )
    per = np.asarray(per_view, dtype=float).reshape(-1)
    views = [
        ViewInfo(image=_shown(s), points=int(len(o)), rms_px=_r(e, 4))
        for s, o, e in zip(sources, obj, per)
    ]
    return CameraCalibration(
        image_width=int(w),
        image_height=int(h),
        camera_matrix=CameraMatrix(fx=_r(fx, 4), fy=_r(fy, 4), cx=_r(cx, 4), cy=_r(cy, 4)),
        distortion=Distortion(**{k: _r(v, 8) for k, v in zip(_DIST_NAMES, dist)}),
        rms_reprojection_px=_r(rms, 4),
        views_used=len(obj),
        board=BoardInfo(**board.to_dict()),
        std_dev=StdDev(**{k: _r(v, 4) for k, v in zip(("fx", "fy", "cx", "cy"), std)}),
        per_view=views,
        skipped=[SkippedPhoto(image=_shown(s), reason=r[:500]) for s, r in skipped],
    )


def calibrate_photos(
    paths: Sequence[str | Path],
    board: BoardSpec,
    progress: Callable[[str], None] | None = None,
) -> CameraCalibration:
    """Calibrate from photo files; ``progress`` gets one line per photo (found / skipped)."""
    from codec.image_input import load_image

    if not paths:
        raise InputError("<arg>", "no photos given", "photos")
    if len(paths) > MAX_PHOTOS:
        raise InputError("<arg>", f"{len(paths)} photos (at most {MAX_PHOTOS})", "photos")
    say = progress or (lambda _line: None)
    detector = BoardDetector(board)
    objects, images, sources, skipped = [], [], [], []
    size: tuple[int, int] | None = None
    first = ""
    n = len(paths)
    for i, path in enumerate(paths, 1):
        tag = f"[{i}/{n}] {one_line(str(path))}"
        try:
            gray = load_image(path)
        except InputError as err:
            say(f"{tag}: skipped: {err.problem}")
            skipped.append((str(path), err.problem))
            continue
        h, w = gray.shape[:2]
        if size is None:
            size, first = (w, h), str(path)
        elif (w, h) != size:
            raise InputError(
                path,
                f"photo is {w}x{h} but {one_line(first)} is {size[0]}x{size[1]}; calibrate "
                "one camera resolution at a time",
                "image size",
            )
        found = detector.detect(gray)
        if found is None:
            say(f"{tag}: board not found")
            skipped.append((str(path), "board not found"))
            continue
        twin = _same_pose(found, objects, images)
        if twin is not None:
            reason = f"same board pose as {one_line(sources[twin])} (adds nothing)"
            say(f"{tag}: skipped: {reason}")
            skipped.append((str(path), reason))
            continue
        say(f"{tag}: {len(found[0])} corners")
        objects.append(found[0])
        images.append(found[1])
        sources.append(str(path))
    if size is None:
        raise InputError("<photos>", f"none of the {n} photo(s) could be read", "photos")
    return calibrate_views(objects, images, size, sources, board, skipped)


def _normal_spread_deg(rvecs) -> float:
    """The largest angle between the board's normals in two views (Zhang's method needs the
    board at different orientations: parallel boards add no constraint on the intrinsics)."""
    normals = np.array([cv2.Rodrigues(np.asarray(r, dtype=float))[0][:, 2] for r in rvecs])
    if not np.all(np.isfinite(normals)):
        return float("nan")
    cos = np.clip(normals @ normals.T, -1.0, 1.0)
    return float(np.degrees(np.arccos(cos.min())))


def _same_pose(found, objects, images) -> int | None:
    """Index of an accepted view showing the board where this one does (every corner within
    :data:`SAME_POSE_PX`), else None.  Copies of one photo would pass as independent views and
    make a single pose, which cannot determine the intrinsics, look well measured."""
    obj, img = found
    for j, (o, i) in enumerate(zip(objects, images)):
        same_grid = o.shape == obj.shape and np.array_equal(o, obj)
        if same_grid and float(np.max(np.abs(i - img))) < SAME_POSE_PX:
            return j
    return None


def format_calibration(cal: CameraCalibration) -> str:
    """A few human lines: the matrix, the distortion, the error, the views."""
    k, d = cal.camera_matrix, cal.distortion
    lines = [
        f"camera {cal.image_width}x{cal.image_height}: fx {k.fx:.2f} fy {k.fy:.2f} "
        f"cx {k.cx:.2f} cy {k.cy:.2f} px (hfov {cal.hfov_deg:.2f} deg)",
        f"distortion k1 {d.k1:.5f} k2 {d.k2:.5f} p1 {d.p1:.5f} p2 {d.p2:.5f} k3 {d.k3:.5f}",
        f"RMS reprojection error {cal.rms_reprojection_px:.3f} px over {cal.views_used} views"
        + (f" ({len(cal.skipped)} photo(s) skipped)" if cal.skipped else ""),
    ]
    if cal.std_dev is not None:
        s = cal.std_dev
        lines.append(f"std dev fx {s.fx:.2f} fy {s.fy:.2f} cx {s.cx:.2f} cy {s.cy:.2f} px")
    if cal.per_view:
        worst = max(cal.per_view, key=lambda v: v.rms_px)
        lines.append(f"worst view {one_line(worst.image)}: {worst.rms_px:.3f} px")
    return "\n".join(lines)


def _r(v: float, digits: int) -> float:
    return round(float(v), digits)


def _shown(path: str) -> str:
    return path[:4096]


def _cv_message(exc: cv2.error) -> str:
    lines = str(exc).strip().splitlines()
    return (lines[-1] if lines else "cv2.error")[:200]


__all__ = ["MIN_VIEWS", "calibrate_photos", "calibrate_views", "format_calibration"]
