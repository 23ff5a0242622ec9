"""The detector's per-candidate arithmetic, compiled (numba): corner refinement and the
per-tag cell threshold, and the side fit that turns a candidate contour into a quad.

:func:`profile_points` and :func:`refine_from_profiles` are the arithmetic of
:func:`codec.corner_refine.refine_corners`.  As numpy it was ~70 array operations on
(N, 4, 24, 25) profiles; with the few candidates of a frame (N = 1-3) each operation is mostly
call overhead, and the step measured ~1 ms of thread time per frame on this project's 2-core
machine.  Compiled loops do the same arithmetic (same formulas, same order of the fits) in
microseconds, and without the GIL, so the detector threads of several cameras overlap here
too.  The profiles are still sampled by one ``cv2.remap`` (its bilinear weights are what the
corners were measured with).

:func:`tag_threshold` is :mod:`codec.rctag_detector`'s ``threshold="tag"`` (light plane divided
out, then a two-cluster split per tag), ~20 numpy calls per read before.

:func:`fit_quad` is :func:`codec.rctag_detector._fit_quad`: four ``cv2.fitLine`` calls and the
corner geometry on Python floats measured ~36 µs per candidate, the kernel ~6 µs.

Loaded lazily by the detector: importing numba costs ~0.8 s of CPU, which only commands that
detect tags pay.
"""

from __future__ import annotations

import math

import numpy as np

from plumbing.kernel_cache import njit


@njit(cache=True, nogil=True)
def _fit_line(ex, ey, w):  # pragma: no cover - compiled
    """Weighted total-least-squares line ``nx x + ny y = c`` through the points (ex, ey): the
    normal of the direction of largest weighted spread, through the weighted mean."""
    sw = 0.0
    mx = 0.0
    my = 0.0
    for a in range(ex.shape[0]):
        sw += w[a]
        mx += w[a] * ex[a]
        my += w[a] * ey[a]
    sw = max(sw, 1e-9)
    mx /= sw
    my /= sw
    sxx = 0.0
    syy = 0.0
    sxy = 0.0
    for a in range(ex.shape[0]):
        dx = ex[a] - mx
        dy = ey[a] - my
        sxx += w[a] * dx * dx
        syy += w[a] * dy * dy
        sxy += w[a] * dx * dy
    theta = 0.5 * math.atan2(2 * sxy, sxx - syy)  # direction of largest spread
    nx = -math.sin(theta)
    ny = math.cos(theta)
    return nx, ny, nx * mx + ny * my


@njit(cache=True, nogil=True)
def refine_from_profiles(
    prof, quads, base, normal, half, cell_across, min_contrast, n_edge
):  # pragma: no cover - compiled
    """Refined corners (N, 4, 2) from profiles (N, 4, A, P) across each side.

    ``base`` (N, 4, A, 2) are the profile centres on the rough sides, ``normal`` (N, 4, 2) the
    outward normals, ``half`` (N, 4) the profiles' half-widths; a quad whose refinement fails a
    check keeps its rough corners (see :func:`codec.corner_refine.refine_corners`).
    """
    n, _, n_along, n_across = prof.shape
    out = quads.copy()
    ex = np.empty(n_along)
    ey = np.empty(n_along)
    ok = np.empty(n_along)
    w = np.empty(n_along)
    lines = np.empty((4, 3))
    for i in range(n):
        enough = True
        for k in range(4):
            h = half[i, k]
            step = 2.0 * h / (n_across - 1)
            for a in range(n_along):
                black = 0.0
                white = 0.0
                for j in range(n_edge):
                    black += prof[i, k, a, j]
                    white += prof[i, k, a, n_across - n_edge + j]
                black /= n_edge
                white /= n_edge
                contrast = white - black
                den = contrast if contrast > 0 else 1.0
                # trapezoid rule over the normalised dark part of the profile
                frac = 0.0
                for j in range(n_across):
                    frac += (white - prof[i, k, a, j]) / den
                frac -= 0.5 * ((white - prof[i, k, a, 0]) / den)
                frac -= 0.5 * ((white - prof[i, k, a, n_across - 1]) / den)
                offset = -h + step * frac
                ok[a] = 1.0 if (contrast >= min_contrast and abs(offset) < h) else 0.0
                ex[a] = base[i, k, a, 0] + offset * normal[i, k, 0]
                ey[a] = base[i, k, a, 1] + offset * normal[i, k, 1]
            nx, ny, c = _fit_line(ex, ey, ok)
            # second fit without crossings more than 2.5 RMS (and 0.3 px) off the first line
            sw = 0.0
            ss = 0.0
            for a in range(n_along):
                r = abs(ex[a] * nx + ey[a] * ny - c)
                w[a] = r  # residual, reused below
                sw += ok[a]
                ss += ok[a] * r * r
            rms = math.sqrt(ss / max(sw, 1.0))
            lim = max(2.5 * rms, 0.3)
            cnt = 0.0
            for a in range(n_along):
                w[a] = ok[a] if w[a] <= lim else 0.0
                cnt += w[a]
            nx, ny, c = _fit_line(ex, ey, w)
            lines[k, 0] = nx
            lines[k, 1] = ny
            lines[k, 2] = c
            if cnt < n_along // 2:
                enough = False
        if not enough:
            continue
        # corner k is where side k-1 meets side k
        q = np.empty((4, 2))
        good = True
        moved = 0.0
        for k in range(4):
            a1, b1, c1 = lines[(k + 3) % 4, 0], lines[(k + 3) % 4, 1], lines[(k + 3) % 4, 2]
            a2, b2, c2 = lines[k, 0], lines[k, 1], lines[k, 2]
            det = a1 * b2 - a2 * b1
            if abs(det) < 1e-6:
                good = False
                break
            q[k, 0] = (c1 * b2 - c2 * b1) / det
            q[k, 1] = (a1 * c2 - a2 * c1) / det
            dx = q[k, 0] - quads[i, k, 0]
            dy = q[k, 1] - quads[i, k, 1]
            moved = max(moved, math.sqrt(dx * dx + dy * dy))
        if not good:
            continue
        cmin = min(cell_across[i, 0], cell_across[i, 1], cell_across[i, 2], cell_across[i, 3])
        # a move of more than half a cell is not a refinement: keep the contour corners
        if moved < 0.5 * cmin + 0.5:
            out[i] = q
    return out


@njit(cache=True, nogil=True)
def profile_points(quads, t_along, s_across, cells):  # pragma: no cover - compiled
    """Sample points of the profiles across each side of clockwise ``quads`` (N, 4, 2).

    Returns ``(points (N*4, A*P, 2) float32, base (N, 4, A, 2), normal (N, 4, 2), half (N, 4),
    cell_across (N, 4))``: side k runs from corner k to corner k+1, ``normal`` points outward
    (clockwise, y down), ``half`` is 1.2 cells measured across the side clipped to 1.5..5 px
    (the border is 2 cells, the quiet zone 2; a blurred step still fits in 1.5 px).
    """
    n = quads.shape[0]
    n_along = t_along.shape[0]
    n_across = s_across.shape[0]
    pts = np.empty((n * 4, n_along * n_across, 2), np.float32)
    base = np.empty((n, 4, n_along, 2))
    normal = np.empty((n, 4, 2))
    half = np.empty((n, 4))
    cell_across = np.empty((n, 4))
    for i in range(n):
        area2 = 0.0
        for k in range(4):
            k1 = (k + 1) % 4
            area2 += quads[i, k, 0] * quads[i, k1, 1] - quads[i, k1, 0] * quads[i, k, 1]
        area = 0.5 * abs(area2)
        for k in range(4):
            k1 = (k + 1) % 4
            dx = quads[i, k1, 0] - quads[i, k, 0]
            dy = quads[i, k1, 1] - quads[i, k, 1]
            length = max(math.sqrt(dx * dx + dy * dy), 1e-9)
            nx, ny = dy / length, -dx / length
            normal[i, k, 0] = nx
            normal[i, k, 1] = ny
            ca = area / length / cells
            cell_across[i, k] = ca
            h = min(max(1.2 * ca, 1.5), 5.0)
            half[i, k] = h
            for a in range(n_along):
                bx = quads[i, k, 0] + t_along[a] * dx
                by = quads[i, k, 1] + t_along[a] * dy
                base[i, k, a, 0] = bx
                base[i, k, a, 1] = by
                for j in range(n_across):
                    o = h * s_across[j]
                    pts[i * 4 + k, a * n_across + j, 0] = bx + o * nx
                    pts[i * 4 + k, a * n_across + j, 1] = by + o * ny
    return pts, base, normal, half, cell_across


@njit(cache=True, nogil=True)
def tag_threshold(vals, border_idx, pinv, uv1, t_c, iters):  # pragma: no cover - compiled
    """``(white bits (N, M), flattened samples (N, M))`` of the per-tag threshold.

    The black border's samples (``border_idx``) fit a light plane ``a + b u + c v`` (``pinv``:
    the (3, B) pseudo-inverse of their ``(u, v, 1)`` rows; ``uv1`` (M, 3) for all samples);
    every sample is divided by it, ``(v + 8) / (max(plane, 0) + 8)``, so black is ~1 and white
    ~paper/ink all over the tag.  Then the midpoint of a two-cluster 1-D k-means (``iters``
    rounds from the midpoint of min and max), minus ``t_c`` / 100, splits white from black.
    """
    n, m = vals.shape
    nb_ = border_idx.shape[0]
    flat = np.empty((n, m))
    bits = np.empty((n, m), np.bool_)
    for i in range(n):
        c0 = 0.0
        c1 = 0.0
        c2 = 0.0
        for j in range(nb_):
            v = vals[i, border_idx[j]]
            c0 += v * pinv[0, j]
            c1 += v * pinv[1, j]
            c2 += v * pinv[2, j]
        lo = np.inf
        hi = -np.inf
        for j in range(m):
            black = c0 * uv1[j, 0] + c1 * uv1[j, 1] + c2 * uv1[j, 2]
            f = (vals[i, j] + 8.0) / (max(black, 0.0) + 8.0)
            flat[i, j] = f
            lo = min(lo, f)
            hi = max(hi, f)
        t = (lo + hi) / 2
        for _ in range(iters):
            sb = 0.0
            cb = 0
            sa = 0.0
            for j in range(m):
                if flat[i, j] <= t:
                    sb += flat[i, j]
                    cb += 1
                else:
                    sa += flat[i, j]
            ca = m - cb
            mb = sb / cb if cb > 0 else lo
            ma = sa / ca if ca > 0 else hi
            t = (mb + ma) / 2
        t -= t_c / 100.0
        for j in range(m):
            bits[i, j] = flat[i, j] > t
    return bits, flat


@njit(cache=True, nogil=True)
def dark_inside(img, pts, counts, step, min_diff):  # pragma: no cover - compiled
    """Per contour (``counts[k]`` consecutive rows of the (P, 2) int32 ``pts``): is ``img``
    darker ``step`` px inside it (towards the contour's mean point) than ``step`` px outside,
    by at least ``min_diff`` gray levels on average?  Long contours use every k-th point
    (~64 points)."""
    h, w = img.shape
    out = np.zeros(counts.shape[0], np.bool_)
    start = 0
    for k in range(counts.shape[0]):
        n = counts[k]
        mx = 0.0
        my = 0.0
        for j in range(start, start + n):
            mx += pts[j, 0]
            my += pts[j, 1]
        mx /= max(n, 1)
        my /= max(n, 1)
        stride = max(1, n // 64)
        s_in = 0.0
        s_out = 0.0
        m = 0
        for j in range(start, start + n, stride):
            x = float(pts[j, 0])
            y = float(pts[j, 1])
            dx = mx - x
            dy = my - y
            norm = math.sqrt(dx * dx + dy * dy)
            if norm < 1e-6:
                continue
            dx *= step / norm
            dy *= step / norm
            xi = min(max(int(round(x + dx)), 0), w - 1)
            yi = min(max(int(round(y + dy)), 0), h - 1)
            xo = min(max(int(round(x - dx)), 0), w - 1)
            yo = min(max(int(round(y - dy)), 0), h - 1)
            s_in += img[yi, xi]
            s_out += img[yo, xo]
            m += 1
        out[k] = m > 0 and (s_out - s_in) >= min_diff * m
        start += n
    return out


@njit(cache=True, nogil=True)
def square_to_quads(quads):  # pragma: no cover - compiled
    """Homographies (N, 3, 3) mapping the unit square (0,0),(1,0),(1,1),(0,1) onto each quad
    (closed form, Heckbert 1989; as codec.rctag_detector.square_to_quads documents)."""
    n = quads.shape[0]
    H = np.empty((n, 3, 3))
    for i in range(n):
        x0, y0 = quads[i, 0, 0], quads[i, 0, 1]
        x1, y1 = quads[i, 1, 0], quads[i, 1, 1]
        x2, y2 = quads[i, 2, 0], quads[i, 2, 1]
        x3, y3 = quads[i, 3, 0], quads[i, 3, 1]
        sx = x0 - x1 + x2 - x3
        sy = y0 - y1 + y2 - y3
        dx1, dx2 = x1 - x2, x3 - x2
        dy1, dy2 = y1 - y2, y3 - y2
        den = dx1 * dy2 - dx2 * dy1
        if abs(den) < 1e-12:
            den = 1e-12
        g = (sx * dy2 - dx2 * sy) / den
        h = (dx1 * sy - sx * dy1) / den
        H[i, 0, 0] = x1 - x0 + g * x1
        H[i, 0, 1] = x3 - x0 + h * x3
        H[i, 0, 2] = x0
        H[i, 1, 0] = y1 - y0 + g * y1
        H[i, 1, 1] = y3 - y0 + h * y3
        H[i, 1, 2] = y0
        H[i, 2, 0] = g
        H[i, 2, 1] = h
        H[i, 2, 2] = 1.0
    return H


@njit(cache=True, nogil=True)
def _side_line(contour, start, count, cx, cy, offset):  # pragma: no cover - compiled
    """Total-least-squares line ``nx x + ny y = c`` through ``count`` contour points from
    index ``start`` on (modulo the contour's length), what ``cv2.fitLine(DIST_L2)`` fits; the
    normal points away from ``(cx, cy)`` and the line is pushed ``offset`` px along it."""
    n = contour.shape[0]
    mx = 0.0
    my = 0.0
    for j in range(start, start + count):
        mx += contour[j % n, 0]
        my += contour[j % n, 1]
    mx /= count
    my /= count
    sxx = 0.0
    syy = 0.0
    sxy = 0.0
    for j in range(start, start + count):
        dx = contour[j % n, 0] - mx
        dy = contour[j % n, 1] - my
        sxx += dx * dx
        syy += dy * dy
        sxy += dx * dy
    theta = 0.5 * math.atan2(2 * sxy, sxx - syy)  # direction of largest spread
    nx = -math.sin(theta)
    ny = math.cos(theta)
    c = nx * mx + ny * my
    if nx * cx + ny * cy > c:  # make the normal point outward
        nx, ny, c = -nx, -ny, -c
    return nx, ny, c + offset


@njit(cache=True, nogil=True)
def fit_quad(contour, approx, offset):  # pragma: no cover - compiled
    """:func:`codec.rctag_detector._fit_quad` compiled: ``(ok, quad)`` from the (N, 2) int32
    closed ``contour`` and its four Douglas-Peucker vertices ``approx`` (4, 2) int32.

    Each vertex is found on the contour (its first occurrence; ok is False if one is not on
    it), each side's middle 70 % gets a line, neighbouring lines are intersected, and a corner
    far from every vertex (a side that was not straight) rejects the quad."""
    n = contour.shape[0]
    quad = np.zeros((4, 2))
    idx = np.empty(4, np.int64)
    for k in range(4):
        idx[k] = -1
        for j in range(n):
            if contour[j, 0] == approx[k, 0] and contour[j, 1] == approx[k, 1]:
                idx[k] = j
                break
        if idx[k] < 0:
            return False, quad
    idx.sort()
    cx = (approx[0, 0] + approx[1, 0] + approx[2, 0] + approx[3, 0]) / 4.0
    cy = (approx[0, 1] + approx[1, 1] + approx[2, 1] + approx[3, 1]) / 4.0
    lines = np.empty((4, 3))
    for k in range(4):
        a = idx[k]
        m = (idx[(k + 1) % 4] - a) % n
        if m < 3:
            return False, quad
        t = int(m * 0.15) if m >= 10 else 0
        nx, ny, c = _side_line(contour, a + t, m - 2 * t, cx, cy, offset)
        lines[k, 0], lines[k, 1], lines[k, 2] = nx, ny, c
    for k in range(4):  # corner k where line k-1 meets line k
        a1, b1, c1 = lines[k - 1, 0], lines[k - 1, 1], lines[k - 1, 2]
        a2, b2, c2 = lines[k, 0], lines[k, 1], lines[k, 2]
        det = a1 * b2 - a2 * b1
        if abs(det) < 1e-6:
            return False, quad
        quad[k, 0] = (c1 * b2 - c2 * b1) / det
        quad[k, 1] = (a1 * c2 - a2 * c1) / det
    area2 = 0.0
    for k in range(4):
        area2 += approx[k - 1, 0] * approx[k, 1] - approx[k, 0] * approx[k - 1, 1]
    lim = 0.25 * math.sqrt(abs(area2) / 2.0) + 2
    lim2 = lim * lim
    for k in range(4):
        qx, qy = quad[k, 0], quad[k, 1]
        vx, vy = contour[idx[k], 0], contour[idx[k], 1]  # vertex k: where side k-1 meets k
        if (qx - vx) ** 2 + (qy - vy) ** 2 > lim2:
            near = np.inf
            for u in range(4):
                near = min(near, (qx - approx[u, 0]) ** 2 + (qy - approx[u, 1]) ** 2)
            if near > lim2:
                return False, quad
    return True, quad
