"""Synthetic photos of a calibration board seen by a camera with known intrinsics.

Used to check ``rctag calibrate-camera`` against the truth: the board image (a drawn
chessboard, or ``cv2.aruco.CharucoBoard.generateImage``) is a flat texture of known metric size;
each output pixel is traced back through OpenCV's distortion model (``cv2.undistortPointsIter``
gives the ideal pinhole pixel of a distorted one), then through the plane homography
``K [r1 r2 t]`` onto the texture, and sampled with ``cv2.remap``.  Rendering at ``supersample``
times the resolution and area-averaging down keeps the edges anti-aliased, as a real sensor's
pixels integrate light; optional Gaussian blur and noise make the photo less ideal.
"""

from __future__ import annotations

import cv2
import numpy as np

from codec.calibration_board import BoardSpec, charuco_board

TEXTURE_PX_PER_SQUARE = 64


def board_texture(spec: BoardSpec, px_per_square: int = TEXTURE_PX_PER_SQUARE):
    """``(image uint8, origin_px)``: the printed board with a one-square white margin, and the
    texture position (continuous pixel coordinates) of the board frame's origin."""
    margin = px_per_square
    if spec.type == "charuco":
        cols, rows = spec.cols, spec.rows
        size = (cols * px_per_square + 2 * margin, rows * px_per_square + 2 * margin)
        img = charuco_board(spec).generateImage(size, marginSize=margin, borderBits=1)
        origin = margin - 0.5  # charuco object points start at the board's outer corner
        return img, origin
    squares_x, squares_y = spec.cols + 1, spec.rows + 1
    h = squares_y * px_per_square + 2 * margin
    w = squares_x * px_per_square + 2 * margin
    img = np.full((h, w), 255, np.uint8)
    for j in range(squares_y):
        for i in range(squares_x):
            if (i + j) % 2 == 0:
                y0, x0 = margin + j * px_per_square, margin + i * px_per_square
                img[y0 : y0 + px_per_square, x0 : x0 + px_per_square] = 0
    # chessboard object points start at the first inner corner
    return img, margin + px_per_square - 0.5


class ViewRenderer:
    """Renders board photos for one camera: ``K``, ``dist`` (k1 k2 p1 p2 k3), ``size`` =
    (width, height).  The distortion part of the pixel map is the same for every view, so it is
    computed once here (the iterative undistortion of every fine pixel is the slow step)."""

    def __init__(
        self, K: np.ndarray, dist: np.ndarray, size: tuple[int, int], supersample: int = 2
    ) -> None:
        self.K = np.asarray(K, dtype=np.float64)
        self.dist = np.asarray(dist, dtype=np.float64).reshape(-1)
        self.size = (int(size[0]), int(size[1]))
        self.f = int(supersample)
        w, h = self.size
        f = self.f
        uu, vv = np.meshgrid(np.arange(w * f, dtype=np.float64), np.arange(h * f, dtype=np.float64))
        # centre of each fine pixel in output-pixel coordinates (pixel centres at integers)
        pts = np.stack([(uu + 0.5) / f - 0.5, (vv + 0.5) / f - 0.5], axis=-1).reshape(-1, 1, 2)
        crit = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 40, 1e-10)
        ideal = cv2.undistortPoints(pts, self.K, self.dist, None, None, self.K, crit)
        self._ideal_h = np.column_stack([ideal.reshape(-1, 2), np.ones(w * h * f * f)])

    def render(
        self,
        spec: BoardSpec,
        rvec: np.ndarray,
        tvec: np.ndarray,
        *,
        blur_sigma: float = 0.0,
        noise_sigma: float = 0.0,
        background: int = 150,
        rng: np.random.Generator | None = None,
    ) -> np.ndarray:
        """A grey photo of the board at pose ``rvec, tvec`` (board frame to camera frame, m)."""
        w, h = self.size
        f = self.f
        texture, origin = board_texture(spec)
        s = spec.square_m / TEXTURE_PX_PER_SQUARE  # metres per texture pixel
        tex_to_board = np.array([[s, 0, -origin * s], [0, s, -origin * s], [0, 0, 1.0]])
        R, _ = cv2.Rodrigues(np.asarray(rvec, dtype=np.float64).reshape(3, 1))
        t = np.asarray(tvec, dtype=np.float64).reshape(3)
        board_to_ideal = self.K @ np.column_stack([R[:, 0], R[:, 1], t])
        ideal_to_tex = np.linalg.inv(board_to_ideal @ tex_to_board)
        hom = self._ideal_h @ ideal_to_tex.T
        zs = hom[:, 2]
        front = zs > 1e-12  # rays that meet the board's plane in front of the camera
        mx = np.full(len(hom), -1e6, np.float32)
        my = np.full(len(hom), -1e6, np.float32)
        mx[front] = hom[front, 0] / zs[front]
        my[front] = hom[front, 1] / zs[front]
        fine = cv2.remap(
            texture,
            mx.reshape(h * f, w * f),
            my.reshape(h * f, w * f),
            cv2.INTER_LINEAR,
            borderMode=cv2.BORDER_CONSTANT,
            borderValue=int(background),
        )
        img = cv2.resize(fine, (w, h), interpolation=cv2.INTER_AREA).astype(np.float64)
        if blur_sigma > 0:
            img = cv2.GaussianBlur(img, (0, 0), blur_sigma)
        if noise_sigma > 0:
            rng = rng if rng is not None else np.random.default_rng(0)
            img = img + rng.normal(0.0, noise_sigma, img.shape)
        return np.clip(np.rint(img), 0, 255).astype(np.uint8)


def varied_poses(
    n: int, spec: BoardSpec, distance_m: float, rng: np.random.Generator
) -> list[tuple[np.ndarray, np.ndarray]]:
    """``n`` board poses a person would hold for calibration: tilted up to ~35° about both
    axes, turned, shifted across the view, at ``distance_m`` ± 20 %, the board centred on the
    optical axis before the shift."""
    if spec.type == "chessboard":
        cx, cy = (spec.cols - 1) * spec.square_m / 2, (spec.rows - 1) * spec.square_m / 2
    else:
        cx, cy = spec.cols * spec.square_m / 2, spec.rows * spec.square_m / 2
    poses = []
    for _ in range(n):
        ax, ay = np.radians(rng.uniform(-35, 35, 2))
        az = np.radians(rng.uniform(-20, 20))
        R = (
            cv2.Rodrigues(np.array([ax, 0.0, 0.0]))[0]
            @ cv2.Rodrigues(np.array([0.0, ay, 0.0]))[0]
            @ cv2.Rodrigues(np.array([0.0, 0.0, az]))[0]
        )
        d = distance_m * rng.uniform(0.8, 1.2)
        shift = np.array([rng.uniform(-0.25, 0.25), rng.uniform(-0.18, 0.18), 0.0]) * d
        t = np.array([0.0, 0.0, d]) + shift - R @ np.array([cx, cy, 0.0])
        poses.append((cv2.Rodrigues(R)[0].reshape(3), t))
    return poses


__all__ = ["ViewRenderer", "board_texture", "varied_poses"]
