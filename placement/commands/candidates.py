"""``robot-place candidates``: the candidate marker poses of a site (§4.2.1-4.2.2)."""

from __future__ import annotations

import math
from pathlib import Path

from placement.commands._common import add_subparser

EPILOG = """examples:
  robot-place candidates site.yaml                 # 15% sample, a table
  robot-place candidates placement/data/sites/ecs/site.yaml --sample 0.05 --json
"""


def register(subparsers) -> None:
    p = add_subparser(
        subparsers, "candidates", "list a site's candidate marker poses (wall edges)", EPILOG
    )
    p.add_argument("site", type=Path, help="site YAML")
    p.add_argument("--sample", type=float, default=0.15, help="fraction kept (default 0.15)")
    p.add_argument("--sample-seed", type=int, default=None, help="phase of the uniform sample")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=run)


def run(args) -> int:
    from placement.candidates import candidate_poses, edge_poses
    from placement.commands._common import check_fraction, print_json
    from placement.site import load_site

    site = load_site(args.site)
    frac = check_fraction(args.sample)
    all_edges = edge_poses(site.map)
    poses = candidate_poses(site.map, frac, seed=args.sample_seed)
    if args.json:
        print_json(
            {
                "site": str(args.site),
                "sample_fraction": frac,
                "edge_cells": len(all_edges),
                "count": len(poses),
                "candidates": [
                    {"x": round(float(x), 4), "y": round(float(y), 4), "theta": round(float(t), 6)}
                    for x, y, t in poses
                ],
            }
        )
        return 0
    print(
        f"{len(poses)} candidates ({frac:.0%} of {len(all_edges)} wall-edge cells) on {site.name}"
    )
    print(f"{'#':>5} {'x (m)':>9} {'y (m)':>9} {'theta (deg)':>11}")
    for i, (x, y, t) in enumerate(poses):
        print(f"{i:5d} {x:9.3f} {y:9.3f} {math.degrees(t):11.1f}")
    return 0
