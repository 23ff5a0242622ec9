"""A small straight-corridor site with a few markers, written to disk, for fast runs.

The tests and the quick benchmark use it: the ECS site's legs are 2.3-4 m long, a whole
simulated run takes minutes of simulated time, and most runtime behaviour (drivers, faults,
recording, determinism) shows on a 2-waypoint route just as well.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import yaml

from placement.occupancy import OccupancyMap
from placement.site import MarkerModel, Site

WALL_CELLS = 2


def write_short_site(
    folder: str | Path,
    length_m: float = 4.0,
    width_m: float = 1.6,
    route_x: tuple[float, ...] = (0.8, 2.6),
    marker_ids: tuple[int, ...] = (5, 9),
    res: float = 0.05,
) -> Path:
    """Write ``site.yaml`` (+ map) and ``placement.yaml`` into ``folder``; returns the placement.

    Markers alternate between the two walls, evenly spaced along the corridor, facing in.
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    cols = int(round(length_m / res)) + 2 * WALL_CELLS
    rows = int(round(width_m / res)) + 2 * WALL_CELLS
    free = np.zeros((rows, cols), dtype=bool)
    free[WALL_CELLS:-WALL_CELLS, WALL_CELLS:-WALL_CELLS] = True
    occ = OccupancyMap.from_free_mask(free, res, (0.0, 0.0), "<short corridor>")
    y_mid = WALL_CELLS * res + width_m / 2.0
    wps = np.array([[x, y_mid] for x in route_x])
    site = Site("short-corridor", occ, wps, (wps[0, 0], y_mid, 0.0), MarkerModel())
    site_path = site.save(folder / "site.yaml")
    y_lo = WALL_CELLS * res + 0.5 * res
    y_hi = WALL_CELLS * res + width_m - 0.5 * res
    markers = []
    n = len(marker_ids)
    for k, tag in enumerate(marker_ids):
        x = WALL_CELLS * res + length_m * (k + 1) / (n + 1)
        low = k % 2 == 0
        markers.append(
            {
                "id": int(tag),
                "x": round(x, 4),
                "y": round(y_lo if low else y_hi, 4),
                "theta": round(np.pi / 2 if low else -np.pi / 2, 6),
            }
        )
    placement = {
        "site": site_path.name,
        "markers": markers,
        "provenance": {"algorithm": "manual", "note": "short test corridor"},
    }
    out = folder / "placement.yaml"
    out.write_text(yaml.safe_dump(placement, sort_keys=False), encoding="utf-8")
    return out
