"""The compiled side fit (codec.detector_kernels.fit_quad) against the OpenCV fit it replaced."""

import cv2
import numpy as np
import pytest

from codec.rctag_detector import _fit_quad


def _reference(contour: np.ndarray, approx: np.ndarray, offset: float) -> np.ndarray | None:
    """The pre-compiled algorithm: each side's middle 70 % fitted with cv2.fitLine (DIST_L2),
    pushed ``offset`` px outward, neighbouring lines intersected."""
    n = len(contour)
    idx = sorted(int(np.flatnonzero((contour == v).all(axis=1))[0]) for v in approx)
    centre = approx.mean(axis=0)
    lines = []
    for k in range(4):
        a, m = idx[k], (idx[(k + 1) % 4] - idx[k]) % n
        t = int(m * 0.15) if m >= 10 else 0
        pts = contour[[(a + j) % n for j in range(t, m - t)]].astype(np.float32)
        vx, vy, x0, y0 = cv2.fitLine(pts, cv2.DIST_L2, 0, 0.01, 0.01).ravel()
        nx, ny = -vy, vx
        c = nx * x0 + ny * y0
        if nx * centre[0] + ny * centre[1] > c:
            nx, ny, c = -nx, -ny, -c
        lines.append((nx, ny, c + offset))
    quad = []
    for k in range(4):
        (a1, b1, c1), (a2, b2, c2) = lines[k - 1], lines[k]
        det = a1 * b2 - a2 * b1
        quad.append(((c1 * b2 - c2 * b1) / det, (a1 * c2 - a2 * c1) / det))
    return np.array(quad)


def _loop(corners: np.ndarray, start: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """The closed 8-connected contour of a filled polygon, as findContours traces it, rolled
    to start at ``start``, and the Douglas-Peucker vertices of it."""
    img = np.zeros((240, 320), np.uint8)
    cv2.fillPoly(img, [np.round(corners).astype(np.int32)], 255)
    cs, _ = cv2.findContours(img, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    c = np.roll(max(cs, key=len).reshape(-1, 2), -start, axis=0)
    approx = cv2.approxPolyDP(c, 0.03 * cv2.arcLength(c, True), True).reshape(-1, 2)
    return c, approx


@pytest.mark.parametrize("angle", [0.0, 17.0, 38.0])
@pytest.mark.parametrize("start", [0, 5, 40])
@pytest.mark.parametrize("offset", [0.0, 1.5])
def test_compiled_side_fit_matches_opencv_fit(angle, start, offset):
    a = np.radians(angle)
    rot = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    sq = np.array([[-30, -22], [34, -25], [31, 28], [-27, 24]], float) @ rot.T + [160, 120]
    contour, approx = _loop(sq, start)
    assert len(approx) == 4
    got = _fit_quad(contour, approx, offset)
    assert got is not None
    np.testing.assert_allclose(got, _reference(contour, approx, offset), atol=1e-3)
    # and the fitted corners are the polygon's (the contour runs through the edge pixels)
    order = [int(np.argmin(np.linalg.norm(sq - g, axis=1))) for g in got]
    assert sorted(order) == [0, 1, 2, 3]
    assert np.abs(got - sq[order]).max() < 1.0 + offset * 1.5


def test_a_vertex_off_the_contour_or_a_bent_side_is_no_quad():
    sq = np.array([[100, 80], [200, 80], [200, 160], [100, 160]], float)
    contour, approx = _loop(sq)
    assert _fit_quad(contour, approx, 0.0) is not None
    off = approx.copy()
    off[2] += 3  # not a point of the contour
    assert _fit_quad(contour, off, 0.0) is None
    # An L-shaped loop's Douglas-Peucker quad at a coarse tolerance: a side is not straight,
    # so a fitted corner lands far from every vertex.
    ell = np.array([[100, 80], [220, 80], [220, 110], [130, 110], [130, 200], [100, 200]], float)
    c, _ = _loop(ell)
    wanted = np.array([[100, 80], [220, 80], [130, 110], [100, 200]])
    quad_vertices = np.array([c[np.argmin(np.linalg.norm(c - v, axis=1))] for v in wanted])
    assert np.abs(quad_vertices - wanted).max() <= 1
    assert _fit_quad(c, quad_vertices.astype(np.int32), 0.0) is None
