"""AprilTag 36h11 through OpenCV's ``cv2.aruco.ArucoDetector`` (the comparison family)."""

from __future__ import annotations

import cv2
import numpy as np

from plumbing.errors import InputError


class ArucoAprilTagDetector:
    def __init__(self, strict: bool = False, **params: object) -> None:
        self.dictionary = cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_APRILTAG_36h11)
        dp = cv2.aruco.DetectorParameters()
        for name, value in params.items():
            if not hasattr(dp, name):
                raise InputError(
                    "<arg>", f"unknown aruco DetectorParameters field {name!r}", "params"
                )
            setattr(dp, name, value)
        self.params = dict(params)
        if strict:
            dp.errorCorrectionRate = 0.0
        self.detector = cv2.aruco.ArucoDetector(self.dictionary, dp)

    def detect(self, gray: np.ndarray) -> list:
        from codec.detection_record import Detection

        corners, ids, _rej = self.detector.detectMarkers(gray)
        out = []
        if ids is None:
            return out
        for c, i in zip(corners, ids.reshape(-1)):
            quad = c.reshape(4, 2).astype(np.float32)
            out.append(
                Detection(
                    tag_id=int(i),
                    family="apriltag36h11",
                    corners=quad,
                    corrected_bytes=0,
                    quality=_quad_contrast(gray, quad),
                )
            )
        return out


def _quad_contrast(gray: np.ndarray, quad: np.ndarray) -> float:
    """90th minus 10th percentile of the gray levels inside the quad (a contrast figure)."""
    x0, y0 = np.floor(quad.min(axis=0)).astype(int)
    x1, y1 = np.ceil(quad.max(axis=0)).astype(int)
    h, w = gray.shape
    x0, y0, x1, y1 = max(x0, 0), max(y0, 0), min(x1, w), min(y1, h)
    if x1 <= x0 or y1 <= y0:
        return 0.0
    patch = gray[y0:y1, x0:x1]
    mask = np.zeros(patch.shape, np.uint8)
    cv2.fillConvexPoly(mask, np.round(quad - [x0, y0]).astype(np.int32), 1)
    vals = patch[mask > 0]
    if vals.size == 0:
        return 0.0
    lo, hi = np.percentile(vals, [10, 90])
    return float(hi - lo)


def family(
    profile: str | None = None, strict: bool = False, **params: object
) -> ArucoAprilTagDetector:
    """The ``apriltag36h11`` detector family (:data:`codec.detection.DETECTOR_FAMILIES`);
    ``profile`` names an RCTag profile and does not apply."""
    return ArucoAprilTagDetector(strict=strict, **params)
