"""Cluttered backgrounds for the detector benchmark: photos with many edges, and a synthetic office.

Detection time is driven by edges: every closed Canny loop is a candidate.  The photo sets
crop skimage's ``text`` (printed characters), ``brick`` (a tiled wall), ``coffee`` and ``rocket``
(indoor / outdoor scenes with many straight edges).  ``office`` is drawn here: a wall seen in
perspective with posters (photos in black or white frames, text posters), a window with
mullions, a bookshelf, a whiteboard, a monitor and floor tiles.  Its black-framed pictures and
window panes are rectangles of high contrast, the hardest case for early quad rejection.
"""

from __future__ import annotations

import cv2
import numpy as np

from codec.synth import FRAME, background_frame, background_photo

PHOTO_SETS = ("text", "brick", "coffee", "rocket")
SETS = (*PHOTO_SETS, "office")
_WORDS = [
    "EXIT",
    "MEETING",
    "ROOM",
    "FIRE",
    "SAFETY",
    "PLEASE",
    "KEEP",
    "CLEAR",
    "LAB",
    "204",
    "QUIET",
    "PRINTER",
    "NOTICE",
]
_PHOTOS = ("astronaut", "camera", "chelsea", "coffee", "rocket", "page")


def clutter_frame(rng: np.random.Generator, name: str, size: tuple[int, int] = FRAME) -> np.ndarray:
    """A uint8 background of set ``name`` (one of :data:`SETS`)."""
    if name == "office":
        return office_frame(rng, size)
    if name not in PHOTO_SETS:
        raise ValueError(f"unknown clutter set {name!r}")
    return background_frame(rng, size, name=name)


def _photo_patch(rng: np.random.Generator, w: int, h: int) -> np.ndarray:
    src = background_photo(_PHOTOS[rng.integers(len(_PHOTOS))])
    sh, sw = src.shape
    ch = int(rng.uniform(0.3, 0.9) * sh)
    cw = min(sw, max(8, int(ch * w / max(h, 1))))
    y0, x0 = int(rng.integers(0, sh - ch + 1)), int(rng.integers(0, sw - cw + 1))
    return cv2.resize(src[y0 : y0 + ch, x0 : x0 + cw], (w, h), interpolation=cv2.INTER_AREA)


def _text_block(
    img: np.ndarray, rng: np.random.Generator, x: int, y: int, w: int, h: int, ink: int
):
    line = max(8, int(rng.uniform(10, 26)))
    scale = line / 30.0
    block = np.clip(img[y : y + h, x : x + w], 0, 255).astype(np.uint8)  # putText draws on uint8
    for yy in range(line, h - 2, line + 4):
        words = " ".join(_WORDS[i] for i in rng.integers(len(_WORDS), size=6))
        cv2.putText(block, words, (3, yy), cv2.FONT_HERSHEY_SIMPLEX, scale, ink, 1, cv2.LINE_AA)
    img[y : y + h, x : x + w] = block


def office_frame(rng: np.random.Generator, size: tuple[int, int] = FRAME) -> np.ndarray:
    """A synthetic office wall: posters, frames, window, shelf, whiteboard, monitor, floor."""
    W, H = 1000, 750  # drawn on a larger canvas, then seen through a random perspective
    wall = float(rng.uniform(140, 200))
    img = np.full((H, W), wall, np.float32)
    img += np.linspace(-15, 15, W)[None, :] * rng.choice([-1, 1])
    floor_y = int(rng.uniform(0.72, 0.85) * H)
    img[floor_y:] = rng.uniform(80, 130)
    tile = int(rng.uniform(30, 70))
    for x in range(0, W, tile):
        cv2.line(img, (x, floor_y), (x, H), 60, 1)
    for y in range(floor_y, H, tile // 2):
        cv2.line(img, (0, y), (W, y), 60, 1)
    img[floor_y - 8 : floor_y] = 70  # skirting board
    # window with mullions (bright panes, dark bars)
    wx, wy = int(rng.uniform(20, 300)), int(rng.uniform(30, 120))
    ww, wh = int(rng.uniform(180, 300)), int(rng.uniform(200, 320))
    img[wy : wy + wh, wx : wx + ww] = 60
    nx, ny = int(rng.integers(2, 5)), int(rng.integers(2, 5))
    bar = 8
    pw, ph = (ww - (nx + 1) * bar) / nx, (wh - (ny + 1) * bar) / ny
    for i in range(nx):
        for j in range(ny):
            x0, y0 = int(wx + bar + i * (pw + bar)), int(wy + bar + j * (ph + bar))
            img[y0 : y0 + int(ph), x0 : x0 + int(pw)] = rng.uniform(215, 250)
    # posters and framed pictures
    for _ in range(int(rng.integers(4, 8))):
        pw_, ph_ = int(rng.uniform(60, 200)), int(rng.uniform(60, 220))
        x0, y0 = int(rng.uniform(0, W - pw_)), int(rng.uniform(10, max(11, floor_y - ph_ - 10)))
        kind = rng.integers(3)
        frame = int(rng.uniform(4, 14))
        img[y0 : y0 + ph_, x0 : x0 + pw_] = 20 if kind != 1 else 245  # black or white frame
        inner = img[y0 + frame : y0 + ph_ - frame, x0 + frame : x0 + pw_ - frame]
        if inner.size == 0:
            continue
        ih, iw = inner.shape
        if kind == 2:  # text poster
            inner[:] = 235
            _text_block(inner, rng, 0, 0, iw, ih, 20)
        else:
            inner[:] = _photo_patch(rng, iw, ih)
    # bookshelf: a dark case with book spines
    bx, by = int(rng.uniform(550, 800)), int(rng.uniform(200, 350))
    bw, bh = int(rng.uniform(150, 190)), floor_y - by
    img[by : by + bh, bx : bx + bw] = 50
    for shelf_y in range(by + 10, by + bh - 40, 70):
        x = bx + 6
        while x < bx + bw - 12:
            sw = int(rng.uniform(6, 18))
            sh = int(rng.uniform(40, 62))
            img[shelf_y + 62 - sh : shelf_y + 62, x : x + sw] = rng.uniform(30, 240)
            x += sw + int(rng.integers(0, 3))
    # whiteboard with scribbles, monitor with text
    qx, qy = int(rng.uniform(300, 600)), int(rng.uniform(40, 150))
    qw, qh = 220, 140
    img[qy - 6 : qy + qh + 6, qx - 6 : qx + qw + 6] = 150
    img[qy : qy + qh, qx : qx + qw] = 240
    for _ in range(6):
        pts = (rng.uniform(0, 1, (5, 2)) * [qw, qh] + [qx, qy]).astype(np.int32)
        cv2.polylines(img, [pts], False, float(rng.uniform(10, 90)), 2, cv2.LINE_AA)
    mx, my = int(rng.uniform(100, 500)), floor_y - 200
    img[my : my + 120, mx : mx + 180] = 15
    screen = img[my + 8 : my + 112, mx + 8 : mx + 172]
    screen[:] = 200
    _text_block(screen, rng, 0, 0, screen.shape[1], screen.shape[0], 40)
    img[my + 120 : floor_y, mx + 80 : mx + 100] = 30  # stand
    # the wall seen by a camera turned a little: a random mild perspective
    w, h = size
    src = np.float32([[0, 0], [W, 0], [W, H], [0, H]])
    j = rng.uniform(-0.08, 0.08, (4, 2)) * [w, h]
    dst = np.float32([[0, 0], [w, 0], [w, h], [0, h]]) + j.astype(np.float32)
    M = cv2.getPerspectiveTransform(src, dst)
    out = cv2.warpPerspective(img, M, size, flags=cv2.INTER_AREA, borderMode=cv2.BORDER_REFLECT)
    return np.clip(out, 0, 255).astype(np.uint8)
