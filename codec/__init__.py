"""RCTag: the binary fiducial marker of the thesis (§3.3) — encode, render, detect.

Public API::

    codec.encode(tag_id) -> (6, 6) uint8 bits
    codec.render(tag_id, size_px=600, quiet_zone=2.0) -> uint8 grayscale image
    codec.is_valid_id(tag_id) -> bool ; codec.valid_ids() -> sorted int array
    codec.Detector(family="rctag", profile=None, strict=False, **params).detect(image)
        -> list[codec.Detection]
"""

from codec.code_table import bad_ids, distance_histogram, is_valid_id, min_distances, valid_ids
from codec.detection import FAMILIES, Detection, Detector
from codec.encoding import N_IDS, encode
from codec.profiles import DEFAULTS, PROFILES, RCTagParams
from codec.render import render, render_apriltag
from plumbing.errors import InputError

__all__ = [
    "DEFAULTS",
    "FAMILIES",
    "N_IDS",
    "PROFILES",
    "Detection",
    "Detector",
    "InputError",
    "RCTagParams",
    "bad_ids",
    "distance_histogram",
    "encode",
    "is_valid_id",
    "min_distances",
    "render",
    "render_apriltag",
    "valid_ids",
]
