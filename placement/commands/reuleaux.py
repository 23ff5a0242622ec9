"""``robot-place reuleaux``: check the Reuleaux-triangle formulas of §3.2.1 / App. B."""

from __future__ import annotations

from placement.commands._common import add_subparser

EPILOG = """Compares the real area (fine grid over the exact annulus-sector test) of the patch
seen by three markers at radius r_w around a waypoint with the printed area, the
derivation's area and the maximum-deviation bound.

examples:
  robot-place reuleaux --r-w 2.0                   # thesis marker: alpha 30 deg, r 0.7, R 4.5
  robot-place reuleaux --r-w 2.598 --alpha 180 --r 0 --json
"""


def register(subparsers) -> None:
    p = add_subparser(subparsers, "reuleaux", "numerical check of the Reuleaux formulas", EPILOG)
    p.add_argument("--r-w", type=float, default=2.0, help="marker circle radius (m)")
    p.add_argument("--alpha", type=float, default=30.0, help="sector half-angle (deg)")
    p.add_argument("--r", type=float, default=0.7, help="minimum range (m)")
    p.add_argument("--R", type=float, default=4.5, help="maximum range (m)")
    p.add_argument("--step", type=float, default=0.005, help="grid step (m)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=run)


def run(args) -> int:
    import math

    from placement.commands._common import print_json
    from placement.reuleaux import check
    from placement.site import MarkerModel
    from plumbing.errors import InputError

    if not 0 < args.alpha <= 180:
        raise InputError("<arg>", f"must be in (0, 180], got {args.alpha}", "--alpha")
    if not 0 <= args.r < args.R:
        raise InputError("<arg>", "need 0 <= r < R", "--r")
    if not args.r <= args.r_w <= args.R:
        raise InputError("<arg>", f"must be in [r, R] = [{args.r}, {args.R}]", "--r-w")
    if not 1e-4 <= args.step <= 0.1:
        raise InputError("<arg>", "must be in [0.0001, 0.1] m", "--step")
    c = check(MarkerModel(alpha=math.radians(args.alpha), r=args.r, R=args.R), args.r_w, args.step)
    if args.json:
        print_json(c.to_dict())
        return 0
    print(f"alpha {c.alpha_deg:g} deg, r {c.r:g} m, R {c.R:g} m, r_w {c.r_w:g} m")
    print(f"  real overlap area (grid)     {c.numeric_area:9.4f} m2  (+-{c.numeric_area_err:.4f})")
    print(f"  three-disk overlap (exact)   {c.disk_overlap_area:9.4f} m2  (no sector clipping)")
    print(f"  printed 1/2(pi-V3)((1-1/V3)(R-r_w))^2 {c.printed_area:9.4f} m2")
    print(f"  derivation 1/2(pi-V3)w^2     {c.derived_area:9.4f} m2")
    print(f"  max deviation (grid)         {c.numeric_max_deviation:9.4f} m")
    print(f"  printed d=(R-r_w)/(V3-1)     {c.printed_max_deviation:9.4f} m")
    return 0
