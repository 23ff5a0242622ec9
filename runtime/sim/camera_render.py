"""The camera frame renderer: what one webcam on the simulated robot sees, as BGR pixels.

A 2.5-D ray caster (Wolfenstein-style, fast enough for ≤5 ms per 640×480 frame):

1. One ray per image column is cast through the occupancy grid (DDA, numba).  Every non-free
   cell (occupied or unknown) is a wall ``wall_height`` tall.  For each pixel of the column the
   vertical angle decides whether it sees that wall, the floor or the ceiling, and the texture and
   the light-field gain at the world point seen give its radiance.
2. Walls carry procedural features, keyed by a hash of the wall line and a 1.2 m bin along it:
   doors, windows (only in window-lit stretches), and — when ``clutter`` is on — posters, notice
   boards and stacked boxes full of rectangles (the false-positive trap of thesis fig. 3.17).
3. Each marker is a printed sheet (``codec.render`` tag, ``tag_size`` wide, centred at
   ``mount_height`` on US-letter paper) stuck to the wall behind its placement pose.  Its texture
   (a mip level near the on-screen size) is warped into the frame with ``cv2.warpPerspective``;
   a per-column depth test against the ray-cast wall depth hides it where a wall is nearer.
4. Window glare veil, auto-exposure, motion blur from the robot's velocity, vignetting, sensor
   noise (read + shot noise, amplified by the exposure gain) and a JPEG (MJPG) round trip.
   Frames are 3-channel BGR.  By default they are grey (B = G = R): the detector only reads
   luma, and a colour JPEG costs ~2 ms more per frame.  ``SceneConfig(color=True)`` (or
   ``CameraRenderer(color=True)``) tints each surface (carpet, wood, cardboard, ...) instead.

Choices the thesis leaves open (configurable on :class:`SceneConfig`): wall height 2.6 m, paper
size, feature frequencies, the tag snapped to the wall face within 0.3 m behind its pose (the
placement pose is a free cell next to the wall; a sheet taped to the wall is where it really
hangs).  Motion blur is a horizontal box blur of the image shift during the exposure
(yaw rate plus the camera's sideways velocity over the median wall depth); the zoom blur of
forward motion is neglected.

Deterministic: the scene depends on the site (its seed comes from the map contents), the noise
on the ``seed`` given to :class:`CameraRenderer`.
"""

from __future__ import annotations

import math
import time
import zlib
from dataclasses import dataclass, field
from typing import NamedTuple

import cv2
import numpy as np

from placement.occupancy import FREE
from plumbing.kernel_cache import njit
from runtime.camera_models import CameraModel
from runtime.localization.marker_geometry import MAX_SNAP_M, SNAP_RAYS, tag_centres
from runtime.sim import render_textures as tex
from runtime.sim.lighting import LightingConfig, exposure_from_mean, glare_veil, light_field

# Feature kinds stored per wall bin.
PLAIN, DOOR, WINDOW, POSTER, BOARD, BOXES = 0, 1, 2, 3, 4, 5
_POSTER0, _BOARD0, _BOX0 = tex.POSTER0, tex.BOARD0, tex.BOX0
_NP, _NB, _NX = tex.N_POSTERS, tex.N_BOARDS, tex.N_BOXES
# Tint indices (per pixel, applied at the end as chroma): BGR multipliers.
TINTS = np.array(
    [
        [1.00, 1.00, 1.00],  # 0 neutral (paper, posters)
        [0.93, 0.99, 1.03],  # 1 wall paint (warm)
        [1.08, 0.97, 0.92],  # 2 carpet (blue-grey)
        [0.75, 0.92, 1.15],  # 3 wood door
        [0.70, 0.90, 1.12],  # 4 cardboard
        [1.10, 1.02, 0.95],  # 5 window (sky)
        [1.00, 1.00, 0.98],  # 6 ceiling
        [0.85, 0.95, 1.10],  # 7 cork board
    ],
    np.float32,
)


def _chroma_luts() -> tuple[np.ndarray, np.ndarray]:
    """Cr and Cb of each tint (as 256-entry LUTs over the tint index)."""
    b, g, r = TINTS[:, 0], TINTS[:, 1], TINTS[:, 2]
    y = 0.299 * r + 0.587 * g + 0.114 * b
    cr = 128.0 + 0.713 * (r - y) / y * 128.0
    cb = 128.0 + 0.564 * (b - y) / y * 128.0
    lcr = np.full(256, 128, np.uint8)
    lcb = np.full(256, 128, np.uint8)
    lcr[: len(TINTS)] = np.clip(np.round(cr), 0, 255)
    lcb[: len(TINTS)] = np.clip(np.round(cb), 0, 255)
    return lcr, lcb


_LUT_CR, _LUT_CB = _chroma_luts()


@dataclass(frozen=True)
class SceneConfig:
    wall_height: float = 2.6
    clutter: bool = True  # posters, notice boards, boxes (false-positive trap)
    doors: bool = True
    windows: bool = True
    bin_len: float = 1.2  # m of wall per feature slot
    line_quantum: float = 0.5  # wall lines closer than this share features (ragged SLAM walls)
    p_door: float = 0.10
    p_window: float = 0.35  # of the bins in window-lit stretches
    p_poster: float = 0.14
    p_board: float = 0.08
    p_boxes: float = 0.08
    snap_to_wall: float = MAX_SNAP_M  # m behind the marker pose searched for the wall face
    snap_rays: int = SNAP_RAYS  # points across the sheet's width searched for it (tag_centres)
    snap_clear: bool = True  # a sheet's edge inside a wall brings it forward (tag_centres)
    lighting: LightingConfig = field(default_factory=LightingConfig)
    max_depth: float = 60.0
    max_tag_distance: float = 20.0  # farther sheets are < 5 px wide: not drawn
    color: bool = False  # colour frames (surface tints); grey is faster and all the detector uses


@dataclass
class TagSprite:
    tag_id: int
    center: np.ndarray  # (3,) world x, y, z of the tag centre (on the wall face)
    right: np.ndarray  # (2,) unit vector of the tag's +u (image right when facing it)
    normal: np.ndarray  # (2,) unit vector out of the wall
    levels: list[np.ndarray]  # paper texture mip pyramid
    texel: float  # metres per level-0 texel
    gain: float  # light-field gain at the tag


@dataclass
class Scene:
    """Everything the renderer needs about one site + placement, built once."""

    solid: np.ndarray  # uint8 (rows, cols), 1 = wall
    resolution: float
    origin: tuple[float, float]
    seed: int
    cfg: SceneConfig
    light: np.ndarray
    light_origin: tuple[float, float]
    light_cell: float
    wall_tex: np.ndarray
    floor_tex: np.ndarray
    atlas: np.ndarray
    tags: list[TagSprite]
    tag_size: float
    tag_height: float
    _arrays: tuple | None = None

    def set_tags(self, tags: list[TagSprite]) -> None:
        """Replace the markers (use this, not ``scene.tags = ...``: it resets the cache)."""
        self.tags = list(tags)
        self._arrays = None

    def tag_arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(centres (N, 2), normals (N, 2), corners (N, 8, 3): paper TL TR BR BL, tag TL..BL)."""
        if self._arrays is None or len(self._arrays[0]) != len(self.tags):  # built lazily
            cen = np.array([t.center[:2] for t in self.tags]).reshape(-1, 2)
            nrm = np.array([t.normal for t in self.tags]).reshape(-1, 2)
            cor = np.zeros((len(self.tags), 8, 3))
            half = self.tag_size / 2.0
            for i, t in enumerate(self.tags):
                ph, pw = t.levels[0].shape
                cor[i, :4] = _sheet_corners(t, pw * t.texel / 2.0, ph * t.texel / 2.0)
                cor[i, 4:] = _sheet_corners(t, half, half)
            self._arrays = (cen, nrm, cor)
        return self._arrays


def site_seed(occ) -> int:
    """A seed from the map itself, so lighting and decor are a property of the site."""
    h = zlib.crc32(np.ascontiguousarray(occ.state).tobytes())
    h = zlib.crc32(np.float64(occ.resolution).tobytes(), h)
    return int(h)


def default_tag_image(tag_id: int) -> np.ndarray:
    from codec import render  # the codec's printed RCTag (600 px, 2-cell black border)

    # quiet_zone=0: the paper sheet around it is the white margin
    return np.asarray(render(tag_id, size_px=600, quiet_zone=0))


def build_scene(
    occ,
    markers=(),
    *,
    tag_size: float = 0.155,
    tag_height: float = 0.30,
    cfg: SceneConfig | None = None,
    tag_image=default_tag_image,
    seed: int | None = None,
) -> Scene:
    """Build a scene from an :class:`OccupancyMap` and markers (objects with id, x, y, theta)."""
    cfg = cfg or SceneConfig()
    seed = site_seed(occ) if seed is None else int(seed)
    # occupied and unknown cells are both walls: rays must stop at the building's edge too
    solid = np.ascontiguousarray((occ.state != FREE).astype(np.uint8))
    light, lorg, lcell = light_field(occ.width_m, occ.height_m, occ.origin, seed, cfg.lighting)
    scene = Scene(
        solid=solid,
        resolution=float(occ.resolution),
        origin=(float(occ.origin[0]), float(occ.origin[1])),
        seed=seed,
        cfg=cfg,
        light=light,
        light_origin=(float(lorg[0]), float(lorg[1])),
        light_cell=float(lcell),
        wall_tex=tex.wall_texture(seed),
        floor_tex=tex.floor_texture(seed),
        atlas=tex.clutter_atlas(seed),
        tags=[],
        tag_size=float(tag_size),
        tag_height=float(tag_height),
    )
    cache: dict[int, tuple[list[np.ndarray], float]] = {}
    markers = list(markers)
    if cfg.snap_to_wall > 0 and markers:
        centres = tag_centres(
            occ,
            markers,
            cfg.snap_to_wall,
            tag_size=tag_size,
            rays=cfg.snap_rays,
            clear=cfg.snap_clear,
        )
    else:
        centres = np.array([(float(m.x), float(m.y)) for m in markers]).reshape(-1, 2)
    for m, centre in zip(markers, centres, strict=True):
        if m.id not in cache:
            cache[m.id] = tex.paper_texture(tag_image(int(m.id)), tag_size)
        levels, texel = cache[m.id]
        scene.tags.append(_place_tag(scene, m, levels, texel, centre))
    return scene


def scene_from_placement(placement, cfg: SceneConfig | None = None, **kw) -> Scene:
    site = placement.site
    mm = site.marker_model
    return build_scene(
        site.map,
        placement.markers,
        tag_size=mm.tag_size,
        tag_height=mm.mount_height,
        cfg=cfg,
        **kw,
    )


def _place_tag(scene: Scene, m, levels, texel, centre) -> TagSprite:
    """The sheet of marker ``m``, its centre ``centre`` on the wall face
    (:func:`runtime.localization.marker_geometry.tag_centres`, the rule the filter's geometric
    models use too: a sheet taped to a wall lies on its front-most face, so the wall it is
    taped to hides none of it)."""
    n = np.array([math.cos(m.theta), math.sin(m.theta)])
    right = np.array([-n[1], n[0]])  # facing the sheet (looking along -n), +u is to the right
    x, y = float(centre[0]), float(centre[1])
    gain = _light_at(scene, x + 0.1 * n[0], y + 0.1 * n[1])
    return TagSprite(
        int(m.id), np.array([x, y, scene.tag_height]), right, n, levels, texel, float(gain)
    )


def _light_at(scene: Scene, x: float, y: float) -> float:
    c = int((x - scene.light_origin[0]) / scene.light_cell)
    r = int((y - scene.light_origin[1]) / scene.light_cell)
    r = min(max(r, 0), scene.light.shape[0] - 1)
    c = min(max(c, 0), scene.light.shape[1] - 1)
    return float(scene.light[r, c])


# ----------------------------------------------------------------------------------------------
# numba kernels


@njit(cache=True)
def _hash(a, b, c, d, seed):
    h = np.uint64(seed) * np.uint64(0x9E3779B97F4A7C15)
    for v in (a, b, c, d):
        h ^= np.uint64(v & 0xFFFFFFFF) + np.uint64(0x9E3779B97F4A7C15) + (h << np.uint64(6))
        h ^= h >> np.uint64(31)
        h *= np.uint64(0xBF58476D1CE4E5B9)
        h ^= h >> np.uint64(29)
    return float(h >> np.uint64(11)) / 9007199254740992.0


@njit(cache=True, inline="always")
def _axis(cell, g, d, res):
    """One axis of the DDA from grid coordinate ``g`` (in ``cell``) along ``d``: the cell step,
    the ray parameter per cell and at the first cell border (1e30 when ``d`` is 0)."""
    if d > 0:
        return 1, res / d, (cell + 1 - g) * res / d
    if d < 0:
        return -1, -res / d, (g - cell) * res / (-d)
    return 1, 1e30, 1e30


@njit(cache=True)
def _cast(solid, res, ox, oy, px, py, dx, dy, tmax):
    """DDA through the grid. Returns (t, side, step, row, col); t in units of (dx, dy)."""
    rows, cols = solid.shape
    gx = (px - ox) / res
    gy = (py - oy) / res
    c = int(math.floor(gx))
    r = int(math.floor(gy))
    if r < 0 or r >= rows or c < 0 or c >= cols or solid[r, c]:
        return 0.0, 0, 1, r, c
    stepx, tdx, tx = _axis(c, gx, dx, res)
    stepy, tdy, ty = _axis(r, gy, dy, res)
    while True:
        if tx < ty:
            t = tx
            c += stepx
            tx += tdx
            side = 0
            step = stepx
        else:
            t = ty
            r += stepy
            ty += tdy
            side = 1
            step = stepy
        if t > tmax:
            return tmax, side, step, -1, -1
        if r < 0 or r >= rows or c < 0 or c >= cols:
            return t, side, step, r, c
        if solid[r, c]:
            return t, side, step, r, c


@njit(cache=True)
def _bin_feature(side, step, lq, b, seed, p, clutter, doors, windows, gain):
    """Feature kind and atlas index of one wall bin."""
    u = _hash(side * 2 + (step > 0), lq, b, 7, seed)
    k = _hash(side, lq, b, 13, seed)
    idx = int(k * 1e6)
    acc = 0.0
    if windows and gain >= 1.3:
        if u < p[1]:
            return WINDOW, 0
        u = (u - p[1]) / (1.0 - p[1])
    if doors:
        acc += p[0]
        if u < acc:
            return DOOR, 0
    if clutter:
        acc += p[2]
        if u < acc:
            return POSTER, _POSTER0 + idx % _NP
        acc += p[3]
        if u < acc:
            return BOARD, _BOARD0 + idx % _NB
        acc += p[4]
        if u < acc:
            return BOXES, _BOX0 + idx % _NX
    return PLAIN, 0


@njit(cache=True)
def _atlas_sample(atlas, level, idx, fu, fv):
    n = atlas.shape[2] >> level
    iu = int(fu * n)
    iv = int(fv * n)
    if iu < 0:
        iu = 0
    if iu >= n:
        iu = n - 1
    if iv < 0:
        iv = 0
    if iv >= n:
        iv = n - 1
    return atlas[level, idx, iv, iu]


class WallScene(NamedTuple):
    """What the background pass reads of a scene: grid, light field, textures, wall features.
    Built once per renderer (a NamedTuple, so numba takes it as one typed argument)."""

    solid: np.ndarray  # uint8 (rows, cols), 1 = wall
    resolution: float  # m per grid cell
    origin_x: float  # world x, y of the grid's cell (0, 0) corner
    origin_y: float
    wall_height: float
    light: np.ndarray  # light-field gain (rows, cols) of light_cell-sized cells
    light_x: float  # world x, y of the light field's corner
    light_y: float
    light_cell: float
    wall_tex: np.ndarray  # power-of-two square textures
    floor_tex: np.ndarray
    atlas: np.ndarray  # (levels, items, n, n) poster / board / box mip atlas
    seed: int  # of the wall features
    bin_len: float  # m of wall per feature slot
    line_quantum: float
    probs: np.ndarray  # p_door, p_window, p_poster, p_board, p_boxes
    clutter: bool
    doors: bool
    windows: bool
    max_depth: float


class CameraView(NamedTuple):
    """One frame's camera: world pose (x, y, z, yaw) and pinhole intrinsics (pixels)."""

    x: float
    y: float
    z: float
    yaw: float
    fx: float
    fy: float
    cx: float
    cy: float


class FrameBuffers(NamedTuple):
    """The background pass's outputs, allocated once per renderer."""

    rad: np.ndarray  # float32 (H, W) radiance
    tint: np.ndarray  # uint8 (H, W) surface tint index
    depth: np.ndarray  # float64 (W,) wall depth per column
    wincount: np.ndarray  # int64 (W,) window pixels per column (glare veil)


# nogil: the five cameras of a snapshot render on the worker pool's threads; without it the
# ray caster holds the GIL and the threads (and the event loop) take turns instead.
@njit(cache=True, fastmath=True, nogil=True)
def _render_background(scene: WallScene, view: CameraView, out: FrameBuffers) -> None:
    solid, res, ox, oy = scene.solid, scene.resolution, scene.origin_x, scene.origin_y
    cam_x, cam_y, cam_z, yaw = view.x, view.y, view.z, view.yaw
    fx, fy, cx, cy = view.fx, view.fy, view.cx, view.cy
    wall_h, light, lcell = scene.wall_height, scene.light, scene.light_cell
    lox, loy = scene.light_x, scene.light_y
    wall_tex, floor_tex, atlas = scene.wall_tex, scene.floor_tex, scene.atlas
    seed, bin_len, lquant, probs = scene.seed, scene.bin_len, scene.line_quantum, scene.probs
    clutter, doors, windows = scene.clutter, scene.doors, scene.windows
    max_depth = scene.max_depth
    rad, tint, depth, wincount = out.rad, out.tint, out.depth, out.wincount
    H, W = rad.shape
    fxw, fyw = math.cos(yaw), math.sin(yaw)  # forward
    lxw, lyw = -fyw, fxw  # left
    lrows, lcols = light.shape
    inv_lcell = 1.0 / lcell
    tmask = wall_tex.shape[0] - 1  # textures are power-of-two squares
    fmask = floor_tex.shape[0] - 1
    # Pass 1, per column: cast the ray, find the wall feature.
    cdx = np.empty(W)
    cdy = np.empty(W)
    ckind = np.empty(W, np.int64)
    caidx = np.empty(W, np.int64)
    csl = np.empty(W)
    cgain = np.empty(W)
    clevel = np.empty(W, np.int64)
    cwu = np.empty(W, np.int64)
    for u in range(W):
        a = (u - cx) / fx
        dx = fxw - a * lxw
        dy = fyw - a * lyw
        cdx[u] = dx
        cdy[u] = dy
        t, side, step, r, c = _cast(solid, res, ox, oy, cam_x, cam_y, dx, dy, max_depth)
        depth[u] = t
        hx = cam_x + t * dx
        hy = cam_y + t * dy
        if side == 0:
            s = hy
            line = hx
        else:
            s = hx
            line = hy
        lq = int(math.floor(line / lquant + 0.5))
        b = int(math.floor(s / bin_len))
        sl = s - b * bin_len  # 0..bin_len along the bin
        lx = cam_x + max(t - 0.1, 0.0) * dx  # light a little in front of the wall
        ly = cam_y + max(t - 0.1, 0.0) * dy
        li = min(max(int((lx - lox) / lcell), 0), lcols - 1)
        lj = min(max(int((ly - loy) / lcell), 0), lrows - 1)
        g = light[lj, li]
        kind, aidx = _bin_feature(side, step, lq, b, seed, probs, clutter, doors, windows, g)
        if side == 1:
            g *= 0.92  # a little shading by face orientation helps depth perception
        if r < 0:  # past max depth: a distant dark wall
            kind = -1
        foot = t / fx  # metres per pixel at the wall: pick the atlas mip level
        level = 0
        tx_m = 0.7 / 256.0
        while level < 3 and foot > tx_m * 1.5:
            tx_m *= 2.0
            level += 1
        ckind[u] = kind
        caidx[u] = aidx
        csl[u] = sl
        cgain[u] = g
        clevel[u] = level
        cwu[u] = int(sl * 100.0) & tmask
        wincount[u] = 0
    # Pass 2, row-major: wall, floor or ceiling for every pixel.
    for v in range(H):
        bv = (v - cy) / fy  # >0: below the optical axis
        if bv > 1e-9:
            tf = cam_z / bv
        else:
            tf = 0.0
        if bv < -1e-9:
            tc = (wall_h - cam_z) / (-bv)
        else:
            tc = 0.0
        fl_u = -2
        fl_gain = np.float32(1.0)
        for u in range(W):
            t = depth[u]
            z = cam_z - bv * t
            if z >= 0.0 and z <= wall_h:
                kind = ckind[u]
                sl = csl[u]
                val = wall_tex[int(z * 100.0) & tmask, cwu[u]]
                ti = 1
                g = cgain[u]
                if z < 0.08:
                    val = 70.0
                if kind == DOOR:
                    if 0.15 <= sl <= 1.05 and z <= 2.05:
                        ti = 3
                        val = 95.0
                        if sl < 0.2 or sl > 1.0 or z > 2.0:
                            val = 45.0
                        elif 0.9 <= sl <= 0.97 and 0.95 <= z <= 1.02:
                            val = 190.0
                elif kind == WINDOW:
                    if 0.1 <= sl <= 1.1 and 0.8 <= z <= 2.2:
                        ti = 5
                        g = 1.0  # daylight does not care about the corridor's lamps
                        if sl < 0.14 or sl > 1.06 or z < 0.84 or z > 2.16 or abs(sl - 0.6) < 0.02:
                            val = 150.0
                        else:
                            val = 700.0
                            wincount[u] += 1
                elif kind == POSTER:
                    if 0.3 <= sl <= 0.9 and 0.95 <= z <= 1.8:
                        ti = 0
                        val = _atlas_sample(
                            atlas, clevel[u], caidx[u], (sl - 0.3) / 0.6, (1.8 - z) / 0.85
                        )
                elif kind == BOARD:  # a low notice board (0.6-1.35 m): in the cameras' view
                    if 0.1 <= sl <= 1.1 and 0.6 <= z <= 1.35:
                        ti = 7
                        val = _atlas_sample(
                            atlas, clevel[u], caidx[u], (sl - 0.1) / 1.0, (1.35 - z) / 0.75
                        )
                elif kind == BOXES:
                    if 0.05 <= sl <= 1.15 and z <= 0.55:
                        ti = 4
                        val = _atlas_sample(
                            atlas, clevel[u], caidx[u], (sl - 0.05) / 1.1, (0.55 - z) / 0.55
                        )
                elif kind == -1:
                    val = 40.0
                rad[v, u] = val * g
                tint[v, u] = ti
            elif z < 0.0:
                px = cam_x + tf * cdx[u]
                py = cam_y + tf * cdy[u]
                if (u & 7) == 0 or u == 0 or fl_u != u - 1:
                    # the light field is smooth (0.25 m cells): look it up every 8th pixel
                    li = min(max(int((px - lox) * inv_lcell), 0), lcols - 1)
                    lj = min(max(int((py - loy) * inv_lcell), 0), lrows - 1)
                    fl_gain = light[lj, li]
                fl_u = u
                # (int() truncates toward 0; the & mask wraps negatives: the texture tiles)
                rad[v, u] = floor_tex[int(py * 200.0) & fmask, int(px * 200.0) & fmask] * fl_gain
                tint[v, u] = 2
            else:
                px = cam_x + tc * cdx[u] + 4096.0
                py = cam_y + tc * cdy[u] + 4096.0
                iu = int(px / 0.6)
                iv = int(py / 0.6)
                gu = px / 0.6 - iu
                gv = py / 0.6 - iv
                val = 185.0
                if gu < 0.03 or gv < 0.03:
                    val = 120.0
                elif (iu & 3) == 0 and (iv & 3) == 0:
                    val = 450.0  # light panel
                # the ceiling is as bright as the stretch below it (dim lamps: dark ceiling)
                li = min(max(int((px - 4096.0 - lox) / lcell), 0), lcols - 1)
                lj = min(max(int((py - 4096.0 - loy) / lcell), 0), lrows - 1)
                rad[v, u] = val * light[lj, li]
                tint[v, u] = 6


@njit(cache=True, fastmath=True, nogil=True)
def _finish(rad, veil, vign, gain, noise, off, read2, shot, blur_k, row, out):
    """Motion blur, exposure, glare veil, vignetting and sensor noise -> luma plane (uint8).

    ``blur_k`` > 1: horizontal box blur of that many pixels (edge pixels replicated), done with
    a running sum per row before the noise (the sensor's noise is not smeared by motion).
    """
    H, W = rad.shape
    n = noise.shape[0]
    ra = np.float32(read2 * gain)
    sh = np.float32(shot)
    gn = np.float32(gain)
    h = blur_k // 2
    inv_k = np.float32(1.0 / blur_k)
    k = off
    for v in range(H):
        if k + W >= n:
            k = 0
        if blur_k > 1:
            acc = np.float32(0.0)
            for i in range(-h, h + 1):
                acc += rad[v, min(max(i, 0), W - 1)]
            for u in range(W):
                row[u] = acc * inv_k
                acc += rad[v, min(u + h + 1, W - 1)] - rad[v, max(u - h, 0)]
        else:
            for u in range(W):
                row[u] = rad[v, u]
        for u in range(W):
            val = (row[u] + veil[u]) * gn * vign[v, u]
            val = min(val, np.float32(300.0))
            x = int(val + noise[k + u] * math.sqrt(ra + sh * val) + np.float32(0.5))
            # integer clamp: this form vectorises, a float clamp + uint8 cast does not
            if x < 0:
                x = 0
            if x > 255:
                x = 255
            out[v, u] = x
        k += W


# ----------------------------------------------------------------------------------------------


@dataclass
class VisibleTag:
    """Ground truth about a marker in a rendered frame."""

    tag_id: int
    corners: np.ndarray  # (4, 2) pixel corners of the black tag square (TL, TR, BR, BL)
    distance: float  # m, camera to tag centre (horizontal)
    view_angle: float  # rad, angle between the tag normal and the direction to the camera
    bearing: float  # rad, tag centre bearing in the camera frame (left positive)
    in_frame: bool  # whole tag square inside the image
    visible_fraction: float  # fraction of the tag's columns that passed the depth test
    width_px: float  # apparent width of the tag square, pixels


@dataclass
class RenderInfo:
    tags: list[VisibleTag]
    exposure: float
    blur_px: float


class CameraRenderer:
    """Renders one camera model's view of a :class:`Scene`. Deterministic given ``seed``."""

    NOISE_POOL = 1 << 19

    def __init__(
        self,
        scene: Scene,
        model: CameraModel,
        seed: int = 0,
        jpeg: bool = True,
        color: bool | None = None,
    ):
        self.scene = scene
        self.model = model
        self.jpeg = jpeg
        # Colour costs ~2-3 ms a frame (three-channel JPEG); the detector only uses luma.
        self.color = scene.cfg.color if color is None else bool(color)
        self.rng = np.random.default_rng(seed)
        self.noise = self.rng.standard_normal(self.NOISE_POOL).astype(np.float32)
        H, W = model.height, model.width
        self._rad = np.empty((H, W), np.float32)
        self._tint = np.empty((H, W), np.uint8)
        self._depth = np.empty(W, np.float64)
        self._win = np.empty(W, np.int64)
        self._out = np.empty((H, W), np.uint8)
        self._row = np.empty(W, np.float32)
        yy, xx = np.mgrid[0:H, 0:W].astype(np.float32)
        r2 = ((xx - model.cx) ** 2 + (yy - model.cy) ** 2) / (model.cx**2 + model.cy**2)
        self._vign = (1.0 - 0.18 * r2).astype(np.float32)  # mild cos^4-like fall-off
        c = scene.cfg
        probs = np.array([c.p_door, c.p_window, c.p_poster, c.p_board, c.p_boxes])
        self._walls = WallScene(
            scene.solid, float(scene.resolution), float(scene.origin[0]), float(scene.origin[1]),
            float(c.wall_height), scene.light, float(scene.light_origin[0]),
            float(scene.light_origin[1]), float(scene.light_cell), scene.wall_tex,
            scene.floor_tex, scene.atlas, int(scene.seed), float(c.bin_len),
            float(c.line_quantum), probs, bool(c.clutter), bool(c.doors), bool(c.windows),
            float(c.max_depth),
        )  # fmt: skip
        self._buffers = FrameBuffers(self._rad, self._tint, self._depth, self._win)
        self.last_exposure: float | None = None
        # The MJPG bytes of the last frame (None without ``jpeg``): what the webcam sent over
        # USB, so a recorder can store them instead of compressing the decoded frame again.
        self.last_jpeg: bytes | None = None
        self.jpeg_s = 0.0

    def render(
        self,
        cam_x: float,
        cam_y: float,
        cam_yaw: float,
        *,
        velocity: tuple[float, float] = (0.0, 0.0),
        mount_yaw: float = 0.0,
        cam_z: float | None = None,
        with_info: bool = False,
    ):
        """BGR uint8 frame from camera pose (x, y, yaw); ``velocity`` is the robot's (v, ω).

        ``mount_yaw`` is the camera's yaw on the robot (for the sideways part of the motion).
        With ``with_info`` returns ``(frame, RenderInfo)``.
        """
        s, m = self.scene, self.model
        cz = m.mount_height if cam_z is None else float(cam_z)
        c = s.cfg
        view = CameraView(float(cam_x), float(cam_y), float(cz), float(cam_yaw),
                          m.fx, m.fy, m.cx, m.cy)  # fmt: skip
        _render_background(self._walls, view, self._buffers)
        rad = self._rad
        infos = self._draw_tags(float(cam_x), float(cam_y), cz, float(cam_yaw))
        # Motion blur: horizontal image shift during the exposure.
        v, w = velocity
        d_med = float(np.median(np.minimum(self._depth, 20.0))) or 1.0
        v_left = -float(v) * math.sin(mount_yaw)
        blur = abs(m.fx * (float(w) + v_left / max(d_med, 0.3))) * m.exposure_s
        blur_k = (int(round(blur)) | 1) if blur >= 1.5 else 1
        blur_k = min(blur_k, m.width // 2 - 1)
        veil = glare_veil(self._win, m.height, c.lighting.glare_strength)
        # auto-exposure meters the mean (blur does not change it); the veil adds its mean
        gain = exposure_from_mean(float(rad[::8, ::8].mean()) + float(veil.mean()), c.lighting)
        self.last_exposure = gain
        off = int(self.rng.integers(0, self.NOISE_POOL))
        _finish(
            rad,
            veil,
            self._vign,
            gain,
            self.noise,
            off,
            m.read_noise**2,
            m.shot_gain,
            blur_k,
            self._row,
            self._out,
        )
        t_jpeg = time.perf_counter()
        frame = self._encode_decode()
        self.jpeg_s = time.perf_counter() - t_jpeg  # the MJPG round trip's share (benchmarks)
        if with_info:
            return frame, RenderInfo(infos, gain, blur)
        return frame

    def _encode_decode(self) -> np.ndarray:
        """Luma (+ surface chroma when ``color``) -> BGR, through the webcam's MJPG."""
        q = [cv2.IMWRITE_JPEG_QUALITY, self.model.jpeg_quality]
        if self.color:
            # chroma per surface tint, at a fraction of the cost of three noisy planes
            lut_cr, lut_cb = cv2.LUT(self._tint, _LUT_CR), cv2.LUT(self._tint, _LUT_CB)
            bgr = cv2.cvtColor(cv2.merge((self._out, lut_cr, lut_cb)), cv2.COLOR_YCrCb2BGR)
            if not self.jpeg:
                self.last_jpeg = None
                return bgr
            ok, buf = cv2.imencode(".jpg", bgr, q)
            self.last_jpeg = buf.tobytes()
            return cv2.imdecode(buf, cv2.IMREAD_COLOR)
        if not self.jpeg:
            self.last_jpeg = None
            return cv2.cvtColor(self._out, cv2.COLOR_GRAY2BGR)
        ok, buf = cv2.imencode(".jpg", self._out, q)
        self.last_jpeg = buf.tobytes()
        return cv2.cvtColor(cv2.imdecode(buf, cv2.IMREAD_GRAYSCALE), cv2.COLOR_GRAY2BGR)

    def encode_jpeg(self, frame: np.ndarray) -> bytes:
        ok, buf = cv2.imencode(".jpg", frame, [cv2.IMWRITE_JPEG_QUALITY, self.model.jpeg_quality])
        return buf.tobytes()

    # ------------------------------------------------------------------------------------------
    def _draw_tags(self, cam_x, cam_y, cam_z, yaw) -> list[VisibleTag]:
        s, m = self.scene, self.model
        W, H = m.width, m.height
        out: list[VisibleTag] = []
        if not s.tags:
            return out
        cyaw, syaw = math.cos(yaw), math.sin(yaw)
        cen, nrm, corners = s.tag_arrays()
        # Cheap vectorised culling first: facing the camera, in front, near the view cone.
        rx_all = cen[:, 0] - cam_x
        ry_all = cen[:, 1] - cam_y
        dist_all = np.hypot(rx_all, ry_all)
        fwd = rx_all * cyaw + ry_all * syaw
        lat = -rx_all * syaw + ry_all * cyaw
        facing = (rx_all * nrm[:, 0] + ry_all * nrm[:, 1]) < 0.0
        reach = np.arctan2(0.2, np.maximum(dist_all, 1e-6))  # half the sheet's angular size
        in_cone = np.abs(np.arctan2(lat, fwd)) <= m.hfov / 2.0 + reach + 0.02
        keep = facing & (fwd > 0.05) & in_cone & (dist_all < s.cfg.max_tag_distance)
        for k in np.flatnonzero(keep):
            tg = s.tags[k]
            # project the 4 paper corners and the 4 tag corners at once
            pts = corners[k]
            dx = pts[:, 0] - cam_x
            dy = pts[:, 1] - cam_y
            zc = dx * cyaw + dy * syaw
            if zc.min() < 0.05:
                continue  # part of the sheet is behind the lens: skip it
            xc = dx * syaw - dy * cyaw
            uv = np.empty((8, 2))
            uv[:, 0] = m.cx + m.fx * xc / zc
            uv[:, 1] = m.cy + m.fy * (cam_z - pts[:, 2]) / zc
            puv, tuv = uv[:4], uv[4:]
            x0 = max(int(math.floor(puv[:, 0].min())), 0)
            y0 = max(int(math.floor(puv[:, 1].min())), 0)
            x1 = min(int(math.ceil(puv[:, 0].max())) + 1, W)
            y1 = min(int(math.ceil(puv[:, 1].max())) + 1, H)
            if x0 >= x1 or y0 >= y1:
                continue
            # depth test per column: the ray of column u meets the sheet's line at depth t
            a = (np.arange(x0, x1, dtype=np.float64) - m.cx) / m.fx
            ddx = cyaw + a * syaw  # ray direction (unit forward depth)
            ddy = syaw - a * cyaw
            rx, ry = tg.right
            det = ddy * rx - ddx * ry
            det = np.where(np.abs(det) < 1e-12, 1e-12, det)
            t = (ry_all[k] * rx - rx_all[k] * ry) / det
            colvis = (t > 0.0) & (t <= self._depth[x0:x1] + 0.03)
            # visible fraction over the tag square's own columns
            tx0, tx1 = tuv[:, 0].min() - x0, tuv[:, 0].max() - x0
            c0, c1 = max(int(math.ceil(tx0)), 0), min(int(math.floor(tx1)) + 1, x1 - x0)
            vis_frac = float(colvis[c0:c1].mean()) if c1 > c0 else 0.0
            tag_in = bool(
                tuv[:, 0].min() >= 0
                and tuv[:, 0].max() <= W - 1
                and tuv[:, 1].min() >= 0
                and tuv[:, 1].max() <= H - 1
            )
            width_px = 0.5 * (math.hypot(*(tuv[1] - tuv[0])) + math.hypot(*(tuv[2] - tuv[3])))
            dist = float(dist_all[k])
            cosv = -(rx_all[k] * tg.normal[0] + ry_all[k] * tg.normal[1]) / max(dist, 1e-9)
            out.append(
                VisibleTag(
                    tg.tag_id,
                    tuv.astype(np.float32),
                    dist,
                    math.acos(max(-1.0, min(1.0, cosv))),
                    math.atan2(float(lat[k]), float(fwd[k])),
                    tag_in,
                    vis_frac,
                    width_px,
                )
            )
            if not colvis.any():
                continue
            # pick the mip level whose texel is just finer than a screen pixel
            paper_w_px = max(math.hypot(*(puv[1] - puv[0])), math.hypot(*(puv[2] - puv[3])), 1.0)
            level = 0
            while level + 1 < len(tg.levels) and tg.levels[level + 1].shape[1] >= paper_w_px:
                level += 1
            img = tg.levels[level]
            lh, lw = img.shape
            src = np.array([[0, 0], [lw, 0], [lw, lh], [0, lh]], np.float32) - 0.5
            dst = (puv - np.array([x0, y0])).astype(np.float32)
            Hm = cv2.getPerspectiveTransform(src, dst)
            warped = cv2.warpPerspective(
                img,
                Hm,
                (x1 - x0, y1 - y0),
                flags=cv2.INTER_LINEAR,
                borderMode=cv2.BORDER_CONSTANT,
                borderValue=-1.0,
            )
            mask = warped >= 0.0
            mask &= colvis[None, :]
            np.copyto(self._rad[y0:y1, x0:x1], warped * np.float32(tg.gain), where=mask)
            np.copyto(self._tint[y0:y1, x0:x1], np.uint8(0), where=mask)
        return out


def _sheet_corners(tg: TagSprite, a: float, b: float) -> np.ndarray:
    """World corners TL, TR, BR, BL (as seen facing the sheet) of a 2a × 2b rectangle."""
    c, r = tg.center, tg.right
    return np.array(
        [
            [c[0] - a * r[0], c[1] - a * r[1], c[2] + b],
            [c[0] + a * r[0], c[1] + a * r[1], c[2] + b],
            [c[0] + a * r[0], c[1] + a * r[1], c[2] - b],
            [c[0] - a * r[0], c[1] - a * r[1], c[2] - b],
        ]
    )
