"""``robot-place render``: a PNG of a placement, like thesis figs. 3.7 and 5.4."""

from __future__ import annotations

from pathlib import Path

from placement.commands._common import add_subparser

EPILOG = """examples:
  robot-place render cd.yaml -o cd.png             # bundled ECS coordinate-descent placement
  robot-place render my.yaml -o my.png --candidates 0.05
"""


def register(subparsers) -> None:
    p = add_subparser(subparsers, "render", "draw a placement: grids, patches, waypoints", EPILOG)
    p.add_argument("placement", help="placement YAML (a path, or a bundled name like cd.yaml)")
    p.add_argument("-o", "--output", type=Path, required=True, help="PNG to write")
    p.add_argument("--dpi", type=int, default=110, help="image resolution, 20..600 (default 110)")
    p.add_argument("--no-patches", action="store_true", help="do not colour the patches")
    p.add_argument(
        "--candidates",
        type=float,
        default=None,
        metavar="F",
        help="also dot the candidate poses sampled at fraction F",
    )
    p.set_defaults(func=run)


def run(args) -> int:
    from placement.commands._common import check_fraction, check_output_dir
    from placement.placement_file import load_placement
    from placement.render import render_placement
    from plumbing.errors import InputError

    if args.output.suffix.lower() != ".png":
        raise InputError(args.output, "the output must be a .png file", "-o")
    if not 20 <= args.dpi <= 600:
        raise InputError("<arg>", f"must be in 20..600, got {args.dpi}", "--dpi")
    check_output_dir(args.output)
    placement = load_placement(args.placement)
    cands = None
    if args.candidates is not None:
        from placement.candidates import candidate_poses

        cands = candidate_poses(placement.site.map, check_fraction(args.candidates, "--candidates"))
    render_placement(
        placement, args.output, dpi=args.dpi, show_patches=not args.no_patches, candidates=cands
    )
    print(f"wrote {args.output}")
    return 0
