"""Detector parameters and the camera profiles of thesis §3.3.3.

The profiles hold the thesis's estimates for its two webcams (fig. 3.13):
MLC3000 σ=0.5, t_w=0.9, t_c=21; LC310 σ=0.3, t_w=0.1, t_c=7 — with the thesis's 500 px²
minimum quad area.  ``profile=None`` uses :data:`DEFAULTS`, chosen on this project's synthetic
benchmark frames (``rctag tune`` / ``rctag bench``); every field can be overridden by keyword.

Choices where the thesis is open (documented here because they change results):

* ``t_w`` is "the threshold window size as a percentage of the total area size".  We read it as
  the window *side* being ``t_w * min(height, width)`` (rounded to an odd number >= 3).  Fig.
  3.12c's "401 size window" fits neither reading exactly, so the rule is not recoverable.
* ``t_c`` follows OpenCV's ADAPTIVE_THRESH_MEAN_C: a sample is white (1) when it is brighter than
  ``local_mean - t_c``.
* ``threshold="image"`` is the thesis's local-mean-C threshold, window side ``t_w`` of the image.
  With a window much larger than the tag, a tag on a dark background reads black cells as white
  (the window mean is close to the black level and ``- t_c`` pushes the threshold below it); with a
  window much smaller than the tag the inside of the 2-cell border is itself "background".
  The default ``threshold="tag"`` replaces the window mean by the midpoint of a two-cluster split
  (1-D k-means, Otsu-like) of the tag's own 100 samples, minus ``t_c``: it measured better on the
  benchmark frames (``rctag bench``) and has no window to tune.  ``rctag tune`` sweeps the
  thesis's parameters in "image" mode, as the thesis did.
* By default cells are read from the *unblurred* image (the blur is for edge finding): on
  2-3 px cells the blur mixes neighbouring cells; the profiles keep the thesis's blurred reads.
* Canny hysteresis thresholds are not given in the thesis; they are ``canny_low``/``canny_high``.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import asdict, dataclass, fields, replace

from plumbing.errors import InputError


@dataclass(frozen=True)
class RCTagParams:
    sigma: float = 0.5  # Gaussian blur σ in px (0 = no blur)
    threshold: str = "tag"  # "image": thesis local mean over a t_w window; "tag": see below
    t_w: float = 0.3  # adaptive-threshold window side as a fraction of min(height, width)
    t_c: float = 0.0  # adaptive-threshold constant (gray levels): white = v > mean - t_c
    min_area: float = 200.0  # minimum quad area in full-resolution px² (thesis: 500)
    # Image scales searched (thesis: 1, 1/2, 1/4).  The 1/4 level found no tag that 1 and 1/2
    # missed on any ``rctag bench`` set (48-200 px, up to 75 deg, harsh effects) and cost ~8 % of
    # a frame, so the default drops it; the thesis profiles keep it.
    scales: tuple[float, ...] = (1.0, 0.5)
    # At the scales below 1, quads must be this many times min_area (8 x 200 px²: a 40 px tag
    # face-on): the full-resolution pass finds the small tags (scale 1 alone found every tag of
    # the ``rctag bench`` sets that 1 and 1/2 found), the coarse ones are for large blurred tags
    # whose edges are too soft at full resolution (32-64 px tags blurred by σ 1.5-2.5 px: the
    # same found with 1 and 8).  Fewer coarse contours reach the Python screening.  The thesis
    # profiles keep 1.
    coarse_area_factor: float = 8.0
    canny_low: float = 60.0
    canny_high: float = 180.0
    # Above this fraction of edge pixels (dense texture), Canny runs again with both thresholds
    # times edge_density_step, while the factor stays < 3.  0 turns it off.
    max_edge_density: float = 0.08
    edge_density_step: float = 1.5
    dilate_below: float = 1.0  # 3x3-dilate Canny edges (closing corner gaps) at scales below this
    close_full_res: bool = True  # bridge curve-end gaps at the scales not 3x3-dilated
    outer_fallback: bool = True  # try a loop's outer side when its hole side is not a quad
    open_loops: bool = False  # also try outlines broken by a small gap (convex hull of the curve)
    approx_eps: float = 0.06  # approxPolyDP tolerance as a fraction of the contour perimeter
    min_contrast: float = 20.0  # gray levels between white data cells and the black border
    max_border_errors: int = 2  # border cells (of 64) allowed to read white (strict: 0)
    sample_blurred: bool = False  # read cells from the blurred image (thesis) or the raw one
    sample_fallback: bool = True  # re-read failed quads from the other image (raw/blurred)
    cell_samples: int = 1  # samples averaged per cell: 1 (thesis: the centre) or 5
    max_corrected: int = 1  # Reed-Solomon corrected bytes accepted (strict mode: 0)
    subpix: bool = True  # refine corners with cornerSubPix before sampling
    edge_refine: bool = True  # corners from sub-pixel edge lines (codec.corner_refine)
    dark_gate: bool = True  # skip contours not darker just inside than just outside
    sharpen_small_cells: bool = True  # re-read failed quads with cells < 2.5 px, grid sharpened
    # A small loop that is light inside and has no compact hole (a tag's quiet zone whose inner
    # edge Canny lost, the dark inside cut into pieces by data edges) gets its dark blob found
    # by Otsu inside the loop; that blob's outline is the tag's border (24 px at 60 deg, text).
    light_ring: bool = True
    # Search the coarse scales first, and full resolution only inside the boxes round their
    # candidates (grown by ``roi_margin`` of the candidate's size on each side, plus 4 px);
    # the coarse scales then seek quads of every size (``coarse_area_factor`` is not applied)
    # and are not 3x3-dilated.  Off by default: the 1/2 scale does not see small tags.  On
    # seed-11 frames (the five cluttered sets and the mixed set, never the bench's seed) it took
    # 0.77x the default's time, with recall by tag width 24 / 32 / 48 / 64 / 96 px of
    # 0.59 / 0.79 / 0.98 / 0.98 / 0.96 against the default's 0.96 / 0.98 / 0.98 / 1.0 / 1.0.
    # So it suits setups whose tags are all >= ~48 px in the image (``rctag bench`` modes).
    coarse_first: bool = False
    roi_margin: float = 0.25


DEFAULTS = RCTagParams()

PROFILES: dict[str, RCTagParams] = {
    "MLC3000": replace(
        DEFAULTS,
        threshold="image",
        sample_blurred=True,
        scales=(1.0, 0.5, 0.25),
        sigma=0.5,
        t_w=0.9,
        t_c=21.0,
        min_area=500.0,
        coarse_area_factor=1.0,
    ),
    "LC310": replace(
        DEFAULTS,
        threshold="image",
        sample_blurred=True,
        scales=(1.0, 0.5, 0.25),
        sigma=0.3,
        t_w=0.1,
        t_c=7.0,
        min_area=500.0,
        coarse_area_factor=1.0,
    ),
}


def make_params(
    profile: str | None = None, strict: bool = False, **overrides: object
) -> RCTagParams:
    """Profile (or defaults) + keyword overrides; unknown names or bad values raise InputError."""
    if profile is None:
        base = DEFAULTS
    elif profile in PROFILES:
        base = PROFILES[profile]
    else:
        raise InputError(
            "<arg>", f"unknown profile {profile!r} (known: {', '.join(PROFILES)})", "profile"
        )
    known = {f.name for f in fields(RCTagParams)}
    bad = sorted(set(overrides) - known)
    if bad:
        raise InputError("<arg>", f"unknown detector parameter(s) {bad}", "params")
    p = replace(base, **{k: _checked(k, v) for k, v in overrides.items()})
    if strict:
        p = replace(p, max_corrected=0, max_border_errors=0)
    if p.threshold not in ("image", "tag"):
        raise InputError(
            "<arg>", f"threshold must be 'image' or 'tag', got {p.threshold!r}", "threshold"
        )
    if p.sigma < 0 or not 0 < p.t_w <= 1 or p.min_area < 0 or not p.scales:
        raise InputError("<arg>", f"invalid detector parameters {asdict(p)}", "params")
    if not 1 <= p.coarse_area_factor <= 1e4 or not 0 <= p.roi_margin <= 4:
        raise InputError("<arg>", f"invalid detector parameters {asdict(p)}", "params")
    if not all(0 < s <= 1 for s in p.scales) or p.cell_samples not in (1, 5):
        raise InputError("<arg>", "scales must be in (0, 1] and cell_samples 1 or 5", "params")
    if p.coarse_first and (1.0 not in p.scales or not any(s < 1.0 for s in p.scales)):
        raise InputError("<arg>", "coarse_first needs scale 1 and a coarser scale", "scales")
    return p


def _checked(name: str, value: object) -> object:
    """An override of the type of the field's default (an int for a float is fine); floats
    finite.  Overrides come from the command line (``--param t_c=nan``) and config files."""
    default = getattr(DEFAULTS, name)
    if isinstance(default, bool):
        ok = isinstance(value, bool)
    elif isinstance(default, int):
        ok = isinstance(value, numbers.Integral) and not isinstance(value, bool) and value >= 0
    elif isinstance(default, float):
        ok = isinstance(value, numbers.Real) and not isinstance(value, bool)
        ok = ok and math.isfinite(value)
    elif isinstance(default, tuple):
        value = tuple(value) if isinstance(value, list | tuple) else value
        ok = isinstance(value, tuple) and all(
            isinstance(v, numbers.Real) and not isinstance(v, bool) and math.isfinite(v)
            for v in value
        )
    else:
        ok = isinstance(value, type(default))
    if not ok:
        raise InputError(
            "<arg>", f"expected {type(default).__name__} like {default!r}, got {value!r}", name
        )
    return value
