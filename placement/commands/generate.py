"""``robot-place generate``: a random hallway site (thesis §4.2), seeded by map ID."""

from __future__ import annotations

from pathlib import Path

from placement.commands._common import add_subparser

EPILOG = """examples:
  robot-place generate --seed 7 -o map007.yaml     # writes map007.yaml + map007_map.yaml/.pgm
  robot-place generate --seed 0 -o m0.yaml --json
"""


def register(subparsers) -> None:
    p = add_subparser(subparsers, "generate", "generate a random hallway site (§4.2)", EPILOG)
    p.add_argument("--seed", type=int, required=True, help="map ID (0..29 are the sweep's maps)")
    p.add_argument("-o", "--output", type=Path, required=True, help="site YAML to write")
    p.add_argument("--json", action="store_true", help="print a JSON summary")
    p.set_defaults(func=run)


def run(args) -> int:
    from placement.commands._common import print_json, save_site_atomic
    from placement.hallway import generate_site
    from plumbing.errors import InputError

    if args.seed < 0:
        raise InputError("<arg>", f"must be a non-negative map ID, got {args.seed}", "--seed")
    site = save_site_atomic(generate_site(args.seed), args.output)
    info = {
        "site": str(args.output),
        "map_id": args.seed,
        "waypoints": len(site.waypoints),
        "cells": list(site.map.shape),
        "resolution": site.map.resolution,
    }
    if args.json:
        print_json(info)
    else:
        print(
            f"wrote {args.output}: map {args.seed}, {info['waypoints']} waypoints, "
            f"{site.map.shape[1]}x{site.map.shape[0]} cells of {site.map.resolution} m"
        )
    return 0
