"""A lookup table that answers "is this bearing inside some camera's FOV?" without atan2.

The bearing of a robot-frame direction (lx, ly) is mapped to its *diamond angle*
pa ∈ [0, 4), a monotone function of the true angle that costs one division. The circle is
cut into ``NB`` bins of pa; a bin is 1 when it lies wholly inside some camera's FOV, 0 when
wholly outside all of them, and 2 when a FOV edge falls inside it (then the kernel decides
exactly, with dot products). So the answer is exact, and the exact test runs only for the few
directions near an edge.
"""

from __future__ import annotations

import math

import numpy as np

from plumbing.kernel_cache import njit

NB = 1024


@njit(cache=True, inline="always")
def diamond(x, y):
    """Monotone pseudo-angle of (x, y) in [0, 4): 0 along +x, 1 along +y, 2 along −x.

    With r = |y| / (|x| + |y|): r, 2 − r, 2 + r, 4 − r in quadrants I–IV. The quadrant is
    chosen arithmetically (copysign) rather than by branches: a marker's quadrant is random
    per particle, and mispredicted branches made this 3× slower. (0, 0) maps to 0.
    """
    ax = abs(x)
    ay = abs(y)
    r = ay / (ax + ay + 1e-300)
    sx = 0.5 - 0.5 * math.copysign(1.0, x)  # 1 if x < 0
    sy = 0.5 - 0.5 * math.copysign(1.0, y)
    base = 2.0 * sx + 4.0 * (1.0 - sx) * sy
    sgn = 1.0 - 2.0 * (sx + sy - 2.0 * sx * sy)
    return base + sgn * r


def _angle_of(pa: np.ndarray) -> np.ndarray:
    q = np.minimum(np.floor(pa), 3.0)
    f = pa - q
    return q * (math.pi / 2) + np.arctan2(f, 1.0 - f)


def _in_arc(a, yaw, half):
    return np.abs((a - yaw + math.pi) % (2 * math.pi) - math.pi) <= half


def build_fov_table(yaw: np.ndarray, half: np.ndarray) -> np.ndarray:
    """int8 table over ``NB`` diamond-angle bins (see module docstring)."""
    edges = np.arange(NB + 1) * (4.0 / NB)
    a = _angle_of(edges)
    lo, hi = a[:-1], a[1:]
    inside = np.zeros(NB, bool)
    edge = np.zeros(NB, bool)
    for y, h in zip(yaw, half):
        if h >= math.pi:
            inside[:] = True
            continue
        # an edge of this camera's arc inside the bin makes the bin ambiguous for it
        for b in (y - h, y + h):
            b = b % (2 * math.pi)
            edge |= (b >= lo - 1e-12) & (b <= hi + 1e-12)
        inside |= (
            _in_arc(lo, y, h)
            & _in_arc(hi, y, h)
            & ~(
                ((y - h) % (2 * math.pi) >= lo - 1e-12) & ((y - h) % (2 * math.pi) <= hi + 1e-12)
                | ((y + h) % (2 * math.pi) >= lo - 1e-12) & ((y + h) % (2 * math.pi) <= hi + 1e-12)
            )
        )
    out = np.where(inside, 1, np.where(edge, 2, 0)).astype(np.int8)
    return out


@njit(cache=True, inline="never")
def _exact(lx, ly, d2, cy, sy, cos_half):
    # kept out of line: inlined, LLVM if-converted this loop into every call (7x slower)
    dn = math.sqrt(d2)
    for q in range(cy.shape[0]):
        if lx * cy[q] + ly * sy[q] >= dn * cos_half[q]:
            return 1.0
    return 0.0


@njit(cache=True, inline="always")
def in_fov_f(dx, dy, d2, range2, ct, st, table, cy, sy, cos_half):
    """1.0 if the marker at world offset (dx, dy) is within range and inside some camera's
    FOV, else 0.0; arithmetic except on the rare table bins that hold a FOV edge."""
    lx = dx * ct + dy * st
    ly = -dx * st + dy * ct
    b = min(int(diamond(lx, ly) * (NB / 4.0)), NB - 1)
    t = table[b]
    inr = 1.0 if d2 <= range2 else 0.0
    if t == 2:
        return inr * _exact(lx, ly, d2, cy, sy, cos_half)
    return inr * t
