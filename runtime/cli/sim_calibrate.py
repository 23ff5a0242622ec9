"""``robot-sim calibrate``: detection-rate maps of the simulated cameras vs the thesis (§3.3.4)."""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
from pathlib import Path

from plumbing.errors import InputError

EPILOG = """examples:
  robot-sim calibrate                       # full grid (minutes), prints the maps, saves table
  robot-sim calibrate --json --plot cal.png
  robot-sim calibrate --quick --no-save     # coarse grid, a quick look
  robot-sim calibrate --validate 60 --json  # how well the saved table fits fresh renders

The full grid is distances 0.3-6 m (0.1 m steps to 1 m, then 0.25 m) x view angles -80..80
(10 degree steps) x both camera models, 6 frames per point (half artificial, half natural
light).  The estimate (alpha, r, R) is compared with the thesis's 30 deg, 0.7 m, 4.5 m.
The table (placement/data/detection_table.npz by default) is the fast sensor model.
--validate N renders N random (distance, view angle) points per camera model off the grid
(--frames each, default 6) and compares the read rates with the table's probabilities.
"""

QUICK_DISTANCES = (0.5, 0.7, 0.9, 1.5, 2.5, 3.5, 4.0, 4.5, 5.5)
QUICK_ANGLES = (-60, -40, -20, 0, 20, 40, 60)


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "calibrate",
        help="detection-rate maps of the rendered cameras, annulus sector estimate, table",
        description="Render a tag over a grid of distances and view angles in front of each "
        "camera model, run the real detector, print the detection-rate maps (thesis fig. "
        "3.16), estimate the annulus sector and save the detection-probability table.",
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.add_argument("--quick", action="store_true", help="coarse grid, 2 frames per point")
    p.add_argument("--frames", type=int, help="frames per grid point (default 6; quick 2)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--p", type=float, default=0.5, help="detection rate bounding the sector")
    p.add_argument(
        "--alpha-coverage",
        type=float,
        default=None,
        help="share of [r, R] over which alpha must hold (default 0.9)",
    )
    p.add_argument("--tag-height", type=float, default=None, help="tag centre height, m")
    p.add_argument("--table", default=None, help="where to save the table (.npz)")
    p.add_argument("--no-save", action="store_true", help="do not save the table")
    p.add_argument("--plot", default="calibration.png", help="PNG of the maps ('' for none)")
    p.add_argument(
        "--validate",
        type=int,
        metavar="N",
        help="check the saved table on N random points per model instead of calibrating",
    )
    p.set_defaults(func=run)


def _check_output(path: Path, field: str) -> None:
    if path.is_dir():
        raise InputError(path, "is a directory, not a file", field)
    parent = path.absolute().parent
    if not parent.is_dir():
        raise InputError(path, f"folder {parent} does not exist", field)
    if not os.access(parent, os.W_OK | os.X_OK):
        raise InputError(path, f"folder {parent} is not writable", field)


def run(args) -> int:
    from placement.detection_table import DEFAULT_PATH
    from runtime.sim.calibrate import (
        CalibrationConfig,
        calibrate,
        format_maps,
        plot_maps,
        stderr_progress,
    )

    if not 0 <= args.seed < 2**31:  # numpy refuses negative seeds (a traceback, before)
        raise InputError("<arg>", f"must be in 0..{2**31 - 1}, got {args.seed}", "seed")
    kw = {"seed": args.seed}
    if args.quick:
        kw.update(distances=QUICK_DISTANCES, angles_deg=QUICK_ANGLES, frames=2)
    if args.frames is not None:
        if not 1 <= args.frames <= 200:
            raise InputError("<arg>", f"must be 1..200, got {args.frames}", "frames")
        kw["frames"] = args.frames
    if not 0.0 < args.p < 1.0:
        raise InputError("<arg>", f"must be in (0, 1), got {args.p}", "p")
    kw["p"] = args.p
    if args.alpha_coverage is not None:
        if not 0.0 < args.alpha_coverage <= 1.0:
            raise InputError(
                "<arg>", f"must be in (0, 1], got {args.alpha_coverage}", "alpha-coverage"
            )
        kw["alpha_coverage"] = args.alpha_coverage
    if args.tag_height is not None:
        if not (math.isfinite(args.tag_height) and 0.0 <= args.tag_height <= 3.0):
            raise InputError("<arg>", f"must be 0..3 m, got {args.tag_height}", "tag-height")
        kw["tag_height"] = args.tag_height
    table_path = Path(args.table) if args.table else DEFAULT_PATH
    if args.validate is not None:
        return _validate(args, table_path)
    if args.plot and Path(args.plot).suffix.lower() != ".png":
        raise InputError(args.plot, "the plot must be a .png file", "plot")
    # The outputs are checked now, not after minutes of rendering.
    if not args.no_save:
        _check_output(table_path, "table")
    if args.plot:
        _check_output(Path(args.plot), "plot")
    cfg = CalibrationConfig(**kw)
    res = calibrate(cfg, progress=stderr_progress)
    if not args.no_save:
        res.table().save(table_path)
    if args.plot:
        plot_maps(res, args.plot)
    if args.json:
        d = res.to_json()
        d["table"] = None if args.no_save else str(table_path)
        d["plot"] = args.plot or None
        print(json.dumps(d))
    else:
        print(format_maps(res))
        if not args.no_save:
            print(f"table: {table_path}")
        if args.plot:
            print(f"plot: {args.plot}")
    sys.stdout.flush()
    return 0


def _validate(args, table_path: Path) -> int:
    from placement.detection_table import DetectionTable
    from runtime.sim.calibrate import stderr_progress, validate

    if not 1 <= args.validate <= 10_000:
        raise InputError("<arg>", f"must be 1..10000, got {args.validate}", "validate")
    table = DetectionTable.load(table_path)
    res = validate(table, args.validate, args.frames or 6, args.seed + 1, progress=stderr_progress)
    res["table"] = str(table_path)
    if args.json:
        print(json.dumps(res))
        return 0
    print(f"{table_path}: {args.validate} points per model, {res['frames']} frames each")
    for name, st in [*res["models"].items(), ("pooled", res["pooled"])]:
        print(
            f"  {name:<8} |p - rate| {st['mae']:.3f}"
            f" (sampling alone {st['mae_from_sampling_alone']:.3f})"
            f", Brier {st['brier']:.3f} (no skill {st['brier_no_skill']:.3f})"
        )
    print("  reliability (pooled): p bin, mean p, read rate, frames")
    for r in res["pooled"]["reliability"]:
        lo, hi = r["p_bin"]
        print(f"    {lo:.1f}-{hi:.1f}  {r['mean_p']:.3f}  {r['read_rate']:.3f}  {r['frames']}")
    return 0
