"""Deterministic routes along the corridors of a real map (for benchmarks and demos).

``corridor_route(occ, n)`` skeletonizes the navigable free space (``skimage``), keeps skeleton
cells whose distance to the nearest non-free cell is between ``min_half_width_m`` and
``max_half_width_m`` (corridor centre lines, not the middle of big rooms or slivers), takes the
largest 8-connected piece, spreads ``n`` waypoints over it by farthest-point sampling (starting
from the lowest, then leftmost skeleton cell) and orders them as a nearest-neighbour chain.
No randomness: the same map always gives the same route.
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage as ndi
from skimage.morphology import skeletonize

from placement.candidates import navigable_mask
from placement.occupancy import OccupancyMap
from plumbing.errors import InputError


def corridor_route(
    occ: OccupancyMap,
    n: int = 60,
    min_half_width_m: float = 0.35,
    max_half_width_m: float = 1.25,
) -> np.ndarray:
    """``(n, 2)`` waypoints in metres along the map's corridors."""
    free = navigable_mask(occ)
    lab, k = ndi.label(free)
    if k == 0:
        raise InputError(occ.source, "the map has no navigable free space")
    biggest = np.argmax(np.bincount(lab.ravel())[1:]) + 1
    free = lab == biggest
    dist = ndi.distance_transform_edt(free) * occ.resolution
    skel = skeletonize(free) & (dist >= min_half_width_m) & (dist <= max_half_width_m)
    slab, sk = ndi.label(skel, structure=np.ones((3, 3), bool))
    if sk == 0:
        raise InputError(occ.source, "found no corridor centre lines")
    skel = slab == (np.argmax(np.bincount(slab.ravel())[1:]) + 1)
    rr, cc = np.nonzero(skel)  # row-major: first = lowest row, then leftmost
    pts = np.column_stack([rr, cc]).astype(np.float64)
    n = min(int(n), len(pts))
    chosen = [0]
    d = np.hypot(*(pts - pts[0]).T)
    for _ in range(n - 1):
        i = int(np.argmax(d))
        chosen.append(i)
        d = np.minimum(d, np.hypot(*(pts - pts[i]).T))
    sel = pts[chosen]
    order = [0]
    left = set(range(1, len(sel)))
    while left:
        last = sel[order[-1]]
        nxt = min(left, key=lambda j: (np.hypot(*(sel[j] - last)), j))
        order.append(nxt)
        left.remove(nxt)
    sel = sel[order].astype(np.int64)
    x, y = occ.cell_to_world(sel[:, 0], sel[:, 1])
    return np.column_stack([x, y])


__all__ = ["corridor_route"]
