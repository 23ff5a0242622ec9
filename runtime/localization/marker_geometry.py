"""Where a marker's printed tag really is: on the wall face behind its placement pose.

A placement gives each marker the pose of a free wall-edge cell and the wall's outward normal
(thesis §3.2).  The sheet is stuck on the wall itself, so its centre lies up to a cell behind
that pose.  The geometric models measure the distance to the sheet, so they use the wall face,
and the simulator's renderer draws the sheet there (:func:`tag_centres` is the one rule both
use): from ``rays`` points across the sheet's width, step against the normal until the first
non-free cell (at most ``max_snap_m``, 0.30 m); the sheet goes onto the front-most face any of
them hits, 2 mm in front of it.  A point that starts inside a wall (the sheet's edge over a
corner) finds no face; without a face within reach the pose itself is used.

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
) -> np.ndarray:
    """(M, 2) world x, y of each marker's sheet centre (see the module doc); ``tag_size``
    is the site's (``site.marker_model.tag_size``): the sheet's width sets the points."""
    out = np.zeros((len(markers), 2))
    step = occ.resolution / 8.0
    n_steps = int(math.ceil(max_snap_m / step))
    k_rays = max(1, int(rays))
    offsets = [0.0] if k_rays == 1 else list(np.linspace(-0.5, 0.5, k_rays) * float(tag_size))

    def free(x: float, y: float) -> bool:
        r, c = occ.world_to_cell(x, y)
        r, c = int(r), int(c)
        return 0 <= r < occ.shape[0] and 0 <= c < occ.shape[1] and occ.state[r, c] == FREE

    for k, m in enumerate(markers):
        x, y, th = float(m.x), float(m.y), float(m.theta)
        dx, dy = -math.cos(th), -math.sin(th)
        rx, ry = -math.sin(th), math.cos(th)  # along the sheet
        hits = []
        for u in offsets:
            px, py = x + u * rx, y + u * ry
            if not free(px, py):
                continue  # this part of the sheet is over a corner: no face to find
            for i in range(1, n_steps + 1):
                t = i * step
                if not free(px + dx * t, py + dy * t):
                    hits.append(t)
                    break
        if not hits:
            out[k] = (x, y)
        else:
            t = max(0.0, min(hits) - step / 2.0 - 0.002)
            out[k] = (x + dx * t, y + dy * t)
    return out
