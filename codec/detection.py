"""The family-independent detector interface: :class:`Detector` and :class:`Detection`.

``corners`` are always 4x2 float32 in input-image pixels (x right, y down), in the tag's own
orientation: **top-left, top-right, bottom-right, bottom-left** of the tag as rendered (row 0
of the bit grid at the top).  This is also OpenCV ArUco's order, so both families agree.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import cv2
import numpy as np

from codec.detection_record import Detection
from codec.image_input import as_gray
from codec.rctag_detector import TooManyCandidates
from plumbing.errors import InputError
from plumbing.registry import Registry

FAMILY_GROUP = "rctag_robot.detector_families"
# A family is ``make(profile=None, strict=False, **params)`` returning an object with
# ``detect(gray) -> list[Detection]`` (and its resolved ``params``).  The two built-ins, then
# the plug-ins of the entry-point group (plumbing.registry).
DETECTOR_FAMILIES: Registry[Callable[..., Any]] = Registry(
    FAMILY_GROUP,
    "family",
    {"rctag": "codec.rctag_detector:family", "apriltag36h11": "codec.apriltag_detector:family"},
)
FAMILIES: tuple[str, ...] = DETECTOR_FAMILIES.builtins


def tag_object_points(tag_size: float) -> np.ndarray:
    """3-D corners of a tag of side ``tag_size`` in SOLVEPNP_IPPE_SQUARE's required order."""
    s = tag_size / 2.0
    return np.array([[-s, s, 0], [s, s, 0], [s, -s, 0], [-s, -s, 0]], dtype=np.float64)


class Detector:
    """Find tags of one family in images.

    ``Detector("rctag", profile="LC310", strict=True, t_c=5).detect(img)``.
    ``profile`` and ``**params`` apply to ``rctag`` (see :mod:`codec.profiles`); for
    ``apriltag36h11`` ``params`` set attributes of ``cv2.aruco.DetectorParameters``.
    ``strict`` accepts no corrected bytes (rctag) / bits (AprilTag).  ``family`` is a name of
    :data:`DETECTOR_FAMILIES` (the built-ins or a plug-in).
    """

    def __init__(
        self,
        family: str = "rctag",
        profile: str | None = None,
        strict: bool = False,
        **params: object,
    ) -> None:
        make = DETECTOR_FAMILIES.get(family, field="family")
        self.family = family
        self.strict = strict
        self._args = (family, profile, strict, dict(params))
        self._impl = make(profile, strict, **params)
        self.params = getattr(self._impl, "params", params)

    # Picklable (for process pools): rebuild the OpenCV objects on the other side.
    def __getstate__(self) -> dict:
        return {"args": self._args}

    def __setstate__(self, state: dict) -> None:
        family, profile, strict, params = state["args"]
        Detector.__init__(self, family, profile, strict, **params)

    def detect(
        self,
        image: np.ndarray,
        camera_matrix: np.ndarray | None = None,
        dist: np.ndarray | None = None,
        tag_size: float | None = None,
        source: str = "<image>",
    ) -> list[Detection]:
        """Detections in ``image`` (uint8 gray, BGR or BGRA).

        With ``camera_matrix`` and ``tag_size`` (side of the black square, in your length unit)
        each detection also gets ``rvec``/``tvec`` from ``cv2.solvePnP(SOLVEPNP_IPPE_SQUARE)``.
        """
        gray = as_gray(image, source)
        try:
            dets = self._impl.detect(gray)
        except TooManyCandidates as err:
            raise InputError(source, f"cannot be processed: {err}") from None
        except cv2.error as err:
            # OpenCV's own limits (remap samples every candidate's cells in one map of fewer
            # than 32767 points: an image tiled with thousands of tags exceeds it).  Refused
            # as this image's one-line error; the caller goes on with other images.
            why = str(err).strip().splitlines()[-1]
            if "SHRT_MAX" in why:
                why = "too many tag candidates in one image for OpenCV's remap (32767 samples)"
            raise InputError(source, f"cannot be processed: {why[:200]}") from None
        if camera_matrix is not None and tag_size is not None:
            obj = tag_object_points(float(tag_size))
            k = np.asarray(camera_matrix, dtype=np.float64)
            dc = np.zeros(5) if dist is None else np.asarray(dist, dtype=np.float64)
            for d in dets:
                ok, rvec, tvec = cv2.solvePnP(
                    obj, d.corners.astype(np.float64), k, dc, flags=cv2.SOLVEPNP_IPPE_SQUARE
                )
                if ok:
                    d.rvec, d.tvec = rvec.reshape(3), tvec.reshape(3)
        return dets
