"""Where a marker's printed tag really is: on the wall face behind its placement pose.

A placement gives each marker the pose of a free wall-edge cell and the wall's outward normal
(thesis §3.2).  The sheet is stuck on the wall itself, so its centre lies up to a cell behind
that pose.  The geometric models measure the distance to the sheet, so they use the wall face:
from the pose, step against the normal until the first non-free cell (at most ``max_snap_m``,
0.30 m, the simulator's renderer does the same), 2 mm in front of it.  Without a wall within
reach the pose itself is used.
"""

from __future__ import annotations

import math

import numpy as np

from placement.occupancy import FREE


def tag_centres(occ, markers, max_snap_m: float = 0.30) -> np.ndarray:
    """(M, 2) world x, y of each marker's sheet centre (see the module doc)."""
    out = np.zeros((len(markers), 2))
    step = occ.resolution / 8.0
    n_steps = int(math.ceil(max_snap_m / step))
    for k, m in enumerate(markers):
        x, y, th = float(m.x), float(m.y), float(m.theta)
        dx, dy = -math.cos(th), -math.sin(th)
        t_hit = None
        for i in range(1, n_steps + 1):
            t = i * step
            r, c = occ.world_to_cell(x + dx * t, y + dy * t)
            r, c = int(r), int(c)
            if not (0 <= r < occ.shape[0] and 0 <= c < occ.shape[1]) or occ.state[r, c] != FREE:
                t_hit = t
                break
        if t_hit is None:
            out[k] = (x, y)
        else:
            t = max(0.0, t_hit - step / 2.0 - 0.002)
            out[k] = (x + dx * t, y + dy * t)
    return out
