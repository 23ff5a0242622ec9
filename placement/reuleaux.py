"""The Reuleaux-triangle construction for open space (thesis §3.2.1 and App. B), and its check.

The construction: around each waypoint put three markers on a circle of radius ``r_w``, 120°
apart, each facing the waypoint.  The patch seen by all three is the intersection of their
annulus sectors.  The thesis calls it a Reuleaux triangle and prints

* area ``½(π−√3)·((1−1/√3)(R−r_w))²`` (§3.2.1 and the last step of App. B),
* width ``w = (R−r_w)/(1−1/√3)`` (App. B's derivation), which gives area ``½(π−√3)·w²``,
* maximum deviation (waypoint to farthest point of the patch) ``d = (R−r_w)/(√3−1)``, "an upper
  bound" when the sector angle clips the triangle.

What the numbers say (computed here by a fine grid over the exact sector test, and, for full
disks, by a closed form; ``tests/placement/test_reuleaux.py`` asserts all of it):

1. **The printed area is a slip**: it multiplies by ``(1−1/√3)`` where the derivation divides.
   The two differ by the factor ``(1−1/√3)⁴ ≈ 0.032``, i.e. the printed area is ~31× too small.
2. **The derivation's area ½(π−√3)w² is exact only when the three visibility disks really form
   a Reuleaux triangle**, which happens only at ``R = √3·r_w`` (each marker then lies on the
   other two circles, and ``w = R``) with no sector/inner-range clipping.  Elsewhere the overlap
   of three disks of radius ``R`` whose centres are ``r_w`` from the waypoint is a curved
   triangle with arcs of radius ``R`` centred *outside* it — not of constant width.  Its area is
   :func:`disk_overlap_area` (triangle of the three vertices plus three circular segments).
   For ``R > √3·r_w`` the Reuleaux formula *over*-estimates the real area, for
   ``r_w < R < √3·r_w`` it *under*-estimates it.
3. **The d "upper bound" fails** for ``r_w < R < √3·r_w``: the true farthest point (a vertex of
   the curved triangle) is ``√(R² − ¾r_w²) − r_w/2`` from the waypoint, which exceeds
   ``(R−r_w)/(√3−1)`` there (e.g. by 21 % at ``R = 1.2·r_w``).  For ``R ≥ √3·r_w`` the bound
   holds, with equality at ``R = √3·r_w``.
4. With the thesis's own marker (α = 30°, r = 0.7 m, R = 4.5 m) the ±30° sector clips the
   vertices away, so the real patch is smaller than both formulas for the usual ``r_w``.

So: of the two printed formulas the derivation's ``½(π−√3)w²`` is the right one *for a true
Reuleaux triangle*, but neither is the real overlap area in general; use
:func:`overlap_area` (numerical) or :func:`disk_overlap_area` (unclipped, exact).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from placement.site import MarkerModel

SQRT3 = math.sqrt(3.0)


# --- the generator ------------------------------------------------------------------------------
def reuleaux_poses(waypoints, r_w: float, phase: float = math.pi / 2) -> np.ndarray:
    """Marker poses ``(3·W, 3)`` (x, y, θ): three per waypoint at radius ``r_w``, facing it.

    ``phase`` is the angle (rad) of the first marker around each waypoint; the thesis does not
    fix it (any rotation gives the same patch in open space).
    """
    w = np.asarray(waypoints, dtype=float).reshape(-1, 2)
    if not r_w > 0:
        raise ValueError(f"r_w must be positive, got {r_w}")
    out = []
    for wx, wy in w:
        for j in range(3):
            a = phase + j * 2.0 * math.pi / 3.0
            mx, my = wx + r_w * math.cos(a), wy + r_w * math.sin(a)
            out.append((mx, my, math.atan2(wy - my, wx - mx)))  # facing the waypoint
    return np.asarray(out, dtype=float)


# --- the thesis's formulas ----------------------------------------------------------------------
def printed_area(R: float, r_w: float) -> float:
    """§3.2.1 / App. B as printed: ½(π−√3)((1−1/√3)(R−r_w))²."""
    return 0.5 * (math.pi - SQRT3) * ((1.0 - 1.0 / SQRT3) * (R - r_w)) ** 2


def derived_width(R: float, r_w: float) -> float:
    """App. B's derivation: w = (R−r_w)/(1−1/√3)."""
    return (R - r_w) / (1.0 - 1.0 / SQRT3)


def derived_area(R: float, r_w: float) -> float:
    """½(π−√3)w² with the derivation's w."""
    return 0.5 * (math.pi - SQRT3) * derived_width(R, r_w) ** 2


def printed_max_deviation(R: float, r_w: float) -> float:
    """The thesis's d = (R−r_w)/(√3−1) (= w − (R−r_w))."""
    return (R - r_w) / (SQRT3 - 1.0)


# --- the real geometry --------------------------------------------------------------------------
def vertex_distance(R: float, r_w: float) -> float:
    """Distance from the waypoint to a vertex of the three-disk overlap (its farthest point)."""
    if r_w > R:
        raise ValueError("the three disks do not all contain the waypoint when R < r_w")
    return math.sqrt(R * R - 0.75 * r_w * r_w) - 0.5 * r_w


def disk_overlap_area(R: float, r_w: float) -> float:
    """Exact area of the overlap of three radius-R disks centred r_w from the waypoint, 120° apart.

    This is the patch with no sector clipping: α = π (the sector is the whole disk) and r = 0, the
    idealisation the thesis's Reuleaux argument assumes.
    The region is the triangle of its three vertices plus three circular segments of radius R.
    """
    t = vertex_distance(R, r_w)
    chord = SQRT3 * t
    phi = 2.0 * math.asin(min(1.0, chord / (2.0 * R)))
    triangle = 3.0 * SQRT3 / 4.0 * t * t
    return triangle + 3.0 * 0.5 * R * R * (phi - math.sin(phi))


def in_sector(px, py, mx: float, my: float, mtheta: float, model: MarkerModel) -> np.ndarray:
    """The thesis's annulus-sector test f(r_p, θ_p) (§1.1) for arrays of points."""
    dx, dy = px - mx, py - my
    rp = np.hypot(dx, dy)
    dth = np.angle(np.exp(1j * (np.arctan2(dy, dx) - mtheta)))  # wrapped to (−π, π]
    return (rp >= model.r) & (rp <= model.R) & (np.abs(dth) <= model.alpha + 1e-12)


def overlap_area(model: MarkerModel, r_w: float, step: float = 0.005) -> tuple[float, float, float]:
    """Numerical area (m²) and max deviation (m) of the patch seen by all three markers.

    A deterministic fine grid (cell ``step`` m) over the bounding disk of radius R around the
    waypoint.  Returns ``(area, max_deviation, abs_area_error_bound)``: the error bound is the
    area of the cells that straddle the boundary, estimated as perimeter × step.
    """
    poses = reuleaux_poses([(0.0, 0.0)], r_w)
    n = int(math.ceil(model.R / step))
    coords = (np.arange(-n, n) + 0.5) * step
    area = 0.0
    dmax = 0.0
    perim_cells = 0
    # Row blocks keep memory small for fine steps.
    for i0 in range(0, len(coords), 256):
        ys = coords[i0 : i0 + 256]
        px, py = np.meshgrid(coords, ys)
        inside = np.ones(px.shape, dtype=bool)
        for mx, my, mt in poses:
            inside &= in_sector(px, py, mx, my, mt, model)
        area += float(inside.sum()) * step * step
        if inside.any():
            dmax = max(dmax, float(np.hypot(px[inside], py[inside]).max()))
            perim_cells += int((inside[:, 1:] != inside[:, :-1]).sum())
    # Boundary cells (horizontal transitions ≈ half the boundary crossings) bound the error.
    return area, dmax + step / math.sqrt(2.0), 2.0 * perim_cells * step * step


@dataclass(frozen=True)
class ReuleauxCheck:
    R: float
    r: float
    alpha_deg: float
    r_w: float
    numeric_area: float
    numeric_area_err: float
    disk_overlap_area: float
    printed_area: float
    derived_area: float
    numeric_max_deviation: float
    vertex_distance: float
    printed_max_deviation: float

    def to_dict(self) -> dict:
        return asdict(self)


def check(model: MarkerModel, r_w: float, step: float = 0.005) -> ReuleauxCheck:
    """Compare the real overlap with the thesis's formulas for one marker model and r_w."""
    area, dmax, err = overlap_area(model, r_w, step)
    return ReuleauxCheck(
        R=model.R,
        r=model.r,
        alpha_deg=math.degrees(model.alpha),
        r_w=r_w,
        numeric_area=area,
        numeric_area_err=err,
        disk_overlap_area=disk_overlap_area(model.R, r_w),
        printed_area=printed_area(model.R, r_w),
        derived_area=derived_area(model.R, r_w),
        numeric_max_deviation=dmax,
        vertex_distance=vertex_distance(model.R, r_w),
        printed_max_deviation=printed_max_deviation(model.R, r_w),
    )


__all__ = [
    "ReuleauxCheck",
    "check",
    "derived_area",
    "derived_width",
    "disk_overlap_area",
    "in_sector",
    "overlap_area",
    "printed_area",
    "printed_max_deviation",
    "reuleaux_poses",
    "vertex_distance",
]
