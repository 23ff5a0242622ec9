"""Synthetic labelled images: rendered tags warped in perspective into real photos.

No photos of printed tags ship with this project, so tests, ``rctag tune``, ``rctag visibility``
and ``rctag bench`` make them: a tag (with its white paper margin) is placed in 3-D in front of
a pinhole camera, projected onto a real background photo from ``skimage.data`` (bundled, no
download), then degraded by lighting gradients, glare, defocus blur, sensor noise and JPEG.

Geometry: camera looks down +z, x right, y down; the tag (side ``tag_size_m``, the black square)
is turned by ``angle_deg`` about the vertical axis (the thesis's left/right rotation, fig. 3.15),
at depth ``distance_m`` in front of the camera; the angle is measured from the line of sight
(so a tag at the image edge labelled 0° faces the camera).  ``focal_px`` defaults to 470 px, a
640x480 webcam with a ~68° horizontal field of view like the MLC3000, so a 15.5 cm tag is
~104 px wide at 0.7 m and ~16 px at 4.5 m.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import cv2
import numpy as np

from codec.render import render, render_apriltag

FOCAL_PX = 470.0
TAG_SIZE_M = 0.155
FRAME = (640, 480)
BACKGROUNDS = (
    "astronaut",
    "coffee",
    "chelsea",
    "rocket",
    "immunohistochemistry",
    "camera",
    "brick",
    "grass",
    "gravel",
    "page",
    "text",
    "clock",
    "coins",
    "moon",
    "hubble_deep_field",
)


@cache
def background_photo(name: str) -> np.ndarray:
    """A bundled skimage.data photo as uint8 grayscale."""
    import skimage.data

    img = getattr(skimage.data, name)()
    if img.dtype == bool:
        img = img.astype(np.uint8) * 255
    if img.ndim == 3:
        img = cv2.cvtColor(img[:, :, :3], cv2.COLOR_RGB2GRAY)
    img = np.ascontiguousarray(img, dtype=np.uint8)
    img.setflags(write=False)
    return img


def background_frame(
    rng: np.random.Generator, size: tuple[int, int] = FRAME, name: str | None = None
) -> np.ndarray:
    """A random crop of a bundled photo, resized to ``size`` (w, h)."""
    name = name or BACKGROUNDS[rng.integers(len(BACKGROUNDS))]
    src = background_photo(name)
    h, w = src.shape
    aspect = size[0] / size[1]
    ch = int(rng.uniform(0.6, 1.0) * min(h, w / aspect))
    cw = int(ch * aspect)
    y0 = int(rng.integers(0, h - ch + 1))
    x0 = int(rng.integers(0, w - cw + 1))
    crop = src[y0 : y0 + ch, x0 : x0 + cw]
    return cv2.resize(crop, size, interpolation=cv2.INTER_AREA)


@dataclass
class Effects:
    blur_sigma: float = 0.0
    noise_std: float = 0.0
    gradient: float = 0.0  # lighting falls off by this fraction across the frame
    glare: float = 0.0  # peak brightness added by a soft highlight blob (gray levels)
    jpeg_quality: int | None = None
    exposure: float = 1.0  # overall brightness factor (dim rooms < 1)
    ink: float = 25.0  # gray level of printed black under full light
    paper: float = 225.0  # gray level of the paper under full light

    @staticmethod
    def random(rng: np.random.Generator, harsh: float = 1.0) -> Effects:
        return Effects(
            blur_sigma=float(rng.uniform(0.0, 1.0 * harsh)),
            noise_std=float(rng.uniform(1.0, 6.0 * harsh)),
            gradient=float(rng.uniform(0.0, 0.5 * harsh)),
            glare=float(rng.choice([0.0, rng.uniform(20, 80 * harsh)])),
            jpeg_quality=int(rng.integers(50, 95)),
            exposure=float(rng.uniform(1.0 - 0.6 * min(harsh, 1.0), 1.0)),
            ink=float(rng.uniform(10, 50)),
            paper=float(rng.uniform(170, 245)),
        )


def tag_pose_corners(
    distance_m: float,
    angle_deg: float,
    center_px: tuple[float, float],
    roll_deg: float = 0.0,
    pitch_deg: float = 0.0,
    extent: float = 1.0,
    tag_size_m: float = TAG_SIZE_M,
    focal_px: float = FOCAL_PX,
    frame: tuple[int, int] = FRAME,
) -> np.ndarray:
    """Image corners (TL, TR, BR, BL) of a square ``extent`` times the tag's black square."""
    s = tag_size_m * extent / 2
    obj = np.array([[-s, -s, 0], [s, -s, 0], [s, s, 0], [-s, s, 0]], dtype=np.float64)
    cx, cy = frame[0] / 2, frame[1] / 2
    tx = (center_px[0] - cx) * distance_m / focal_px
    ty = (center_px[1] - cy) * distance_m / focal_px
    t = np.array([tx, ty, distance_m])
    # Angles are relative to the line of sight (a tag at the image edge seen "face-on" faces the
    # camera, not the optical axis), so the bench's viewing angle is the real off-axis angle.
    az = np.arctan2(tx, distance_m)
    el = np.arctan2(ty, np.hypot(tx, distance_m))
    a, b, c = np.radians([angle_deg, pitch_deg, roll_deg]) + np.array([az, -el, 0.0])
    ry = np.array([[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]])
    rx = np.array([[1, 0, 0], [0, np.cos(b), -np.sin(b)], [0, np.sin(b), np.cos(b)]])
    rz = np.array([[np.cos(c), -np.sin(c), 0], [np.sin(c), np.cos(c), 0], [0, 0, 1]])
    pts = obj @ (ry @ rx @ rz).T + t
    return np.stack(
        [focal_px * pts[:, 0] / pts[:, 2] + cx, focal_px * pts[:, 1] / pts[:, 2] + cy], axis=1
    )


def width_to_distance(
    width_px: float, tag_size_m: float = TAG_SIZE_M, focal_px: float = FOCAL_PX
) -> float:
    """Distance at which a face-on tag's black square is ``width_px`` wide."""
    return focal_px * tag_size_m / width_px


def paste_tag(
    frame: np.ndarray,
    tag_img: np.ndarray,
    quiet_cells: float,
    corners: np.ndarray,
    effects: Effects,
) -> np.ndarray:
    """Warp ``tag_img`` (black square + quiet zone) so its black square lands on ``corners``."""
    th = tag_img.shape[0]
    q = th * quiet_cells / (10 + 2 * quiet_cells)  # quiet zone width in tag_img pixels
    src = np.array([[q, q], [th - q, q], [th - q, th - q], [q, th - q]], dtype=np.float32) - 0.5
    H = cv2.getPerspectiveTransform(src, corners.astype(np.float32))
    paper = effects.ink + (tag_img.astype(np.float32) / 255.0) * (effects.paper - effects.ink)
    size = (frame.shape[1], frame.shape[0])
    warped = cv2.warpPerspective(paper, H, size, flags=cv2.INTER_LINEAR)
    mask = cv2.warpPerspective(np.ones_like(paper), H, size, flags=cv2.INTER_LINEAR)
    out = frame.astype(np.float32) * (1 - mask) + warped * mask
    return out


def degrade(img: np.ndarray, effects: Effects, rng: np.random.Generator) -> np.ndarray:
    """Lighting gradient, glare, blur, noise, JPEG; returns uint8."""
    h, w = img.shape
    img = img.astype(np.float32) * effects.exposure
    if effects.gradient:
        ang = rng.uniform(0, 2 * np.pi)
        yy, xx = np.mgrid[0:h, 0:w].astype(np.float32)
        ramp = ((xx - w / 2) * np.cos(ang) + (yy - h / 2) * np.sin(ang)) / max(w, h) + 0.5
        img *= 1.0 - effects.gradient * np.clip(ramp, 0, 1)
    if effects.glare:
        gx, gy = rng.uniform(0, w), rng.uniform(0, h)
        r = rng.uniform(0.1, 0.3) * w
        yy, xx = np.mgrid[0:h, 0:w].astype(np.float32)
        img += effects.glare * np.exp(-((xx - gx) ** 2 + (yy - gy) ** 2) / (2 * r * r))
    if effects.blur_sigma > 0.05:
        img = cv2.GaussianBlur(img, (0, 0), effects.blur_sigma)
    if effects.noise_std > 0:
        img += rng.normal(0, effects.noise_std, img.shape).astype(np.float32)
    out = np.clip(img, 0, 255).astype(np.uint8)
    if effects.jpeg_quality:
        ok, buf = cv2.imencode(".jpg", out, [cv2.IMWRITE_JPEG_QUALITY, int(effects.jpeg_quality)])
        out = cv2.imdecode(buf, cv2.IMREAD_GRAYSCALE)
    return out


def tag_image_for(
    family: str, tag_id: int, width_px: float, quiet_cells: float = 2.0
) -> np.ndarray:
    """A rendering with ~4 source px per target px so warping down does not alias."""
    size = int(np.clip(round(width_px * 4 / 10) * 10, 40, 1200))
    if family == "rctag":
        return render(tag_id, size, quiet_zone=quiet_cells)
    return render_apriltag(tag_id, size, quiet_zone=quiet_cells)


def scene(
    rng: np.random.Generator,
    family: str | None,
    tag_id: int,
    distance_m: float,
    angle_deg: float,
    effects: Effects | None = None,
    background: np.ndarray | None = None,
    roll_deg: float | None = None,
    frame: tuple[int, int] = FRAME,
    focal_px: float = FOCAL_PX,
) -> tuple[np.ndarray, np.ndarray | None]:
    """One labelled frame: (uint8 gray image, tag corners TL,TR,BR,BL or None when no tag)."""
    effects = effects or Effects()
    bg = background if background is not None else background_frame(rng, frame)
    img = bg.astype(np.float32)
    corners = None
    if family is not None:
        quiet = 2.0
        width = focal_px * TAG_SIZE_M / distance_m
        ext = (10 + 2 * quiet) / 10
        margin = width * ext * 0.6 + 4
        w, h = frame
        cxy = (
            rng.uniform(margin, max(margin + 1, w - margin)),
            rng.uniform(margin, max(margin + 1, h - margin)),
        )
        roll = float(rng.uniform(-180, 180)) if roll_deg is None else roll_deg
        pitch = float(rng.uniform(-10, 10))
        corners = tag_pose_corners(
            distance_m, angle_deg, cxy, roll, pitch, focal_px=focal_px, frame=frame
        )
        tag = tag_image_for(family, tag_id, width, quiet)
        img = paste_tag(img, tag, quiet, corners, effects)
    return degrade(img, effects, rng), corners


def tiled_sheet(ids: list[int], tag_px: int = 60, cols: int = 10, quiet_cells: float = 2.0):
    """Many tags on one white sheet: (image, {id: corners TL,TR,BR,BL}) — for bulk round trips."""
    pitch = int(round(tag_px * (10 + 2 * quiet_cells) / 10))
    rows = (len(ids) + cols - 1) // cols
    sheet = np.full((rows * pitch, cols * pitch), 255, np.uint8)
    truth = {}
    q = (pitch - tag_px) // 2
    for n, tag_id in enumerate(ids):
        r, c = divmod(n, cols)
        y0, x0 = r * pitch, c * pitch
        sheet[y0 : y0 + pitch, x0 : x0 + pitch] = render(
            tag_id, tag_px, quiet_zone=q * 10 / tag_px
        )[:pitch, :pitch]
        x, y = x0 + q - 0.5, y0 + q - 0.5
        truth[tag_id] = np.array(
            [[x, y], [x + tag_px, y], [x + tag_px, y + tag_px], [x, y + tag_px]]
        )
    return sheet, truth


def warp_sheet(
    sheet: np.ndarray, truth: dict, H: np.ndarray, size: tuple[int, int], fill: int = 128
):
    """Warp a sheet by homography ``H`` into a ``size`` (w, h) frame; corners follow."""
    out = cv2.warpPerspective(sheet, H, size, flags=cv2.INTER_AREA, borderValue=fill)
    moved = {}
    for k, c in truth.items():
        p = cv2.perspectiveTransform(c.reshape(-1, 1, 2).astype(np.float64), H).reshape(4, 2)
        moved[k] = p
    return out, moved
