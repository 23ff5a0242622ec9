"""Sites for the simulator when no placement is given.

``robot-sim create`` defaults to the bundled placement ``cd.yaml``.  Until that exists (or when
it cannot be loaded) it falls back to the bundled ECS site without markers, and finally to
:func:`corridor_site`, a plain 12 m x 2 m corridor built in memory.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from placement.ecs import BUNDLED_DIR as ECS_DIR
from placement.occupancy import OccupancyMap
from placement.site import MarkerModel, Site, load_site
from plumbing.errors import InputError

if TYPE_CHECKING:
    from placement.placement_file import Placement

DEFAULT_PLACEMENT = "cd.yaml"


def corridor_site(length_m: float = 12.0, width_m: float = 2.0, res: float = 0.05) -> Site:
    """A straight corridor with 0.1 m walls, the robot at its left end heading +x."""
    wall = 2
    cols = int(round(length_m / res)) + 2 * wall
    rows = int(round(width_m / res)) + 2 * wall
    free = np.zeros((rows, cols), dtype=bool)
    free[wall:-wall, wall:-wall] = True
    occ = OccupancyMap.from_free_mask(free, res, (0.0, 0.0), "<corridor>")
    y = wall * res + width_m / 2.0
    wps = np.array([[1.0, y], [length_m - 1.0, y]])
    return Site("corridor", occ, wps, (1.0, y, 0.0), MarkerModel())


def default_site_and_placement(
    placement: str | None = None, site: str | None = None
) -> tuple[Site, Placement | None, str]:
    """(site, placement or None, description) for the CLI.

    An explicit ``placement`` or ``site`` must load (errors propagate as InputError); the
    default placement silently falls back as the module docstring says.
    """
    from placement.placement_file import load_placement

    if placement is not None:
        p = load_placement(placement)
        return p.site, p, f"placement {p.path}"
    if site is not None:
        s = load_site(site)
        return s, None, f"site {s.path} (no markers)"
    try:
        p = load_placement(DEFAULT_PLACEMENT)
        return p.site, p, f"placement {p.path}"
    except InputError:
        pass
    cand = ECS_DIR / "site.yaml"
    if cand.is_file():
        try:
            s = load_site(cand)
            return s, None, f"site {s.path} (no markers; bundled {DEFAULT_PLACEMENT} missing)"
        except InputError:
            pass
    return corridor_site(), None, "built-in 12 m corridor (no bundled site found)"


__all__ = ["corridor_site", "default_site_and_placement"]
