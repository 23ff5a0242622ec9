"""One detected tag: :class:`Detection`, the record every detector family returns.

``corners`` are always 4x2 float32 in input-image pixels (x right, y down), in the tag's own
orientation: **top-left, top-right, bottom-right, bottom-left** of the tag as rendered (row 0
of the bit grid at the top).  This is also OpenCV ArUco's order, so both families agree.
Its own module so that the families build it without importing :mod:`codec.detection`, which
imports them (no import cycle).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass
class Detection:
    tag_id: int
    family: str
    corners: np.ndarray  # (4, 2) float32: TL, TR, BR, BL in the tag's own frame
    corrected_bytes: int  # Reed-Solomon corrected bytes (rctag); 0 for aruco (not reported)
    quality: float  # contrast: mean white-cell minus mean border gray level (0..255)
    scale: float = 1.0  # image scale where the quad was found
    rvec: np.ndarray | None = None  # pose of the tag in the camera frame (IPPE square)
    tvec: np.ndarray | None = None
    extra: dict = field(default_factory=dict)

    @property
    def center(self) -> np.ndarray:
        return self.corners.mean(axis=0)

    def to_json(self) -> dict:
        d = {
            "tag_id": int(self.tag_id),
            "family": self.family,
            "corners": [[round(float(x), 3), round(float(y), 3)] for x, y in self.corners],
            "corrected_bytes": int(self.corrected_bytes),
            "quality": round(float(self.quality), 2),
        }
        if self.rvec is not None and self.tvec is not None:
            d["rvec"] = [float(v) for v in np.ravel(self.rvec)]
            d["tvec"] = [float(v) for v in np.ravel(self.tvec)]
        return d
