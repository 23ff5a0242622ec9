"""Procedural textures for the camera renderer: wall paint, carpet, and the clutter atlas.

All textures are float32 *radiance* in 8-bit grey-level units at unit lighting (a white sheet of
paper is about 200).  The clutter atlas holds posters, notice boards and stacked boxes: the
"highly variable, rectangle cluttered areas" that give RCTag its false positives (thesis §3.3.5,
fig. 3.17c–d).  Some atlas entries carry dark-bordered squares with random inner bits, the worst
case for a square-fiducial detector; the codec's Reed–Solomon check should reject almost all.

Textures depend only on ``seed`` (the site's seed), so a site always looks the same.
"""

from __future__ import annotations

import cv2
import numpy as np

ATLAS_SIZE = 256
ATLAS_LEVELS = 4  # mip levels 256, 128, 64, 32
N_POSTERS = 6
N_BOARDS = 4
N_BOXES = 4
POSTER0, BOARD0, BOX0 = 0, N_POSTERS, N_POSTERS + N_BOARDS
N_ATLAS = N_POSTERS + N_BOARDS + N_BOXES


def _smooth_noise(rng: np.random.Generator, size: int, sigma: float) -> np.ndarray:
    n = rng.standard_normal((size, size)).astype(np.float32)
    # Wrap-around blur so the texture tiles without seams.
    pad = int(3 * sigma) + 1
    big = np.pad(n, pad, mode="wrap")
    big = cv2.GaussianBlur(big, (0, 0), sigma)
    out = big[pad:-pad, pad:-pad]
    return out / (out.std() + 1e-6)


def wall_texture(seed: int, size: int = 256) -> np.ndarray:
    """Painted plaster, 1 cm per texel, tiling."""
    rng = np.random.default_rng([seed, 1])
    t = 168.0 + 5.0 * _smooth_noise(rng, size, 12.0) + 2.0 * _smooth_noise(rng, size, 1.5)
    return t.astype(np.float32)


def floor_texture(seed: int, size: int = 256) -> np.ndarray:
    """Office carpet tiles, 1 cm per texel, tiling: speckle plus faint tile seams."""
    rng = np.random.default_rng([seed, 2])
    t = 78.0 + 10.0 * _smooth_noise(rng, size, 1.2) + 6.0 * _smooth_noise(rng, size, 20.0)
    seam = np.ones(size, np.float32)
    seam[:1] = 0.93  # faint carpet-tile seams
    t *= seam[:, None] * seam[None, :]
    return t.astype(np.float32)


def _text_lines(img, rng, x0, y0, x1, y1, value, line_h=5, gap=4):
    y = y0
    while y + line_h <= y1:
        xe = int(x0 + (x1 - x0) * rng.uniform(0.5, 1.0))
        img[y : y + line_h - 2, x0:xe] = value
        y += line_h + gap


def _fake_tag(img, rng, x, y, s):
    """A black-bordered square with random inner cells: looks like a fiducial, decodes to none."""
    img[y : y + s, x : x + s] = 20.0
    cells = 10
    c = s / cells
    bits = rng.integers(0, 2, (6, 6))
    for i in range(6):
        for j in range(6):
            if bits[i, j]:
                ya, yb = int(y + (i + 2) * c), int(y + (i + 3) * c)
                xa, xb = int(x + (j + 2) * c), int(x + (j + 3) * c)
                img[ya:yb, xa:xb] = 210.0


def _poster(rng) -> np.ndarray:
    s = ATLAS_SIZE
    img = np.full((s, s), rng.uniform(150, 215), np.float32)
    # Title bar, picture blocks, text, and a boxed logo: rectangles of every contrast.
    img[10:40, 12 : s - 12] = rng.uniform(20, 80)
    for _ in range(int(rng.integers(3, 7))):
        w, h = rng.integers(30, 110, 2)
        x, y = rng.integers(8, s - w - 8), rng.integers(50, s - h - 8)
        img[y : y + h, x : x + w] = rng.uniform(10, 230)
        if rng.random() < 0.5:  # framed box inside a box (fig. 3.17d's "red box in a poster")
            b = int(rng.integers(3, 8))
            img[y + b : y + h - b, x + b : x + w - b] = rng.uniform(120, 240)
    _text_lines(img, rng, 14, 180, s - 14, s - 10, 30.0)
    if rng.random() < 0.7:
        _fake_tag(img, rng, int(rng.integers(10, s - 70)), int(rng.integers(50, 120)), 60)
    return img


def _board(rng) -> np.ndarray:
    s = ATLAS_SIZE
    img = np.full((s, s), 95.0, np.float32)  # cork
    img[:6, :] = img[-6:, :] = img[:, :6] = img[:, -6:] = 50.0  # frame
    for _ in range(int(rng.integers(8, 16))):
        w, h = rng.integers(35, 90), rng.integers(45, 110)
        x, y = rng.integers(8, s - w - 8), rng.integers(8, s - h - 8)
        img[y : y + h, x : x + w] = rng.uniform(185, 225)
        _text_lines(img, rng, x + 4, y + 6, x + w - 4, y + h - 4, rng.uniform(20, 60), 4, 3)
        if rng.random() < 0.3:
            _fake_tag(img, rng, x + 4, y + 4, min(w, h) - 8)
    return img


def _boxes(rng) -> np.ndarray:
    s = ATLAS_SIZE
    img = np.full((s, s), 10.0, np.float32)
    x = 0
    while x < s:  # a row of cardboard boxes with labels and barcodes
        w = int(rng.integers(60, 120))
        img[:, x : x + w] = rng.uniform(110, 140)
        img[:, x : x + 2] = 60.0
        img[int(s * 0.45) : int(s * 0.47), x : x + w] = 85.0  # tape seam
        lx, ly = x + int(rng.integers(6, max(7, w - 50))), int(rng.integers(20, 120))
        img[ly : ly + 40, lx : lx + 44] = 215.0
        for k in range(lx + 3, lx + 41, 3):
            if rng.random() < 0.6:
                img[ly + 22 : ly + 37, k : k + 1 + int(rng.integers(0, 2))] = 25.0
        _text_lines(img, rng, lx + 3, ly + 3, lx + 41, ly + 20, 30.0, 4, 2)
        x += w
    return img


def clutter_atlas(seed: int) -> np.ndarray:
    """(LEVELS, N_ATLAS, 256, 256) float32 mip pyramid; level L uses the top-left 256>>L."""
    rng = np.random.default_rng([seed, 3])
    imgs = (
        [_poster(rng) for _ in range(N_POSTERS)]
        + [_board(rng) for _ in range(N_BOARDS)]
        + [_boxes(rng) for _ in range(N_BOXES)]
    )
    atlas = np.zeros((ATLAS_LEVELS, N_ATLAS, ATLAS_SIZE, ATLAS_SIZE), np.float32)
    for i, img in enumerate(imgs):
        lvl = img
        for L in range(ATLAS_LEVELS):
            n = ATLAS_SIZE >> L
            atlas[L, i, :n, :n] = lvl
            lvl = cv2.pyrDown(lvl)
    return atlas


# Paper around the printed tag: US letter portrait, tag centred (thesis §3.3.3: 600 px tags
# printed ≈15.5 cm wide on letter paper).
PAPER_W_M = 0.2159
PAPER_H_M = 0.2794
PAPER_WHITE = 205.0
INK_BLACK = 22.0


def paper_texture(tag_img: np.ndarray, tag_size_m: float) -> tuple[list[np.ndarray], float]:
    """Mip pyramid of the printed sheet (radiance) and its texel size in metres at level 0."""
    tag = np.asarray(tag_img)
    if tag.ndim == 3:
        tag = cv2.cvtColor(tag, cv2.COLOR_BGR2GRAY)
    n = tag.shape[1]
    texel = tag_size_m / n
    pw, ph = int(round(PAPER_W_M / texel)), int(round(PAPER_H_M / texel))
    pw, ph = max(pw, n + 2), max(ph, n + 2)
    sheet = np.full((ph, pw), PAPER_WHITE, np.float32)
    x0, y0 = (pw - n) // 2, (ph - tag.shape[0]) // 2
    ink = INK_BLACK + (PAPER_WHITE - INK_BLACK) * (tag.astype(np.float32) / 255.0)
    sheet[y0 : y0 + tag.shape[0], x0 : x0 + n] = ink
    levels = [sheet]
    while min(levels[-1].shape) > 24:
        levels.append(cv2.pyrDown(levels[-1]))
    return levels, texel
