"""Observation model, §3.1.2: one binary z per marker per snapshot, eq. 3.9.

    p(z=1 | s) = a·p(v=1|s) + b·(1 − p(v=1|s))      a = p(z=1|v=1), b = p(z=1|v=0)
    p(z=0 | s) = c·p(v=1|s) + d·(1 − p(v=1|s))      c = p(z=0|v=1), d = p(z=0|v=0)

The thesis's values are a = 0.85, b = 0.15, c = 0.15, d = 0.85, and the values are what
count. Its constraint line "a + b = 1, c + d = 1" is the wrong pair of sums: what probability
requires is a + c = 1 and b + d = 1 (p(z=1|v) + p(z=0|v) = 1); a + b sums over *different*
conditions and need not be 1. (The issue says the line contradicts the values; checked: with
these symmetric values both pairs of sums happen to be 1, so the slip is conceptual and changes
no number. The config accepts any four values and does not enforce either constraint.) The η of
eq. 3.6–3.9 is not needed for a likelihood and is dropped.

Which undetected markers count as z = 0 is ``undetected_rule``: ``always`` (the thesis's
omnidirectional assumption), ``fov`` (only markers inside some camera's field of view and
within range, §5.2), or ``never`` (only detections are evidence).

The numba kernel :func:`marker_likelihood_kernel` and the plain numpy
:func:`marker_likelihood_numpy` compute the same thing; the second is the benchmark baseline
and the histogram filter's likelihood.
"""

from __future__ import annotations

import math

import numpy as np

from plumbing.kernel_cache import njit

from .fov_table import in_fov_f
from .visibility import MarkerRasters, wrap

RULE_CODES = {"never": 0, "always": 1, "fov": 2}


@njit(cache=True, fastmath=True)
def marker_likelihood_kernel(
    parts,
    hcs,
    w,
    ox,
    oy,
    inv_res,
    mx,
    my,
    row0,
    col0,
    nrows,
    ncols,
    offset,
    data,
    z,
    rule,
    fov_table,
    cam_yaw,
    cam_cos_half,
    range2,
    a,
    b,
    c,
    d,
):
    """Multiply weights ``w`` in place by p(z|s); return Σ w_prev·p(z|s) / Σ w_prev.

    Tests every marker for every particle (used when the cameras see farther than the
    per-cell index reaches). ``hcs``: cos, sin of each heading; ``fov_table``: see
    :mod:`.fov_table`.
    """
    n = parts.shape[0]
    m = mx.shape[0]
    ky = np.cos(cam_yaw)
    sy = np.sin(cam_yaw)
    wsum = 0.0
    acc = 0.0
    for i in range(n):
        x = parts[i, 0]
        y = parts[i, 1]
        col = int(math.floor((x - ox) * inv_res))
        row = int(math.floor((y - oy) * inv_res))
        ct = hcs[i, 0]
        st = hcs[i, 1]
        lik = 1.0
        for j in range(m):
            rr = row - row0[j]
            ci = col - col0[j]
            pv = 0.0
            if rr >= 0 and rr < nrows[j] and ci >= 0 and ci < ncols[j]:
                pv = data[offset[j] + rr * ncols[j] + ci]
            if z[j] == 1:
                lik *= a * pv + b * (1.0 - pv)
            elif rule == 1:
                lik *= c * pv + d * (1.0 - pv)
            elif rule == 2:
                dx = mx[j] - x
                dy = my[j] - y
                d2 = dx * dx + dy * dy
                seen = in_fov_f(dx, dy, d2, range2, ct, st, fov_table, ky, sy, cam_cos_half)
                lik *= 1.0 + seen * (c * pv + d * (1.0 - pv) - 1.0)
        wsum += w[i]
        acc += w[i] * lik
        w[i] *= lik
    if wsum > 0.0:
        return acc / wsum
    return 0.0


def marker_likelihood_numpy(
    poses: np.ndarray,
    rasters: MarkerRasters,
    z: np.ndarray,
    rule: str,
    cam_yaw: np.ndarray,
    cam_half: np.ndarray,
    max_range: float,
    table: tuple[float, float, float, float],
) -> np.ndarray:
    """p(z|s) for (n, 3) poses, vectorized over particles × markers (plain numpy)."""
    a, b, c, d = table
    inv = 1.0 / rasters.resolution
    col = np.floor((poses[:, 0] - rasters.origin[0]) * inv).astype(np.int64)
    row = np.floor((poses[:, 1] - rasters.origin[1]) * inv).astype(np.int64)
    rr = row[:, None] - rasters.row0[None, :]
    ci = col[:, None] - rasters.col0[None, :]
    inside = (rr >= 0) & (rr < rasters.nrows[None, :]) & (ci >= 0) & (ci < rasters.ncols[None, :])
    idx = rasters.offset[None, :] + rr * rasters.ncols[None, :] + ci
    pv = np.where(inside, rasters.data[np.where(inside, idx, 0)] if rasters.data.size else 0, 0)
    pv = pv.astype(np.float64)
    det = np.asarray(z, dtype=bool)[None, :]
    f_det = a * pv + b * (1.0 - pv)
    f_miss = c * pv + d * (1.0 - pv)
    if rule == "always":
        counted = np.ones_like(pv, dtype=bool)
    elif rule == "never":
        counted = np.zeros_like(pv, dtype=bool)
    else:
        dx = rasters.mx[None, :] - poses[:, 0:1]
        dy = rasters.my[None, :] - poses[:, 1:2]
        in_range = dx * dx + dy * dy <= max_range * max_range
        bearing = np.arctan2(dy, dx) - poses[:, 2:3]
        in_fov = np.zeros_like(in_range)
        for yaw, half in zip(cam_yaw, cam_half):
            in_fov |= np.abs(wrap(bearing - yaw)) <= half
        counted = in_range & in_fov
    f = np.where(det, f_det, np.where(counted, f_miss, 1.0))
    return np.prod(f, axis=1)


@njit(cache=True, fastmath=True)
def marker_likelihood_csr(
    parts,
    hcs,
    w,
    ox,
    oy,
    inv_res,
    n_rows,
    n_cols,
    indptr,
    ent_j,
    ent_pv,
    mx,
    my,
    z,
    n_det,
    rule,
    fov_table,
    cam_yaw,
    cam_cos_half,
    range2,
    a,
    b,
    c,
    d,
):
    """Same result as :func:`marker_likelihood_kernel`, reading a per-cell list of nearby markers.

    ``hcs`` holds cos and sin of each particle's heading (kept by the motion kernel).
    ``indptr``/``ent_j``/``ent_pv`` (CSR over map cells) list, for each cell, every marker whose
    raster reaches it, with p(v=1) there. Markers not listed have p = 0 at that cell and lie
    beyond ``range2`` (the caller guarantees it), so they contribute b (detected), d (undetected,
    rule 'always') or nothing; these factors are applied as powers, without division.
    """
    n = parts.shape[0]
    m = mx.shape[0]
    ky = np.cos(cam_yaw)
    sy = np.sin(cam_yaw)
    n_und = m - n_det
    pow_b = np.empty(m + 1)
    pow_d = np.empty(m + 1)
    pow_b[0] = 1.0
    pow_d[0] = 1.0
    for q in range(1, m + 1):
        pow_b[q] = pow_b[q - 1] * b
        pow_d[q] = pow_d[q - 1] * d
    wsum = 0.0
    acc = 0.0
    for i in range(n):
        x = parts[i, 0]
        y = parts[i, 1]
        col = int(math.floor((x - ox) * inv_res))
        row = int(math.floor((y - oy) * inv_res))
        lik = 1.0
        hit_det = 0
        hit_und = 0
        if row >= 0 and row < n_rows and col >= 0 and col < n_cols:
            cell = row * n_cols + col
            e0 = indptr[cell]
            e1 = indptr[cell + 1]
            ct = hcs[i, 0]
            st = hcs[i, 1]
            if rule == 2:
                # branch-light loop: whether a marker is in view is random per particle
                for e in range(e0, e1):
                    j = ent_j[e]
                    pv = ent_pv[e]
                    if z[j] == 1:
                        lik *= a * pv + b * (1.0 - pv)
                        hit_det += 1
                    else:
                        dx = mx[j] - x
                        dy = my[j] - y
                        d2 = dx * dx + dy * dy
                        seen = in_fov_f(dx, dy, d2, range2, ct, st, fov_table, ky, sy, cam_cos_half)
                        lik *= 1.0 + seen * (c * pv + d * (1.0 - pv) - 1.0)
            else:
                for e in range(e0, e1):
                    j = ent_j[e]
                    pv = ent_pv[e]
                    if z[j] == 1:
                        lik *= a * pv + b * (1.0 - pv)
                        hit_det += 1
                    elif rule == 1:
                        lik *= c * pv + d * (1.0 - pv)
                        hit_und += 1
        elif rule == 2:
            # off the map: no cell list; every marker is invisible there (p = 0) but may
            # still be in range and in view of a camera
            ct = hcs[i, 0]
            st = hcs[i, 1]
            for j in range(m):
                if z[j] == 0:
                    dx = mx[j] - x
                    dy = my[j] - y
                    d2 = dx * dx + dy * dy
                    seen = in_fov_f(dx, dy, d2, range2, ct, st, fov_table, ky, sy, cam_cos_half)
                    lik *= 1.0 + seen * (d - 1.0)
        lik *= pow_b[n_det - hit_det]
        if rule == 1:
            lik *= pow_d[n_und - hit_und]
        wsum += w[i]
        acc += w[i] * lik
        w[i] *= lik
    if wsum > 0.0:
        return acc / wsum
    return 0.0
