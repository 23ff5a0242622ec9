"""Where a marker's printed tag really is: on the wall face behind its placement pose.

A placement gives each marker the pose of a free wall-edge cell and the wall's outward normal
(thesis §3.2).  The sheet is stuck on the wall itself, so its centre lies up to a cell behind
that pose.  The geometric models measure the distance to the sheet, so they use the wall face,
and the simulator's renderer draws the sheet there (:func:`tag_centres` is the one rule both
use): from ``rays`` points across the sheet's width, step against the normal until the first
non-free cell (at most ``max_snap_m``, 0.30 m); the sheet goes onto the front-most face any of
them hits, 2 mm in front of it.  A point that starts inside a wall (the sheet's edge over a
corner) steps *along* the normal to where it leaves the wall, and that face counts too: the
sheet comes forward until no part of it is inside a wall (``clear``).  Without a face within
reach the pose itself is used.

Why forward: a sheet turned 45° in a concave corner spans it like a chord, its edges touching
the two walls, its centre about 4 cm *in front of* the corner cell's pose (0.155 m tag, 5 cm
cells).  Searched backwards only (``clear=False``, the rule until 2026-12-25), its edges sank
into the walls beside it and the renderer hid 60 % of the tag, while the filter and the fast
sensor took it as fully visible (``docs/fast-engine.md``).

Why across the width: a SLAM map's walls are ragged by a cell, and a sheet taped to a wall lies
on its surface, where no part of the wall it is taped to hides it.  Searched from the centre
alone (``rays=1``, the rule before 2026-12-24 night) the sheet sank into a recess, and the
renderer's cell beside it hid part of it (on the ACES site robot-run read 47 of 87 sightings the
detection table predicts; ``docs/fast-engine.md``).
"""

from __future__ import annotations

import math

import numpy as np

from placement.occupancy import FREE

SNAP_RAYS = 5  # points across the sheet's width searched for its wall face
MAX_SNAP_M = 0.30


def tag_centres(
    occ,
    markers,
    max_snap_m: float = MAX_SNAP_M,
    *,
    tag_size: float,
    rays: int = SNAP_RAYS,
    clear: bool = True,
) -> np.ndarray:
    """(M, 2) world x, y of each marker's sheet centre (see the module doc); ``tag_size``
    is the site's (``site.marker_model.tag_size``): the sheet's width sets the points.
    ``clear``: points inside a wall bring the sheet forward out of it (module doc)."""
    out = np.zeros((len(markers), 2))
    step = occ.resolution / 8.0
    n_steps = int(math.ceil(max_snap_m / step))
    k_rays = max(1, int(rays))
    offsets = [0.0] if k_rays == 1 else list(np.linspace(-0.5, 0.5, k_rays) * float(tag_size))

    def free(x: float, y: float) -> bool:
        r, c = occ.world_to_cell(x, y)
        r, c = int(r), int(c)
        return 0 <= r < occ.shape[0] and 0 <= c < occ.shape[1] and occ.state[r, c] == FREE

    def face(px: float, py: float, ux: float, uy: float) -> float | None:
        """Distance along (ux, uy) from (px, py) to where free space starts or ends: found in
        steps of ``step``, then bisected to 0.1 mm (``clear``'s rule; else the step's middle,
        the rule recordings before it replay with)."""
        start = free(px, py)
        for i in range(1, n_steps + 1):
            t = i * step
            if free(px + ux * t, py + uy * t) != start:
                if not clear:
                    return t - step / 2.0
                lo, hi = t - step, t
                while hi - lo > 1e-4:
                    mid = (lo + hi) / 2.0
                    if free(px + ux * mid, py + uy * mid) == start:
                        lo = mid
                    else:
                        hi = mid
                return lo if start else hi  # the side that keeps the point free
        return None

    for k, m in enumerate(markers):
        x, y, th = float(m.x), float(m.y), float(m.theta)
        dx, dy = -math.cos(th), -math.sin(th)
        rx, ry = -math.sin(th), math.cos(th)  # along the sheet
        faces = []  # per point: its wall face behind the pose (< 0: in front of it)
        forward = False
        for u in offsets:
            px, py = x + u * rx, y + u * ry
            if free(px, py):
                f = face(px, py, dx, dy)
            elif clear:  # this part is inside a wall: where does it leave it, forwards?
                g = face(px, py, -dx, -dy)
                f = None if g is None else -g
                forward = forward or f is not None
            else:
                continue  # the rule before clear: this part stays over the corner
            if f is not None:
                faces.append(f)
        if not faces:
            out[k] = (x, y)
        else:
            t = min(faces) - 0.002  # 2 mm in front of the front-most face
            if not forward:
                t = max(0.0, t)
            out[k] = (x + dx * t, y + dy * t)
    return out
