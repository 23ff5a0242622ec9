"""Visibility models p(v=1 | s) of one marker, and per-marker lookup rasters over the map.

Geometry (eq. 3.11): for a particle at (x, y) and marker j at (x_j, y_j) facing θ_j,
r = ‖(x, y) − (x_j, y_j)‖ and ω = atan2(y − y_j, x − x_j); the marker's annulus sector is
r_j ≤ r ≤ R_j and |δ| ≤ α_j with δ = wrap(ω − θ_j) (the thesis writes |ω − θ_j| without the
wrap, a slip: near θ_j = ±π the raw difference is off by 2π).

Models:

* ``uniform`` (thesis §3.1.3, eq. 3.11–3.12): 1/ν inside the sector, ν = α(R² − r²) the sector
  area in m². This is a *density* used as a probability; we keep it as written. The
  consequence: 1/ν ≪ 1 (α = 30°, r = 0.7, R = 4.5 gives ν ≈ 10.35 m², p ≈ 0.097), so
  p(z=1|s) is 0.85·0.097 + 0.15·0.903 ≈ 0.21 inside vs 0.15 outside: a detection changes a
  particle's weight by a factor of only ≈ 1.4, and the update barely moves the weights. It
  also makes the result depend on the unit of area (ν in cm² would make visibility useless).
* ``binary``: 1 inside the sector (the practical model; what the placement scorer assumes).
* ``gradient`` (App. A, eq. A.1–A.7): a product of differences of sigmoids in r (A.2) and in δ
  (A.3), each divided by its integral (A.4, A.5) when ``gradient_normalize`` is true (A.6).
  Slips we found and fixed (checked numerically in the tests):
  - A.3 uses ω where the angle relative to the marker's facing, δ = wrap(ω − θ_j), is meant.
  - A.4 is right: (1/β_max) ln(1+e^{β_max r_max}) − (1/β_min) ln(1+e^{β_min r_min}) equals
    ∫₀^∞ h_r dr exactly.
  - A.5 as printed evaluates to −ν_θ: the bracket's derivative is −h_θ, so the antiderivative
    has the wrong sign. We use ν_θ = (1/β)[ln(1+e^{β(ω+α)}) − ln(1+e^{β(ω−α)})] from −π to π.
    Its limits are printed in degrees while β multiplies radians; we integrate over radians.
  - A.6 divides by ν_r·ν_θ, a density in (r, ω) per m·rad, not per m² (it lacks the Jacobian
    r), so its steep-β limit is 1/((R − r)·2α), not the uniform model's 1/ν. Unnormalized
    (``gradient_normalize: false``) its steep limit is the binary model.
  - "The constants −β describe the steepness": the steepness is β (> 0).

Line of sight comes from :func:`placement.visibility.visibility_grid` (the placement scorer's
own raster), so the filter and the placement scorer agree on what a marker sees. A particle's
visibility is the raster value of the map cell it lies in.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from placement.occupancy import OccupancyMap
from placement.site import MarkerModel

from .config import FilterConfig

GRADIENT_TAIL = 14.0  # the gradient raster reaches R + GRADIENT_TAIL/β_rmax (h_r < 1e-6)


def wrap(a: ArrayLike) -> np.ndarray:
    return (np.asarray(a) + math.pi) % (2.0 * math.pi) - math.pi


def sector_mask(r, delta, model: MarkerModel):
    """Inside the annulus sector (eq. 3.11)."""
    return (r >= model.r) & (r <= model.R) & (np.abs(delta) <= model.alpha)


def _sig(x):
    return 0.5 * (1.0 + np.tanh(0.5 * np.asarray(x, dtype=np.float64)))  # overflow-free sigmoid


def gradient_h_r(r, model: MarkerModel, beta_min: float, beta_max: float):
    """Eq. A.2: σ(β_min (r − r_min)) − σ(β_max (r − r_max))."""
    return _sig(beta_min * (r - model.r)) - _sig(beta_max * (r - model.R))


def gradient_h_theta(delta, alpha: float, beta: float):
    """Eq. A.3 with δ (the angle relative to the marker's facing) in place of ω."""
    return _sig(beta * (delta + alpha)) - _sig(beta * (delta - alpha))


def _softplus(x):
    return np.logaddexp(0.0, x)


def gradient_nu_r(model: MarkerModel, beta_min: float, beta_max: float) -> float:
    """Eq. A.4 (correct as printed): ∫₀^∞ h_r dr."""
    return float(
        _softplus(beta_max * model.R) / beta_max - _softplus(beta_min * model.r) / beta_min
    )


def gradient_nu_theta(alpha: float, beta: float) -> float:
    """∫_{−π}^{π} h_θ dδ (eq. A.5 with its sign slip fixed)."""

    def f(w):
        return (_softplus(beta * (w + alpha)) - _softplus(beta * (w - alpha))) / beta

    return float(f(math.pi) - f(-math.pi))


def gradient_nu_theta_as_printed(alpha: float, beta: float) -> float:
    """Eq. A.5 exactly as printed (radians): evaluates to −ν_θ. Kept to document the slip."""

    def g(w):
        return (_softplus(-beta * w + beta * alpha) - _softplus(-beta * w - beta * alpha)) / beta

    return float(g(math.pi) - g(-math.pi))


def visibility_value(r, delta, model: MarkerModel, cfg: FilterConfig) -> np.ndarray:
    """p(v=1|s) of the chosen model, ignoring line of sight."""
    r = np.asarray(r, dtype=np.float64)
    delta = np.asarray(delta, dtype=np.float64)
    if cfg.visibility == "binary":
        return sector_mask(r, delta, model).astype(np.float64)
    if cfg.visibility == "uniform":
        return sector_mask(r, delta, model) / model.sector_area
    hr = gradient_h_r(r, model, cfg.gradient_beta_rmin, cfg.gradient_beta_rmax)
    ht = gradient_h_theta(delta, model.alpha, cfg.gradient_beta_theta)
    p = hr * ht
    if cfg.gradient_normalize:
        p = p / (
            gradient_nu_r(model, cfg.gradient_beta_rmin, cfg.gradient_beta_rmax)
            * gradient_nu_theta(model.alpha, cfg.gradient_beta_theta)
        )
    return np.clip(p, 0.0, 1.0)


def raster_reach(model: MarkerModel, cfg: FilterConfig) -> float:
    """How far from the marker its raster reaches (m)."""
    if cfg.visibility == "gradient":
        return model.R + GRADIENT_TAIL / cfg.gradient_beta_rmax
    return model.R


@dataclass
class MarkerRasters:
    """p(v=1|cell) for every marker, each cropped to its bounding box, packed in one array.

    Marker j covers rows ``row0[j] : row0[j]+nrows[j]`` and the matching columns; its values
    start at ``data[offset[j]]`` (row-major). Cells outside a marker's box have p = 0.
    """

    ids: np.ndarray  # (M,) int64
    mx: np.ndarray  # (M,) float64
    my: np.ndarray
    mth: np.ndarray
    row0: np.ndarray  # (M,) int64
    col0: np.ndarray
    nrows: np.ndarray
    ncols: np.ndarray
    offset: np.ndarray
    data: np.ndarray  # float32
    origin: tuple[float, float]
    resolution: float
    reach: float

    @property
    def m(self) -> int:
        return len(self.ids)

    def lookup(self, j: int, rows, cols) -> np.ndarray:
        """p(v=1) of marker j at cells (rows, cols) (arrays)."""
        rr = np.asarray(rows) - self.row0[j]
        cc = np.asarray(cols) - self.col0[j]
        ok = (rr >= 0) & (rr < self.nrows[j]) & (cc >= 0) & (cc < self.ncols[j])
        out = np.zeros(np.shape(rr), dtype=np.float64)
        idx = self.offset[j] + rr[ok] * self.ncols[j] + cc[ok]
        out[ok] = self.data[idx]
        return out


def _los_box(occ, x, y, theta, model, r_lo, c_lo, shape) -> np.ndarray:
    """The placement scorer's visibility grid (sector ∧ free ∧ line of sight), cropped."""
    # visibility_cells is the sparse form of placement.visibility.visibility_grid: same cells,
    # without allocating a full-map raster per marker.
    from placement.visibility import visibility_cells

    rr, cc = visibility_cells(occ, x, y, theta, model)
    box = np.zeros(shape, dtype=bool)
    rr = rr - r_lo
    cc = cc - c_lo
    ok = (rr >= 0) & (rr < shape[0]) & (cc >= 0) & (cc < shape[1])
    box[rr[ok], cc[ok]] = True
    return box


def build_rasters(occ: OccupancyMap, markers, model: MarkerModel, cfg: FilterConfig):
    """Rasters of p(v=1|s) for each marker, with line of sight against ``occ``."""
    reach = raster_reach(model, cfg)
    res = occ.resolution
    rows, cols = occ.shape
    n = len(markers)
    row0 = np.zeros(n, np.int64)
    col0 = np.zeros(n, np.int64)
    nr = np.zeros(n, np.int64)
    nc = np.zeros(n, np.int64)
    off = np.zeros(n, np.int64)
    chunks = []
    total = 0
    for j, mk in enumerate(markers):
        r_lo, c_lo = occ.world_to_cell(mk.x - reach, mk.y - reach)
        r_hi, c_hi = occ.world_to_cell(mk.x + reach, mk.y + reach)
        r_lo, c_lo = max(0, r_lo), max(0, c_lo)
        r_hi, c_hi = min(rows - 1, r_hi), min(cols - 1, c_hi)
        if r_hi < r_lo or c_hi < c_lo:  # off the map entirely: an empty box
            row0[j], col0[j], nr[j], nc[j], off[j] = 0, 0, 0, 0, total
            continue
        rr = np.arange(r_lo, r_hi + 1)
        cc = np.arange(c_lo, c_hi + 1)
        cx, cy = occ.cell_to_world(rr[:, None], cc[None, :])
        dist = np.hypot(cx - mk.x, cy - mk.y)
        delta = wrap(np.arctan2(cy - mk.y, cx - mk.x) - mk.theta)
        p = visibility_value(dist, delta, model, cfg)
        if cfg.line_of_sight:
            if cfg.visibility == "gradient":
                # line of sight over the whole disk the gradient's tails reach
                disk = MarkerModel(math.pi, 0.0, reach, model.tag_size, model.mount_height)
                los = _los_box(occ, mk.x, mk.y, mk.theta, disk, r_lo, c_lo, p.shape)
            else:
                los = _los_box(occ, mk.x, mk.y, mk.theta, model, r_lo, c_lo, p.shape)
            p = p * los
        else:
            p = p * (dist <= reach)
        row0[j], col0[j], nr[j], nc[j], off[j] = r_lo, c_lo, p.shape[0], p.shape[1], total
        chunks.append(p.astype(np.float32).ravel())
        total += p.size
    data = np.concatenate(chunks) if chunks else np.zeros(0, np.float32)
    return MarkerRasters(
        ids=np.array([m.id for m in markers], np.int64),
        mx=np.array([m.x for m in markers], np.float64),
        my=np.array([m.y for m in markers], np.float64),
        mth=np.array([m.theta for m in markers], np.float64),
        row0=row0,
        col0=col0,
        nrows=nr,
        ncols=nc,
        offset=off,
        data=data,
        origin=(float(occ.origin[0]), float(occ.origin[1])),
        resolution=float(res),
        reach=float(reach),
    )


@dataclass
class CellIndex:
    """CSR over map cells: for each cell, the markers whose raster box reaches it (within
    ``radius`` of the marker) and p(v=1) there. Built from :class:`MarkerRasters`."""

    indptr: np.ndarray  # (rows*cols + 1,) int32 (int64 if huge)
    ent_j: np.ndarray  # int32 marker index
    ent_pv: np.ndarray  # float32
    shape: tuple[int, int]
    radius: float  # every marker within this distance of a cell's points is listed there


def build_cell_index(rasters: MarkerRasters, shape: tuple[int, int]) -> CellIndex:
    rows, cols = shape
    res = rasters.resolution
    # a marker is listed at a cell if its distance to the cell centre is within reach + half
    # a cell diagonal, so every *point* of the cell within ``reach`` of the marker is covered
    lim = rasters.reach + res * math.sqrt(0.5)
    cells, js, pvs = [], [], []
    for j in range(rasters.m):
        nr, nc = int(rasters.nrows[j]), int(rasters.ncols[j])
        if nr == 0 or nc == 0:
            continue
        rr = np.arange(rasters.row0[j], rasters.row0[j] + nr)
        cc = np.arange(rasters.col0[j], rasters.col0[j] + nc)
        cx = rasters.origin[0] + (cc + 0.5) * res
        cy = rasters.origin[1] + (rr + 0.5) * res
        dist = np.hypot(cx[None, :] - rasters.mx[j], cy[:, None] - rasters.my[j])
        pv = rasters.data[rasters.offset[j] : rasters.offset[j] + nr * nc].reshape(nr, nc)
        keep = (dist <= lim) | (pv > 0)
        r_i, c_i = np.nonzero(keep)
        cells.append((rr[r_i] * cols + cc[c_i]).astype(np.int64))
        js.append(np.full(r_i.size, j, np.int32))
        pvs.append(pv[r_i, c_i].astype(np.float32))
    if cells:
        cell = np.concatenate(cells)
        order = np.argsort(cell, kind="stable")
        cell = cell[order]
        ent_j = np.concatenate(js)[order]
        ent_pv = np.concatenate(pvs)[order]
    else:
        cell = np.zeros(0, np.int64)
        ent_j = np.zeros(0, np.int32)
        ent_pv = np.zeros(0, np.float32)
    counts = np.bincount(cell, minlength=rows * cols)
    # int32 offsets halve the cache footprint of this per-cell table (rows*cols+1 entries)
    dtype = np.int32 if cell.size < 2**31 - 1 else np.int64
    indptr = np.zeros(rows * cols + 1, dtype)
    np.cumsum(counts, out=indptr[1:])
    return CellIndex(indptr, ent_j, ent_pv, (rows, cols), float(rasters.reach))
