"""Offline half of the product: maps, sites, candidate marker poses, visibility grids,
patch scoring, the placement metaheuristics, the hallway generator and ``robot-place``.

``placement`` never imports ``runtime``; simulation-based scorers come in through the scorer
registry (:mod:`placement.scoring`).
"""

from placement.occupancy import FREE, OCCUPIED, UNKNOWN, OccupancyMap
from placement.placement_file import Marker, Placement, load_placement, resolve_placement_path
from placement.site import MarkerModel, Site, load_site

__all__ = [
    "FREE",
    "OCCUPIED",
    "UNKNOWN",
    "OccupancyMap",
    "Marker",
    "Placement",
    "load_placement",
    "resolve_placement_path",
    "MarkerModel",
    "Site",
    "load_site",
]
