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


def refine_corners(gray: np.ndarray, quads: np.ndarray, min_contrast: float = 10.0) -> np.ndarray:
    """Refined copies of clockwise ``quads`` (N, 4, 2); a quad that cannot be refined stays."""
    quads = np.asarray(quads, dtype=np.float64)
    if len(quads) == 0:
        return quads.copy()
    n = len(quads)
    a = quads
    b = np.roll(quads, -1, axis=1)  # side k runs from corner k to corner k+1
    d = b - a
    length = np.linalg.norm(d, axis=2)  # (N, 4)
    u = d / np.maximum(length, 1e-9)[..., None]
    normal = np.stack([u[..., 1], -u[..., 0]], axis=-1)  # outward for clockwise (y down) quads
    # Half-width of the profiles: 1.2 cells measured across the side (the border is 2 cells,
    # the quiet zone 2), at least 1.5 px so a blurred step still fits, at most 5 px.
    x, y = quads[..., 0], quads[..., 1]
    area = 0.5 * np.abs((x * np.roll(y, -1, 1) - np.roll(x, -1, 1) * y).sum(axis=1))  # (N,)
    cell_across = area[:, None] / np.maximum(length, 1e-9) / CELLS
    half = np.clip(1.2 * cell_across, 1.5, 5.0)  # (N, 4)
    base = a[:, :, None, :] + _T[None, None, :, None] * d[:, :, None, :]  # (N, 4, A, 2)
    offs = half[..., None] * _S  # (N, 4, P)
    pts = base[:, :, :, None, :] + offs[:, :, None, :, None] * normal[:, :, None, None, :]
    # One map row per side: cv2.remap needs both map dimensions below 32767.
    flat = pts.reshape(n * 4, -1, 2).astype(np.float32)
    prof = np.concatenate(
        [
            cv2.remap(gray, m[..., 0], m[..., 1], cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
            for m in np.array_split(flat, max(1, -(-len(flat) // 30000)))
        ]
    )
    prof = prof.reshape(n, 4, N_ALONG, N_ACROSS).astype(np.float64)
    black = prof[..., :4].mean(axis=-1)
    white = prof[..., -4:].mean(axis=-1)
    contrast = white - black
    step = 2.0 * half / (N_ACROSS - 1)  # (N, 4)
    dark = (white[..., None] - prof) / np.where(contrast > 0, contrast, 1.0)[..., None]
    # Trapezoid rule: the half-weight ends make the sum exact for a step between two samples.
    frac = dark.sum(axis=-1) - 0.5 * (dark[..., 0] + dark[..., -1])
    offset = -half[..., None] + step[..., None] * frac  # crossing, along the outward normal
    ok = (contrast >= min_contrast) & (np.abs(offset) < half[..., None])
    edge = base + offset[..., None] * normal[:, :, None, :]
    out = quads.copy()
    for i in range(n):
        lines = np.empty((4, 3))
        good = True
        for k in range(4):
            sel = ok[i, k]
            if sel.sum() < N_ALONG // 2:
                good = False
                break
            vx, vy, x0, y0 = cv2.fitLine(
                edge[i, k][sel].astype(np.float32), cv2.DIST_HUBER, 0, 0.01, 0.01
            ).reshape(4)
            lines[k] = -vy, vx, -vy * x0 + vx * y0
        if not good:
            continue
        q = np.empty((4, 2))
        for k in range(4):  # corner k is where side k-1 meets side k
            a1, b1, c1 = lines[k - 1]
            a2, b2, c2 = lines[k]
            det = a1 * b2 - a2 * b1
            if abs(det) < 1e-6:
                good = False
                break
            q[k] = (c1 * b2 - c2 * b1) / det, (a1 * c2 - a2 * c1) / det
        # A move of more than half a cell is not a refinement: keep the contour corners.
        if good and np.linalg.norm(q - quads[i], axis=1).max() < 0.5 * cell_across[i].min() + 0.5:
            out[i] = q
    return out
