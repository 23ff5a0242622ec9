"""Sub-pixel corners of accepted tags: edge lines fitted to 50 % crossings along side normals.

A tag's outer side is a straight black-to-white step in the image (projection keeps lines
straight), with two cells of black border inside it and the white quiet zone outside.  Along a
short profile across the side, the step's position is where the intensity is halfway between
the two levels; for an ideal step blurred by any symmetric PSF it is exactly

    start + step * sum_i (white - v_i) / (white - black),

the "area" of the normalised dark part of the profile.  That sum averages every sample of the
profile, so it is far less noisy than a gradient peak, and it has no bias from the blur.  One
line is fitted through the crossings of each side (Huber, away from the corners that blur
rounds) and neighbouring lines are intersected.

This runs only on decoded detections (a few per frame), on the unblurred image, so it costs
little; the Canny contour fit before it is quantised to whole edge pixels.
"""

from __future__ import annotations

import cv2
import numpy as np

from codec.encoding import CELLS

N_ALONG = 24  # profiles per side
N_ACROSS = 25  # samples per profile
_T = np.linspace(0.12, 0.88, N_ALONG)  # along the side, away from the rounded corners
_S = np.linspace(-1.0, 1.0, N_ACROSS)  # across, in units of the half-width
_N_EDGE = 4  # samples at each end of a profile that give its black and white levels


def refine_corners(gray: np.ndarray, quads: np.ndarray, min_contrast: float = 10.0) -> np.ndarray:
    """Refined copies of clockwise ``quads`` (N, 4, 2); a quad that cannot be refined stays."""
    quads = np.asarray(quads, dtype=np.float64)
    if len(quads) == 0:
        return quads.copy()
    from codec.detector_kernels import profile_points, refine_from_profiles

    n = len(quads)
    flat, base, normal, half, cell_across = profile_points(
        np.ascontiguousarray(quads), _T, _S, float(CELLS)
    )
    # One map row per side: cv2.remap needs both map dimensions below 32767.
    parts = [flat] if len(flat) < 30000 else np.array_split(flat, -(-len(flat) // 30000))
    prof = np.concatenate(
        [
            cv2.remap(gray, m[..., 0], m[..., 1], cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
            for m in parts
        ]
    )
    prof = prof.reshape(n, 4, N_ALONG, N_ACROSS)  # uint8: the kernel sums in float64
    # The rest is per-quad arithmetic on small arrays: compiled (codec.detector_kernels), as
    # numpy it was ~70 calls of mostly overhead.  For each profile, the crossing is
    # start + step * (trapezoid sum of the normalised dark part); a total-least-squares line
    # through each side's crossings (profiles with a contrast >= min_contrast whose crossing
    # lies inside them), fitted again without crossings more than 2.5 RMS (and 0.3 px) off the
    # first line (a data cell or glare spot in a profile); corner k where side k-1 meets side
    # k.  A quad keeps its corners when a side has fewer than half its crossings, two sides
    # are parallel, or a corner would move by more than half a cell.
    return refine_from_profiles(
        prof,
        quads,
        base,
        normal,
        half,
        cell_across,
        float(min_contrast),
        _N_EDGE,
    )
