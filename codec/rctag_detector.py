"""The RCTag detection pipeline (thesis §3.3.2, fig. 3.12), with our choices marked *.

1. grayscale (done by the caller), Gaussian blur σ;
2. Canny at scales 1, 1/2 (*the thesis adds 1/4; its profiles keep it), then contours.  *On
   dense texture the Canny thresholds are raised (``max_edge_density``).  *Corner gaps in the
   edge loops are closed (3x3 dilation at the coarse scales, end-point bridging at full
   resolution), and only the hole side of closed loops is used: open texture curves have no
   hole.  *``coarse_first`` (off by default) searches the coarse scales first and full
   resolution only in boxes round their candidates: faster, but blind to tags the 1/2 scale
   cannot see (``codec.profiles`` has the figures);
3. 4-corner convex polygons with area > ``min_area`` px² (full-resolution pixels; thesis: 500);
   *a 5th/6th vertex that only clips a corner is dropped.  *Before Douglas-Peucker, holes and
   their loops must be darker just inside than just outside (``dark_gate``: a tag's border is
   black), in one compiled batch; *a small loop whose holes are all below the minimum area
   has its outer side tried; *a small loop that is light just inside with no compact hole
   (Canny kept only the quiet zone's outer edge) has its dark blob found by Otsu's threshold
   inside it, and that blob's hull is the border (``light_ring``); *below scale 1 only quads
   of ``coarse_area_factor`` x the minimum are sought (the coarse scales are for large
   blurred tags);
4. *a vectorised gate (inside each rough corner darker than outside), then the corners as
   intersections of lines fitted to the contour's sides; ``cv2.cornerSubPix`` only for quads
   from the coarse scales (at scale 1 the fitted corners measured more accurate); the
   homography (closed form, vectorised); *then every candidate that passes a contrast
   precheck gets its corners re-measured from sub-pixel edge lines on the unblurred image
   (:mod:`codec.corner_refine`): the contour corners are quantised to edge pixels and sat
   ~0.2 px inside the true square (``rctag bench`` corner table);
5. the threshold: the thesis's local-mean-C (``threshold="image"``: ``white = v > mean(window
   t_w) - t_c``, evaluated at the sample points from an integral image, which equals
   thresholding the whole frame), or *``"tag"`` (default): a two-cluster split of the tag's own
   samples after dividing out a light plane fitted to its black border;
6. sample the 10x10 cell centres (*from the unblurred image by default, re-read from the
   blurred one if that fails, *and for cells under 2.5 px once more with the cell grid
   sharpened, ``sharpen_small_cells``) and check the 64 border cells (*up to
   ``max_border_errors`` may read white; strict mode: none);
7. try the 4 rotations (*an exact codeword is found by table lookup), decode with
   ``reedsolo.RSCodec(3)``, reject bad codes, corrections that touch the 4 undrawn bits, and
   ties between two IDs;
8. merge the detections of one tag found several times (scales, duplicate contours), keeping
   the fewest corrections, then the finest scale.

The small-array arithmetic of the corner refinement, the side fit, the per-tag threshold and
the darkness gate is compiled (:mod:`codec.detector_kernels`, numba, without the GIL);
``StageClock`` times each stage for ``rctag bench``.  Output buffers are not kept between
frames: passing ``dst=`` arrays through the blur-to-gap-closing chain measured no faster
(1.41 against 1.39 ms per frame, 30 cluttered frames x 10, 2026-12-24), since the allocator
hands the freed 300 KB blocks straight back.

Beyond the thesis, and why: Reed-Solomon is linear, so ID 0 is the all-black square and a flat
dark quad decodes to it.  ID 0 is a bad code, but we also demand a real contrast between the
white data cells and the black border (``min_contrast``), so no flat or low-contrast quad is
ever accepted, whatever the code table says.
"""

from __future__ import annotations

import time
from functools import cache

import cv2
import numpy as np
import reedsolo

from codec.code_table import is_valid_id, valid_ids
from codec.corner_refine import refine_corners
from codec.encoding import BORDER, CELLS, GRID, N_BITS, all_words, word_to_bytes
from codec.profiles import RCTagParams

_RS = reedsolo.RSCodec(3)

# Unit-square coordinates (u right, v down) of the 10x10 cell centres, row-major.
_c = (np.arange(CELLS) + 0.5) / CELLS
_UV = np.stack(np.meshgrid(_c, _c), axis=-1).reshape(-1, 2)
_OFF = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]]) * (0.2 / CELLS)
_UV_SUB = (_UV[:, None, :] + _OFF[None]).reshape(-1, 2)
_BORDER_MASK = np.ones((CELLS, CELLS), bool)
_BORDER_MASK[BORDER : BORDER + GRID, BORDER : BORDER + GRID] = False
_BORDER_FLAT = _BORDER_MASK.reshape(-1)
_DATA_FLAT = ~_BORDER_FLAT
_KERNEL = np.ones((3, 3), np.uint8)
# Loops up to this area (full-resolution px²; x s² on a level of scale s) get their outer side
# tried even when none of their holes is big enough: small tags, whose inside data edges cut
# into pieces (48 px face-on with its quiet zone is ~4500 px²; larger tags keep a big hole).
_SMALL_LOOP_AREA = 5000.0
# The border-darkness gate on contours (_dark_inside): samples this far (px, at the contour's
# scale) in and out, and the contrast they must show, as a fraction of min_contrast.
_DARK_STEP = 1.5
_DARK_FRACTION = 0.25
_SMALL_LOOP_MAX_LEN = int(np.sqrt(50.0 * _SMALL_LOOP_AREA))
# What a candidate's contour is, which decides how its sides are fitted: the hole side of a
# closed loop, an open loop's outer side, or a light ring's dark blob (below).
_CLOSED, _OPEN, _BLOB = 0, 1, 2
# Light-ring candidates (RCTagParams.light_ring): the offset that moves a side fitted to the
# dark pixels' outline out to the edge between them and the white (half a pixel: the outline
# runs through the centres of the outermost dark pixels; on the text set's two 24 px / 60 deg
# tags 0 and 0.5 px decoded both, 1 px neither).  The blob must be at least this fraction of
# the minimum area (a 24 px tag at 60 deg is ~290 px² with its border).
_BLOB_OFFSET = 0.5
_BLOB_MIN_AREA_FRACTION = 0.5
_ROI_PAD = 3  # px of image round a coarse_first box that its Canny sees and then drops
_DP_POINTS = 128  # longer contours are thinned to about this many points for Douglas-Peucker
# The hole side of a dilated Canny loop lies this far (px, at the contour's scale) inside the
# edge: fitted sides are moved out by it.  Chosen on rendered tags; see
# tests/codec/test_detect.py::test_corner_accuracy_on_clean_renders.
HOLE_OFFSET = 1.5
HOLE_OFFSET_UNDILATED = 0.0
_POW2 = np.left_shift(1, np.arange(N_BITS - 1, -1, -1, dtype=np.int64))  # bit 0 is the MSB
# _ROT_IDX[k]: flat indices such that np.rot90(grid, k).reshape(-1) == grid.reshape(-1)[idx]
_ROT_IDX = np.array(
    [np.rot90(np.arange(N_BITS).reshape(GRID, GRID), k).reshape(-1) for k in range(4)]
)


def square_to_quads(quads: np.ndarray) -> np.ndarray:
    """Homographies (N, 3, 3) mapping the unit square (0,0),(1,0),(1,1),(0,1) onto each quad.

    Closed form (Heckbert 1989), so no per-candidate solve is needed; compiled
    (:func:`codec.detector_kernels.square_to_quads`): as ~25 numpy calls it cost ~0.1 ms of
    thread time each of the three times a frame needs it.
    """
    from codec.detector_kernels import square_to_quads as kernel

    return kernel(np.ascontiguousarray(quads, dtype=np.float64))


def _fit_quad(
    contour: np.ndarray, approx: np.ndarray, offset: float = HOLE_OFFSET
) -> np.ndarray | None:
    """Corners as intersections of lines fitted to the contour's four sides.

    Douglas-Peucker vertices on a closed contour depend on where the contour starts and can sit
    a good fraction of a cell off the true corner; fitting each side (its middle 70 %, away from
    the corners that blur rounds) with ``cv2.fitLine`` and intersecting neighbours gives
    sub-pixel corners.  Each side is then pushed ``offset`` px outward: the hole side of an edge
    loop lies inside the edge itself.

    Compiled (:func:`codec.detector_kernels.fit_quad`): as Python floats with four
    ``cv2.fitLine`` calls it measured ~36 µs per candidate against ~6 µs, and it runs for every
    candidate that passes the corner gate (~4 per cluttered frame).
    The kernel's line fit is ``cv2.fitLine``'s (DIST_L2) in float64: corners agree with the
    OpenCV version to ~1e-4 px, and accept the same quads.
    """
    from codec.detector_kernels import fit_quad

    ap = np.ascontiguousarray(approx, dtype=np.int32).reshape(-1, 2)
    if ap.shape[0] != 4:  # the kernel reads four vertices, unchecked
        raise ValueError(f"a quad has 4 vertices, got {ap.shape[0]}")
    ok, quad = fit_quad(
        np.ascontiguousarray(contour, dtype=np.int32).reshape(-1, 2), ap, float(offset)
    )
    return quad if ok else None


def _outward_line(
    points: np.ndarray, cx: float, cy: float, offset: float
) -> tuple[float, float, float]:
    """The line ``cv2.fitLine`` fits to ``points`` as ``(nx, ny, c)`` with ``nx·x + ny·y = c``,
    its normal pointing away from the inside point ``(cx, cy)``, pushed ``offset`` px out."""
    vx, vy, x0, y0 = cv2.fitLine(points, cv2.DIST_L2, 0, 0.01, 0.01).ravel().tolist()
    nx, ny = -vy, vx
    c = nx * x0 + ny * y0
    if nx * cx + ny * cy > c:  # make the normal point outward
        nx, ny, c = -nx, -ny, -c
    return nx, ny, c + offset


def _fit_quad_near(
    contour: np.ndarray, approx: np.ndarray, offset: float = 0.0
) -> np.ndarray | None:
    """Like :func:`_fit_quad` for contours that are not simple loops (a broken loop traced on
    both sides): each side's line is fitted to the contour points near the rough side."""
    pts = contour.astype(np.float64)
    ap = approx.astype(np.float64)
    centre = ap.mean(axis=0)
    lines = []
    for k in range(4):
        a, b = ap[k], ap[(k + 1) % 4]
        d = b - a
        length = float(np.hypot(*d))
        if length < 3:
            return None
        rel = pts - a
        t = (rel @ d) / (length * length)
        dist = np.abs(rel[:, 0] * d[1] - rel[:, 1] * d[0]) / length
        near = (t > 0.15) & (t < 0.85) & (dist < max(1.5, 0.06 * length))
        if near.sum() < 0.5 * 0.7 * length:  # the side must really be drawn, not just hull
            return None
        lines.append(_outward_line(pts[near].astype(np.float32), centre[0], centre[1], offset))
    quad = _intersect(lines)
    if quad is None:
        return None
    side = np.sqrt(abs(cv2.contourArea(approx.astype(np.float32))))
    if np.linalg.norm(quad - ap, axis=1).max() > 0.25 * side + 2:
        return None
    return quad


def _intersect(lines: list) -> np.ndarray | None:
    """Corner k where line k-1 meets line k (lines as Python (a, b, c) with a x + b y = c)."""
    quad = []
    for k in range(4):
        a1, b1, c1 = lines[k - 1]
        a2, b2, c2 = lines[k]
        det = a1 * b2 - a2 * b1
        if abs(det) < 1e-6:
            return None
        quad.append(((c1 * b2 - c2 * b1) / det, (a1 * c2 - a2 * c1) / det))
    return np.array(quad)


def _project(H: np.ndarray, uv: np.ndarray) -> np.ndarray:
    """(N,3,3) x (M,2) -> (N, M, 2) image points."""
    p = H[:, :, :2] @ uv.T + H[:, :, 2:3]  # (N, 3, M)
    return np.moveaxis(p[:, :2] / p[:, 2:3], 1, 2)


# Least-squares fit of a plane a + b u + c v to the 64 border samples, as one (3, 64) matrix:
# the light plane of the per-tag threshold (codec.detector_kernels.tag_threshold).  Light falls
# off across a tag (gradients, glare), so one threshold per tag fails on large tags; the border
# is known black, so a plane through its samples is the local black level.
_BORDER_IDX = np.flatnonzero(_BORDER_FLAT)
_BORDER_UV1 = np.column_stack([_UV[_BORDER_FLAT], np.ones(int(_BORDER_FLAT.sum()))])
_ALL_UV1 = np.column_stack([_UV, np.ones(len(_UV))])
_BORDER_PINV = np.linalg.pinv(_BORDER_UV1)


def _blur(gray: np.ndarray, sigma: float) -> np.ndarray:
    """Gaussian blur with a +-2σ kernel (OpenCV's default is +-3σ: 5x5 for σ=0.5, where the
    outer taps weigh < 0.1 %; 3x3 gives the same 8-bit image, faster)."""
    if sigma <= 0:
        return gray
    k = 2 * int(np.ceil(2 * sigma)) + 1
    return cv2.GaussianBlur(gray, (k, k), sigma)


def _close_gaps(edges: np.ndarray) -> np.ndarray:
    """Bridge 1-2 px breaks in Canny curves by growing only the curve *ends*.

    At full resolution a 3x3 dilation of all edges would merge a small tag's outline with the
    inner edge of its 2-cell border; dilating just the end points (edge pixels with one
    8-neighbour) closes the loop where non-maximum suppression broke it, and touches little else.
    """
    e1 = cv2.threshold(edges, 0, 1, cv2.THRESH_BINARY)[1]
    nb = cv2.boxFilter(e1, cv2.CV_8U, (3, 3), normalize=False, borderType=cv2.BORDER_CONSTANT)
    ends = cv2.bitwise_and(cv2.compare(nb, 2, cv2.CMP_EQ), edges)  # itself + one neighbour
    return cv2.bitwise_or(edges, cv2.dilate(ends, _KERNEL))


def _merged_boxes(boxes: list, w: int, h: int) -> list[tuple[int, int, int, int]]:
    """The bounding boxes (x0, y0, x1, y1) of the union of ``boxes`` in a ``w`` x ``h`` frame,
    one per connected region of it: at most as many as given, and each pixel of the union in
    one of them (two of them can still overlap where a region is not a rectangle)."""
    if len(boxes) <= 1:
        return list(boxes)
    mask = np.zeros((h, w), np.uint8)
    for x0, y0, x1, y1 in boxes:
        mask[y0:y1, x0:x1] = 255
    regions, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
    out = []
    for r in regions:
        x, y, bw, bh = cv2.boundingRect(r)
        out.append((x, y, x + bw, y + bh))
    return out


def _dark_inside(img: np.ndarray, contours: list, p: RCTagParams) -> np.ndarray:
    """Per closed contour: is the image darker just inside it than just outside it?

    Each contour point (every k-th of long ones) is moved ``_DARK_STEP`` px towards and away
    from the contour's mean point; the inside samples' mean must be at least
    ``_DARK_FRACTION * min_contrast`` below the outside samples' mean.  One compiled batch
    (codec.detector_kernels.dark_inside) over all contours instead of a Douglas-Peucker per
    light hole.
    """
    from codec.detector_kernels import dark_inside

    counts = np.array([len(c) for c in contours], dtype=np.int64)
    pts = np.concatenate(contours).reshape(-1, 2)
    return dark_inside(img, pts, counts, _DARK_STEP, _DARK_FRACTION * p.min_contrast)


def _dark_blob(img: np.ndarray, loop: np.ndarray) -> np.ndarray | None:
    """The outline (full-image coordinates) of the largest region darker than Otsu's
    threshold of the pixels inside the closed contour ``loop``, or None."""
    x, y, w, h = cv2.boundingRect(loop)
    if w < 3 or h < 3:
        return None
    sub = img[y : y + h, x : x + w]
    mask = np.zeros((h, w), np.uint8)
    cv2.drawContours(mask, [loop - np.array([x, y], loop.dtype)], -1, 255, -1)
    inside = sub[mask > 0]
    if inside.size < 9 or int(inside.max()) - int(inside.min()) < 1:
        return None
    t, _ = cv2.threshold(inside.reshape(-1, 1), 0, 255, cv2.THRESH_BINARY + cv2.THRESH_OTSU)
    # <= t: Otsu's t is the top of the dark class (with two grey levels it *is* the dark
    # level, and < t found nothing on a clean two-level tag)
    dark = cv2.bitwise_and(cv2.compare(sub, t, cv2.CMP_LE), mask)
    blobs, _ = cv2.findContours(dark, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    if not blobs:
        return None
    return max(blobs, key=cv2.contourArea) + np.array([x, y], np.int32)


def _drop_minor_vertices(approx: np.ndarray, max_loss: float = 0.04) -> np.ndarray:
    """Remove vertices that cut a corner (blur clips acute corners into a short 5th side).

    Repeatedly drops the vertex whose triangle with its neighbours is smallest, while the
    polygon's area changes by less than ``max_loss`` overall.  On Python floats: 5-6 points,
    where numpy calls cost more than the arithmetic.
    """
    pts = [(float(x), float(y)) for x, y in approx.reshape(-1, 2).tolist()]
    area0 = _poly_area(pts)
    if area0 <= 0:
        return approx
    while len(pts) > 4:
        n = len(pts)
        tri = []
        for k in range(n):
            (px, py), (nx, ny) = pts[k - 1], pts[(k + 1) % n]
            ux, uy, vx, vy = pts[k][0] - px, pts[k][1] - py, nx - px, ny - py
            tri.append(0.5 * abs(ux * vy - uy * vx))
        k = tri.index(min(tri))
        cand = pts[:k] + pts[k + 1 :]
        if abs(_poly_area(cand) - area0) > max_loss * area0:
            break
        pts = cand
    return np.round(np.array(pts)).astype(np.int32).reshape(-1, 1, 2)


def _poly_area(pts: list[tuple[float, float]]) -> float:
    """Unsigned shoelace area of a polygon given as Python (x, y) pairs."""
    a = 0.0
    for k in range(len(pts)):
        (x0, y0), (x1, y1) = pts[k - 1], pts[k]
        a += x0 * y1 - x1 * y0
    return abs(a) / 2.0


# Quads whose smallest cell is below this many px get a sharpened re-read when the plain reads
# fail; the Laplacian weight (per axis) of that read.  0.1-0.5 all read the office set's 24 px
# 60 deg tag; 0.25 is in the middle.
_SHARPEN_BELOW_PX = 2.5
_SHARPEN = 0.25


def _min_cell_px(quads: np.ndarray) -> np.ndarray:
    """The shortest side of each quad (N, 4, 2), in cells of the 10x10 grid (px per cell)."""
    d = quads - np.roll(quads, 1, axis=1)
    return np.sqrt((d * d).sum(axis=2)).min(axis=1) / CELLS


def _sharpen_grid(vals: np.ndarray, weight: float) -> np.ndarray:
    """Cell samples (N, 100) with ``weight`` times a discrete Laplacian of the 10x10 grid
    added (edge cells use their own value for the missing neighbour): undoes some of the blur
    that mixes 1-2 px cells with their neighbours."""
    v = vals.reshape(-1, CELLS, CELLS).astype(np.float64)
    pad = np.pad(v, ((0, 0), (1, 1), (1, 1)), mode="edge")
    lap = 4 * v - pad[:, 1:-1, :-2] - pad[:, 1:-1, 2:] - pad[:, :-2, 1:-1] - pad[:, 2:, 1:-1]
    return (v + weight * lap).reshape(len(vals), -1)


class StageClock:
    """Thread CPU time per pipeline stage (ms, summed over frames), for ``rctag bench``'s
    stage profile.  Off by default (:data:`_NO_CLOCK`): a lap then costs one method call."""

    def __init__(self) -> None:
        self.ms: dict[str, float] = {}
        self.frames = 0
        self._t = time.thread_time()

    def start(self) -> None:
        self.frames += 1
        self._t = time.thread_time()

    def lap(self, stage: str) -> None:
        t = time.thread_time()
        self.ms[stage] = self.ms.get(stage, 0.0) + (t - self._t) * 1e3
        self._t = t


class _NoClock:
    def start(self) -> None:
        pass

    def lap(self, stage: str) -> None:
        pass


_NO_CLOCK = _NoClock()


MAX_CANDIDATES = 8192  # quads per image that go on to sampling; 400 tiled tags make 400


class TooManyCandidates(RuntimeError):
    """More candidate quads in one image than the detector reads (``MAX_CANDIDATES``)."""


class RCTagDetector:
    def __init__(self, params: RCTagParams) -> None:
        self.p = self.params = params
        self.clock: StageClock | None = None  # set by ``rctag bench`` to profile the stages

    # -- stage 1-3: candidate quads -------------------------------------------------------
    def candidates(
        self, blurred: np.ndarray, clock: StageClock | _NoClock = _NO_CLOCK
    ) -> tuple[np.ndarray, np.ndarray]:
        """Candidate quads (N, 4, 2) clockwise in full-resolution pixels, and their scales."""
        p = self.p
        raw = []
        full_h, full_w = blurred.shape
        min_peri = 4.0 * np.sqrt(max(p.min_area, 1.0))  # area <= (perimeter / 4)² for a quad
        levels = self._pyramid(blurred, clock)
        # coarse_first: the coarse levels first; full resolution only round their candidates
        # (a frame so small that no coarse level is left is searched whole)
        rois: list | None = [] if p.coarse_first and min(levels) < 1.0 else None
        for s in sorted(levels) if rois is not None else list(levels):
            img = levels[s]
            n_raw = len(raw)
            if s == 1.0 and rois is not None:
                edges = self._roi_edges(img, rois)
                clock.lap("roi edges x1")
            else:
                edges = self._canny(img)
                clock.lap(f"canny x{s:g}")
                edges = self._closed(edges, s)
                clock.lap(f"gap closing x{s:g}")
            contours, hier = cv2.findContours(edges, cv2.RETR_CCOMP, cv2.CHAIN_APPROX_NONE)
            clock.lap(f"contours x{s:g}")
            if not contours:
                continue
            # Only the *hole* side of closed edge loops: a tag's outline is a closed Canny loop,
            # while most texture edges are open curves, which have no hole.  This also drops
            # the duplicate outer side of each loop.  Then a cheap size test: a closed contour
            # of N 8-connected points is at most N * sqrt(2) long, and area <= (perimeter/4)².
            # Below scale 1 only tags larger than the minimum are sought (coarse_area_factor):
            # the full-resolution pass finds the small ones, and the coarse passes are there
            # for large blurred tags whose edges are too soft at full resolution.
            grow = p.coarse_area_factor if s < 1.0 and not p.coarse_first else 1.0
            lim = min_peri * s * np.sqrt(grow) / np.sqrt(2.0)
            lens = np.array(list(map(len, contours)))
            sel = np.flatnonzero((hier[0, :, 3] >= 0) & (lens >= lim))
            # Area and compactness before any Douglas-Peucker: a closed 8-connected contour of
            # N points round a square encloses N²/16 (axis-aligned) to N²/8 (45°), ~N²/40 seen
            # 75° off axis; text strokes, cracks and slivers far less.  Keep area >= N²/50.
            # (cv2.contourArea per contour measured faster than one vectorised shoelace over
            # all of them: the big contours dominate and C wins on them.)
            min_a = p.min_area * s * s * grow
            sel = sel.tolist()  # Python ints: numpy scalar arithmetic is slow in these loops
            parents = hier[0, :, 3].tolist()
            areas = [abs(cv2.contourArea(contours[i])) for i in sel]
            floor = [len(contours[i]) ** 2 / 50.0 for i in sel]
            compact = [i for i, a, f in zip(sel, areas, floor) if a >= min_a and a >= f]
            outer_only = (
                [i for i, a, f in zip(sel, areas, floor) if min_a <= a < f]
                if p.outer_fallback
                else []
            )
            sel = compact
            # Loops broken by a 1-2 px gap have no hole: their outer contour runs round both
            # sides of the curve.  Their convex hull still gives the quad (sides fitted later to
            # the curve points near each hull side).
            open_sel = np.flatnonzero((hier[0, :, 3] < 0) & (hier[0, :, 2] < 0) & (lens >= 2 * lim))
            if not p.open_loops:
                open_sel = open_sel[:0]
            for i in open_sel:
                approx = self._hull_quad(contours[i], s)
                if approx is not None:
                    raw.append((contours[i], approx, s, _OPEN))
            tried: set[int] = set()  # outer sides already tried (a loop can have many holes)
            # Border darkness before any Douglas-Peucker, for all holes and their loops in one
            # batch: a tag's outline has its black border on the inside.  Window panes, white
            # posters and most letter holes are light inside (office set: ~4 in 5 of its ~50
            # compact holes per frame).
            if p.dark_gate and sel:
                need = sorted(set(sel) | {parents[i] for i in sel + outer_only})
                dark = dict(zip(need, _dark_inside(img, [contours[i] for i in need], p)))
            else:
                dark = None
            for i in sel:
                c = contours[i]
                approx = self._quad_of(c, s) if dark is None or dark[i] else None
                parent = parents[i]
                if approx is None and p.outer_fallback and parent not in tried:
                    # The hole of a small tag's outline can merge with the inner border edge;
                    # the loop's outer side (same edge pixels, other side) may still be a quad.
                    tried.add(parent)
                    c = contours[parent]
                    if dark is None or dark[parent]:
                        approx = self._outer_quad(contours[parent], s)
                if approx is not None:
                    raw.append((c, approx, s, _CLOSED))
            for i in outer_only:  # the hole is not even compact: only the outer side can be
                parent = parents[i]
                if parent in tried or (dark is not None and not dark[parent]):
                    continue
                tried.add(parent)
                approx = self._outer_quad(contours[parent], s)
                if approx is not None:
                    raw.append((contours[parent], approx, s, _CLOSED))
            if p.outer_fallback and not self._dilated(s):
                # A small steep tag's outline can enclose only holes below the minimum area
                # (data edges cut its inside into pieces): no hole was tried above, but the
                # loop's outer side may be the quad (24 px tags at 60 deg on the photo sets).
                # (area >= N²/50 and <= _SMALL_LOOP_AREA bound the length N of such a loop)
                loops = np.flatnonzero(
                    (hier[0, :, 3] < 0)
                    & (hier[0, :, 2] >= 0)
                    & (lens >= lim)
                    & (lens <= _SMALL_LOOP_MAX_LEN * s)
                ).tolist()
                seen = {parents[i] for i in sel} | {parents[i] for i in outer_only}
                for i in loops:
                    if i in seen:  # it has a hole of the minimum area: tried above
                        continue
                    c = contours[i]
                    a = abs(cv2.contourArea(c))
                    if a < min_a or a < len(c) ** 2 / 50.0 or a > _SMALL_LOOP_AREA * s * s:
                        continue
                    approx = self._quad_of(c, s)
                    if approx is not None:
                        raw.append((c, approx, s, _CLOSED))
                if p.light_ring:
                    compact_parents = {parents[i] for i in sel}
                    rings = [i for i in loops if i not in compact_parents]
                    raw += self._light_ring_quads(img, contours, rings, dark, min_a, s, p)
            if rois is not None and s < 1.0:
                rois += [self._roi(r[1], r[2], full_w, full_h) for r in raw[n_raw:]]
            clock.lap(f"quad screen x{s:g}")
        if not raw:
            return np.empty((0, 4, 2)), np.empty(0)
        # Cheap gate on the rough Douglas-Peucker corners, vectorised over all candidates: just
        # inside each corner (in the black border) must be darker than just outside it (in the
        # white quiet zone).  Only the survivors get the more costly side fitting.
        dp = np.array([(r[1] + 0.5) / r[2] - 0.5 for r in raw], dtype=np.float64)
        cen = dp.mean(axis=1, keepdims=True)
        inside = self._sample(blurred, dp + 0.2 * (cen - dp))
        outside = self._sample(blurred, dp - 0.1 * (cen - dp))
        gate = (outside - inside).mean(axis=1) >= 0.5 * p.min_contrast
        clock.lap("corner gate")
        quads, scales = [], []
        for (c, ap, s, kind), ok in zip(raw, gate):
            if not ok:
                continue
            off = HOLE_OFFSET if self._dilated(s) else HOLE_OFFSET_UNDILATED
            if kind == _BLOB:
                q = _fit_quad_near(c.reshape(-1, 2), ap, _BLOB_OFFSET)
            elif kind == _OPEN:
                q = _fit_quad_near(c.reshape(-1, 2), ap, 0.5 if self._dilated(s) else 0.0)
            else:
                q = _fit_quad(c.reshape(-1, 2), ap, off)
            if q is None:
                continue
            q = (q + 0.5) / s - 0.5
            # The whole tag must be in view (also keeps cornerSubPix inside the image).
            if q.min() < 1 or (q[:, 0] > full_w - 2).any() or (q[:, 1] > full_h - 2).any():
                continue
            # Clockwise in image coordinates (y down): the view of the tag's front face.
            e1, e2 = q[1] - q[0], q[2] - q[1]
            if e1[0] * e2[1] - e1[1] * e2[0] < 0:
                q = q[::-1]
            quads.append(q)
            scales.append(s)
        clock.lap("quad fit")
        if not quads:
            return np.empty((0, 4, 2)), np.empty(0)
        return np.array(quads), np.array(scales)

    def _dilated(self, s: float) -> bool:
        """Are the level's edges 3x3-dilated (else their curve ends are bridged)?  Below
        ``dilate_below``, except with ``coarse_first``: the coarse levels are then the primary
        search, and undilated they found far more tags (seed 11 frames, 48 px: 0.98 of them
        against 0.36 dilated; dilation merges a tag's outline with its border's inner edge)."""
        return s < self.p.dilate_below and not self.p.coarse_first

    def _closed(self, edges: np.ndarray, s: float) -> np.ndarray:
        """The level's Canny edges with their corner gaps closed.  Canny loops often break at
        corners (non-maximum suppression): a 3x3 dilation (:meth:`_dilated` levels) or bridging
        the curve ends (:func:`_close_gaps`, ``close_full_res``) closes such 1-2 px gaps, so a
        tag outline becomes a closed loop with a hole."""
        if self._dilated(s):
            return cv2.dilate(edges, _KERNEL)
        return _close_gaps(edges) if self.p.close_full_res else edges

    def _pyramid(self, blurred: np.ndarray, clock: StageClock | _NoClock) -> dict:
        """The searched levels, scale -> image, in ``scales`` order; levels under 16 px are
        left out.  Each is down-sampled from the previous (larger) one: the same result for
        halvings, and a quarter of the work for the 1/4 level."""
        levels = {}
        prev, prev_s = blurred, 1.0
        for s in self.p.scales:
            if s == 1.0:
                levels[s] = blurred
                continue
            src, f = (prev, s / prev_s) if s < prev_s else (blurred, s)
            img = cv2.resize(src, None, fx=f, fy=f, interpolation=cv2.INTER_AREA)
            prev, prev_s = img, s
            clock.lap("pyramid")
            if min(img.shape) >= 16:
                levels[s] = img
        return levels

    def _canny(self, img: np.ndarray, dense_retry: bool = True) -> np.ndarray:
        """cv2.Canny with the hysteresis thresholds raised on dense texture (``dense_retry``).

        cv2.Canny on the image (its own fused 3x3 Sobel): ~10 % less thread time than our own
        cv2.Sobel pair fed to Canny(dx, dy), and the retry below is rare.  Dense texture (grass,
        gravel) makes findContours and the contour loop slow; a printed tag's outline is far
        stronger than such texture, so the thresholds go up there (at most two more passes).
        """
        p = self.p
        edges = cv2.Canny(img, p.canny_low, p.canny_high, L2gradient=True)
        k = 1.0
        while (
            dense_retry
            and p.max_edge_density
            and k < 3
            and cv2.countNonZero(edges) > p.max_edge_density * edges.size
        ):
            k *= p.edge_density_step
            edges = cv2.Canny(img, p.canny_low * k, p.canny_high * k, L2gradient=True)
        return edges

    def _roi(self, approx: np.ndarray, s: float, w: int, h: int) -> tuple[int, int, int, int]:
        """The full-resolution box (x0, y0, x1, y1) searched round a coarse candidate."""
        q = (approx.reshape(-1, 2) + 0.5) / s - 0.5
        (x0, y0), (x1, y1) = q.min(axis=0), q.max(axis=0)
        m = self.p.roi_margin * max(x1 - x0, y1 - y0) + 4.0
        return (
            max(0, int(x0 - m)),
            max(0, int(y0 - m)),
            min(w, int(np.ceil(x1 + m)) + 1),
            min(h, int(np.ceil(y1 + m)) + 1),
        )

    def _roi_edges(self, img: np.ndarray, rois: list) -> np.ndarray:
        """Full-resolution edges inside the boxes only (zero elsewhere).

        Overlapping boxes are merged first (the bounding boxes of their union), so a loop's
        hole and outer side, or a tag found at two levels, cost one crop; when the merged boxes
        cover over half the frame, the whole frame is searched as without ``coarse_first``
        (the crops would cost more).  Each crop gets Canny and gap closing with a margin of
        ``_ROI_PAD`` px that is then cut off: Sobel at a crop's rim sees a replicated border,
        not the image, and finds edges there that the whole frame does not have.
        """
        h, w = img.shape
        boxes = _merged_boxes(rois, w, h)
        if sum((x1 - x0) * (y1 - y0) for x0, y0, x1, y1 in boxes) > 0.5 * w * h:
            return self._closed(self._canny(img), 1.0)
        edges = np.zeros_like(img)
        for x0, y0, x1, y1 in boxes:
            if x1 - x0 < 8 or y1 - y0 < 8:
                continue
            a0, b0 = max(0, x0 - _ROI_PAD), max(0, y0 - _ROI_PAD)
            a1, b1 = min(w, x1 + _ROI_PAD), min(h, y1 + _ROI_PAD)
            # no density retry: a box round a tag is dense with the tag's own cell edges
            e = self._closed(self._canny(img[b0:b1, a0:a1], dense_retry=False), 1.0)
            view = edges[y0:y1, x0:x1]
            cv2.bitwise_or(view, e[y0 - b0 : y1 - b0, x0 - a0 : x1 - a0], dst=view)
        return edges

    def _light_ring_quads(
        self,
        img: np.ndarray,
        contours,
        rings: list[int],
        dark: dict | None,
        min_a: float,
        s: float,
        p,
    ) -> list:
        """Candidates from small loops that are light just inside (``p.light_ring``).

        On a background darker than the quiet zone, Canny may keep only the quiet zone's outer
        edge: the white rim of a small steep tag is 1-2 px wide, and non-maximum suppression
        leaves one of its two edges.  The loop is then light inside, so the darkness gate
        rightly refuses its outer side (it is the quiet zone, not the tag), and its holes are
        the black inside cut up by data edges, none of them compact.  The tag's border is the
        dark blob inside the loop: Otsu's threshold over the loop's own pixels, the largest
        dark component, its convex hull's quad.  Only loops with no compact hole get here, so
        a tag whose border edge was found is not searched twice.
        """
        rings = [
            i
            for i in rings
            if min_a <= (a := abs(cv2.contourArea(contours[i]))) <= _SMALL_LOOP_AREA * s * s
            and a >= len(contours[i]) ** 2 / 50.0
        ]
        if not rings:
            return []
        # the darkness gate's verdicts where it has them, one batch for the loops it has not seen
        known = dark or {}
        unseen = [i for i in rings if i not in known]
        if unseen:
            known = {
                **known,
                **dict(zip(unseen, _dark_inside(img, [contours[i] for i in unseen], p))),
            }
        out = []
        for i in rings:
            if known[i]:
                continue
            blob = _dark_blob(img, contours[i])
            if blob is None or abs(cv2.contourArea(blob)) < min_a * _BLOB_MIN_AREA_FRACTION:
                continue
            approx = self._hull_quad(blob, s)
            if approx is not None:  # in the level's pixels, like every candidate of scale s
                out.append((blob, approx, s, _BLOB))
        return out

    def _hull_quad(self, c: np.ndarray, s: float) -> np.ndarray | None:
        """4 Douglas-Peucker vertices of the convex hull of ``c``, or None."""
        p = self.p
        hull = cv2.convexHull(c)
        approx = cv2.approxPolyDP(hull, p.approx_eps * cv2.arcLength(hull, True), True)
        if len(approx) in (5, 6):
            approx = _drop_minor_vertices(approx)
        if len(approx) != 4 or abs(cv2.contourArea(approx)) < p.min_area * s * s:
            return None
        return approx.reshape(4, 2)

    def _outer_quad(self, c: np.ndarray, s: float) -> np.ndarray | None:
        """:meth:`_quad_of` for the outer side of a loop, if it is compact enough to be one."""
        return self._quad_of(c, s) if abs(cv2.contourArea(c)) >= len(c) ** 2 / 50.0 else None

    def _quad_of(self, c: np.ndarray, s: float) -> np.ndarray | None:
        """The 4 Douglas-Peucker vertices of a convex quad contour, or None."""
        p = self.p
        if len(c) > 2 * _DP_POINTS:
            # Douglas-Peucker on every k-th point of a long contour: the vertices are still
            # contour points, the sides are fitted to all points later, and posters or windows
            # (thousands of points) no longer dominate the frame.
            c = np.ascontiguousarray(c[:: len(c) // _DP_POINTS])
        peri = cv2.arcLength(c, True)
        approx = cv2.approxPolyDP(c, p.approx_eps * peri, True)
        # A tolerance relative to the perimeter collapses a quad seen steeply edge-on
        # (long and thin) to 2-3 vertices: retry finer before giving up.
        eps = p.approx_eps
        while len(approx) < 4 and eps > p.approx_eps / 5:
            eps /= 2
            approx = cv2.approxPolyDP(c, eps * peri, True)
        # cheap C tests first: most texture holes fail here
        if not 4 <= len(approx) <= 6 or abs(cv2.contourArea(approx)) < p.min_area * s * s:
            return None
        if not cv2.isContourConvex(approx):
            return None
        if len(approx) > 4:
            approx = _drop_minor_vertices(approx)
            if len(approx) != 4:
                return None
        return approx.reshape(4, 2)

    # -- stage 5-6: sampling and thresholds ---------------------------------------------
    def _sample(self, img: np.ndarray, pts: np.ndarray) -> np.ndarray:
        """Bilinear samples of ``img`` at (N, M, 2) points -> (N, M) float32."""
        n, m = pts.shape[:2]
        # One map row per quad: cv2.remap needs both map dimensions below 32767 (a single
        # (1, n*m) row failed beyond 327 candidates of 100 samples).
        flat = pts.astype(np.float32)
        parts = [flat] if n < 30000 else np.array_split(flat, -(-n // 30000))
        vals = np.concatenate(
            [
                cv2.remap(
                    img, f[..., 0], f[..., 1], cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE
                )
                for f in parts
            ]
        )
        return vals.reshape(n, m).astype(np.float32)

    def _local_mean(self, integ: np.ndarray, pts: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
        h, w = shape
        win = max(3, int(round(self.p.t_w * min(h, w))) | 1)
        r = win // 2
        x = np.clip(np.rint(pts[..., 0]).astype(np.int64), 0, w - 1)
        y = np.clip(np.rint(pts[..., 1]).astype(np.int64), 0, h - 1)
        xa, xb = np.clip(x - r, 0, w), np.clip(x + r + 1, 0, w)
        ya, yb = np.clip(y - r, 0, h), np.clip(y + r + 1, 0, h)
        s = integ[yb, xb] - integ[ya, xb] - integ[yb, xa] + integ[ya, xa]
        return (s / ((xb - xa) * (yb - ya))).astype(np.float32)

    def _precheck(self, vals: np.ndarray) -> np.ndarray:
        """Cheap rejection: border mean clearly below the brightest data cells, and the
        darkest quarter of data no darker than ... (only contrast here; the full border test
        uses the adaptive threshold after refinement)."""
        border = vals[:, _BORDER_FLAT]
        data = vals[:, _DATA_FLAT]
        bmax = np.partition(border, 57, axis=1)[:, 57]  # ~90th percentile of the 64 cells
        dmax = data.max(axis=1)
        return (dmax - border.mean(axis=1) >= self.p.min_contrast) & (dmax > bmax)

    # -- the whole pipeline ----------------------------------------------------------------
    def detect(self, gray: np.ndarray) -> list:

        p = self.p
        clock = self.clock or _NO_CLOCK
        clock.start()
        blurred = _blur(gray, p.sigma)
        clock.lap("blur")
        quads, scales = self.candidates(blurred, clock)
        if len(quads) == 0:
            return []
        if len(quads) > MAX_CANDIDATES:
            # an image tiled with thousands of tags (or a hostile one): sampling, refining and
            # decoding each would take minutes; refused, so a command goes on with other files
            raise TooManyCandidates(f"{len(quads)} tag candidates (at most {MAX_CANDIDATES})")
        H = square_to_quads(quads)
        vals = self._sample(blurred, _project(H, _UV))
        keep = self._precheck(vals)
        quads, scales, H = quads[keep], scales[keep], H[keep]
        clock.lap("homography + precheck")
        if len(quads) == 0:
            return []
        # Sub-pixel refinement only where it helps: quads from the down-sampled scales.  At
        # scale 1 the fitted sides are already ~0.2-0.4 px accurate and cornerSubPix, whose
        # window must stay under a cell on small tags, measured worse (tests/codec).
        coarse = scales < 1.0
        if p.subpix and coarse.any():
            quads[coarse] = self._refine(gray, quads[coarse])
            H = square_to_quads(quads)
            clock.lap("cornerSubPix")
        if p.edge_refine:
            # Sub-pixel edge lines before the cells are read, not only for the final corners:
            # on small steep tags (cells ~1.2 px wide) the contour corners' ~0.4 px error was
            # enough to misread cells (office set, 24 px at 60°).  One vectorised batch, so it
            # costs about the same for all candidates as for the accepted ones.
            quads = refine_corners(gray, quads)
            H = square_to_quads(quads)
            clock.lap("edge refine")
        pts = _project(H, _UV)

        def read(img, which, sharpen=0.0):
            """Read the quads ``which`` (indices) from ``img``: (decoded mask, detections)."""
            return self._read_cells(
                img, blurred, gray.shape, pts[which], H[which], quads[which], scales[which],
                clock, sharpen=sharpen,
            )  # fmt: skip

        first = blurred if p.sample_blurred else gray
        found, dets = read(first, np.arange(len(quads)))
        if p.sample_fallback and not found.all():
            # Raw pixels are sharper on tiny cells, blurred ones less noisy under JPEG and
            # sensor noise: a quad that fails one way is read again the other way.
            rest = np.flatnonzero(~found)
            found_rest, more = read(gray if p.sample_blurred else blurred, rest)
            found[rest] = found_rest
            dets += more
        small = ~found & (_min_cell_px(quads) < _SHARPEN_BELOW_PX)
        if p.sharpen_small_cells and small.any():
            # Cells ~1-2 px wide (small tags seen steeply): the optics and the sampling blur
            # every cell into its neighbours, so a lone black cell between white ones reads
            # white (office set, 24 px at 60 deg: 3 such cells).  Such quads are read once more
            # from the raw image with the cell grid sharpened (a discrete Laplacian).
            dets += read(gray, np.flatnonzero(small), sharpen=_SHARPEN)[1]
        out = _merge(dets)
        clock.lap("merge")
        return out

    def _read_cells(
        self, img, blurred, shape, pts, H, quads, scales, clock=_NO_CLOCK, sharpen=0.0
    ) -> tuple[np.ndarray, list]:
        """Sample, threshold, check and decode every quad; (decoded mask, detections)."""
        from codec.detection_record import Detection

        p = self.p
        if p.cell_samples > 1:
            # mean of 5 samples per cell (centre and +-0.2 cell diagonally)
            sub = _project(H, _UV_SUB).reshape(len(H), -1, 2)
            vals = (
                self._sample(img, pts)
                + self._sample(img, sub).reshape(len(H), len(_UV), 4).sum(axis=2)
            ) / 5.0
        else:
            vals = self._sample(img, pts)
        clock.lap("cell sampling")
        quality_vals = vals
        if sharpen:
            vals = _sharpen_grid(vals, sharpen)
        if p.threshold == "image":
            integ = cv2.integral(blurred, sdepth=cv2.CV_64F)
            thr = self._local_mean(integ, pts, shape) - p.t_c
            bits = vals > thr
        else:
            from codec.detector_kernels import tag_threshold

            bits, _ = tag_threshold(vals, _BORDER_IDX, _BORDER_PINV, _ALL_UV1, float(p.t_c), 4)
        clock.lap("threshold")
        found = np.zeros(len(quads), bool)
        dets = []
        for i in range(len(quads)):
            if int(bits[i, _BORDER_FLAT].sum()) > p.max_border_errors:
                continue
            white = quality_vals[i, _DATA_FLAT][bits[i, _DATA_FLAT]]
            if white.size == 0:
                continue
            quality = float(white.mean() - quality_vals[i, _BORDER_FLAT].mean())
            if quality < p.min_contrast:
                continue
            res = self._decode(bits[i].reshape(CELLS, CELLS)[BORDER:-BORDER, BORDER:-BORDER])
            if res is None:
                continue
            tag_id, k, ncorr = res
            corners = np.roll(quads[i], -k, axis=0).astype(np.float32)
            dets.append(Detection(tag_id, "rctag", corners, ncorr, quality, float(scales[i])))
            found[i] = True
        clock.lap("border check + RS decode")
        return found, dets

    def _refine(self, gray: np.ndarray, quads: np.ndarray) -> np.ndarray:
        # Window ~ a third of a cell, clipped to 1..5 px: larger windows would reach the
        # neighbouring data cells' edges on small tags and pull the corner off.
        d1, d2 = quads[:, 2] - quads[:, 0], quads[:, 3] - quads[:, 1]
        side = np.sqrt(np.abs(d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]) / 2)
        out = quads.copy()
        crit = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 10, 0.05)
        wins = np.clip(np.rint(side / CELLS / 3), 1, 5).astype(int)
        for w in np.unique(wins):
            sel = wins == w
            pts = quads[sel].reshape(-1, 1, 2).astype(np.float32)
            cv2.cornerSubPix(gray, pts, (int(w), int(w)), (-1, -1), crit)
            ref = pts.reshape(-1, 4, 2).astype(np.float64)
            # A refinement that moved a corner by more than a cell is a failure: keep the raw one.
            moved = np.linalg.norm(ref - quads[sel], axis=2).max(axis=1) > side[sel] / CELLS
            ref[moved] = quads[sel][moved]
            out[sel] = ref
        return out

    def _decode(self, data_bits: np.ndarray) -> tuple[int, int, int] | None:
        """Try the 4 rotations; return (id, k, corrected bytes) or None.

        ``k`` is the number of clockwise quarter turns that took the tag to the observed grid,
        so the tag's top-left corner is quad corner ``k``.
        """
        # the word read after undoing k clockwise turns, for k = 0..3, in one product
        words = (data_bits.reshape(-1)[_ROT_IDX].astype(np.int64) @ _POW2).tolist()
        # An exact codeword needs no Reed-Solomon: valid codes are > 4 bits from every other
        # code and rotation, so no other rotation can also read without corrections.
        exact = _exact_words()
        for k, word in enumerate(words):
            tag_id = exact.get(word)
            if tag_id is not None:
                return tag_id, k, 0
        best = None
        ambiguous = False
        for k, word in enumerate(words):
            cw = word_to_bytes(word)
            try:
                msg, full, errata = _RS.decode(cw)
            except reedsolo.ReedSolomonError:
                continue
            ncorr = len(errata)
            if ncorr > self.p.max_corrected or msg[0] >> 4:
                continue  # too many corrections, or the fix touched the 4 undrawn zero bits
            tag_id = (msg[0] << 8) | msg[1]
            if not is_valid_id(tag_id):
                continue
            if best is None or ncorr < best[2]:
                best, ambiguous = (tag_id, k, ncorr), False
            elif ncorr == best[2] and tag_id != best[0]:
                ambiguous = True
        return None if ambiguous else best


@cache
def _exact_words() -> dict[int, int]:
    """36-bit word -> ID, for every valid ID (the error-free reads)."""
    words = all_words()
    return {int(words[i]): int(i) for i in valid_ids()}


def _merge(dets: list) -> list:
    """One detection per physical tag: same ID and centres closer than 1/4 of the tag side."""
    # fewest corrections first, then the finest scale (its corners are the most accurate)
    dets.sort(key=lambda d: (d.corrected_bytes, -d.scale, -d.quality))
    out: list = []
    for d in dets:
        side = np.linalg.norm(d.corners[1] - d.corners[0])
        if any(
            o.tag_id == d.tag_id and np.linalg.norm(o.center - d.center) < 0.25 * side for o in out
        ):
            continue
        out.append(d)
    return out


def family(profile: str | None = None, strict: bool = False, **params: object) -> RCTagDetector:
    """The ``rctag`` detector family (:data:`codec.detection.DETECTOR_FAMILIES`): a profile of
    :mod:`codec.profiles` with ``params`` overrides."""
    from codec.profiles import make_params

    return RCTagDetector(make_params(profile, strict=strict, **params))
