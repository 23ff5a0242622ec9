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
_NEXT = np.array([1, 2, 3, 0])
_PREV = np.array([3, 0, 1, 2])
_ROT = np.array([[0.0, -1.0], [1.0, 0.0]])  # d @ _ROT = (d_y, -d_x): the outward normal


def refine_corners(gray: np.ndarray, quads: np.ndarray, min_contrast: float = 10.0) -> np.ndarray:
    """Refined copies of clockwise ``quads`` (N, 4, 2); a quad that cannot be refined stays."""
    quads = np.asarray(quads, dtype=np.float64)
    if len(quads) == 0:
        return quads.copy()
    n = len(quads)
    a = quads
    d = quads[:, _NEXT] - a  # side k runs from corner k to corner k+1
    length = np.sqrt((d * d).sum(axis=2))  # (N, 4)
    normal = (d @ _ROT) / np.maximum(length, 1e-9)[..., None]  # outward: clockwise, y down
    # Half-width of the profiles: 1.2 cells measured across the side (the border is 2 cells,
    # the quiet zone 2), at least 1.5 px so a blurred step still fits, at most 5 px.
    x, y = quads[..., 0], quads[..., 1]
    area = 0.5 * np.abs((x * y[:, _NEXT] - x[:, _NEXT] * y).sum(axis=1))  # (N,)
    cell_across = area[:, None] / np.maximum(length, 1e-9) / CELLS
    half = np.clip(1.2 * cell_across, 1.5, 5.0)  # (N, 4)
    base = a[:, :, None, :] + _T[None, None, :, None] * d[:, :, None, :]  # (N, 4, A, 2)
    offs = half[..., None] * _S  # (N, 4, P)
    pts = base[:, :, :, None, :] + offs[:, :, None, :, None] * normal[:, :, None, None, :]
    # One map row per side: cv2.remap needs both map dimensions below 32767.
    flat = pts.reshape(n * 4, -1, 2).astype(np.float32)
    parts = [flat] if len(flat) < 30000 else np.array_split(flat, -(-len(flat) // 30000))
    prof = np.concatenate(
        [
            cv2.remap(gray, m[..., 0], m[..., 1], cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
            for m in parts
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
    edge = base + offset[..., None] * normal[:, :, None, :]  # (N, 4, A, 2)
    # Total least squares line per side, vectorised; a second fit drops crossings more than
    # 2.5 RMS (and 0.3 px) off the first line (a data cell or glare spot in a profile).
    w = ok.astype(np.float64)
    nrm, c = _fit_lines(edge, w)
    res = np.abs((edge * nrm[:, :, None, :]).sum(axis=-1) - c[..., None])
    rms = np.sqrt((w * res**2).sum(axis=-1) / np.maximum(w.sum(axis=-1), 1.0))
    w = (ok & (res <= np.maximum(2.5 * rms, 0.3)[..., None])) * 1.0
    nrm, c = _fit_lines(edge, w)
    enough = (w.sum(axis=-1) >= N_ALONG // 2).all(axis=1)  # (N,)
    # Corner k is where side k-1 meets side k.
    n1, c1 = nrm[:, _PREV], c[:, _PREV]
    det = n1[..., 0] * nrm[..., 1] - nrm[..., 0] * n1[..., 1]
    safe = np.where(np.abs(det) < 1e-6, 1.0, det)
    q = np.empty_like(quads)
    q[..., 0] = (c1 * nrm[..., 1] - c * n1[..., 1]) / safe
    q[..., 1] = (n1[..., 0] * c - nrm[..., 0] * c1) / safe
    # A move of more than half a cell is not a refinement: keep the contour corners.
    moved = np.sqrt(((q - quads) ** 2).sum(axis=2)).max(axis=1)
    good = (
        enough & (np.abs(det) >= 1e-6).all(axis=1) & (moved < 0.5 * cell_across.min(axis=1) + 0.5)
    )
    out = quads.copy()
    out[good] = q[good]
    return out


def _fit_lines(pts: np.ndarray, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Weighted total-least-squares lines ``n . p = c`` through (N, 4, A, 2) points."""
    sw = np.maximum(w.sum(axis=-1), 1e-9)
    mean = (pts * w[..., None]).sum(axis=2) / sw[..., None]  # (N, 4, 2)
    d = pts - mean[:, :, None, :]
    sxx = (w * d[..., 0] ** 2).sum(axis=-1)
    syy = (w * d[..., 1] ** 2).sum(axis=-1)
    sxy = (w * d[..., 0] * d[..., 1]).sum(axis=-1)
    theta = 0.5 * np.arctan2(2 * sxy, sxx - syy)  # direction of largest spread
    nrm = np.empty_like(mean)
    nrm[..., 0] = -np.sin(theta)
    nrm[..., 1] = np.cos(theta)
    return nrm, (nrm * mean).sum(axis=-1)
