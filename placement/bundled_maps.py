"""The real occupancy-grid maps that ship with the package (``placement/data/maps/``).

Five maps in ROS map_server format, each a PGM with its YAML beside it: three SLAM maps of real
buildings (Intel Research Lab, ACES, MIT CSAIL; Freiburg slamEvaluation datasets, CC-BY 1.0)
and two simulated warehouses from nav2_bringup (depot, warehouse; Apache-2.0). Their sources
and licences are in ``placement/data/maps/README.md``. Tests and benchmarks read these copies,
so the real-map cases run on every machine.
"""

from __future__ import annotations

from pathlib import Path

MAPS_DIR = Path(__file__).parent / "data" / "maps"
ROUTES_DIR = Path(__file__).parent / "data" / "routes"
NAMES = ("intel", "aces", "csail", "depot", "warehouse")


def bundled_map(name: str) -> Path:
    """Path of the bundled map's YAML, e.g. ``bundled_map("aces")``."""
    if name not in NAMES:
        raise KeyError(f"no bundled map {name!r}; choose one of {', '.join(NAMES)}")
    return MAPS_DIR / f"{name}.yaml"


def bundled_route(name: str) -> Path:
    """Path of a bundled route CSV for ``robot-place site``, e.g. ``bundled_route("aces-u")``:
    a U through the ACES building (west hallway east, the middle corridor south, the south
    hallway east; 17 route points, 54.9 m)."""
    path = ROUTES_DIR / f"{name}.csv"
    if not path.is_file():
        names = sorted(p.stem for p in ROUTES_DIR.glob("*.csv"))
        raise KeyError(f"no bundled route {name!r}; choose one of {', '.join(names)}")
    return path


def bundled_maps() -> list[Path]:
    """Every bundled map's YAML, in :data:`NAMES` order."""
    return [bundled_map(n) for n in NAMES]
