"""``rctag``: render, print, detect and evaluate RCTag fiducial markers (thesis §3.3).

Bad input ends in one line ``SOURCE: FIELD: PROBLEM`` on stderr and exit status 2; outputs are
written atomically.  ``detect`` reports a bad image and goes on with the others, then exits 2.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

from codec import cli_calibrate
from codec.detection import DETECTOR_FAMILIES
from codec.image_input import quiet_opencv
from plumbing.cli_parser import OneLineParser
from plumbing.errors import InputError, one_line

EPILOG = """examples:
  rctag demo                                   # render, warp into a photo, detect
  rctag render 42 -o tag42.png --size 600
  rctag sheet 42 123 -o tags.pdf               # letter pages, one tag each
  rctag detect frame1.png frame2.jpg --json
  rctag detect frame.png --family apriltag36h11
  rctag codes                                  # bad-code count and histogram (fig. 3.10)
  rctag synth /tmp/set --distances 0.5 1 2 3 4 5 --angles -60 -30 0 30 60
  rctag tune /tmp/set --plot tune.png
  rctag visibility /tmp/set --rate 0.9 --plot vis.png
  rctag bench --json
  rctag calibrate-camera shots/*.png -o cam0.yaml --cols 9 --rows 6 --square-m 0.025
"""


def _int_arg(text: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None


def _check_range(value: float, lo: float, hi: float, field: str, unit: str = "") -> float:
    """``value`` when it is finite and in ``[lo, hi]``; an InputError line otherwise."""
    if not (math.isfinite(value) and lo <= value <= hi):  # NaN fails every comparison
        raise InputError("<arg>", f"must be {lo:g}..{hi:g}{unit}, got {value}", field)
    return value


def _check_output_file(path: str | Path, field: str = "output") -> Path:
    """An output path that is not a directory or a device (it may exist: it is replaced)."""
    from plumbing.atomic import check_replaceable

    return check_replaceable(path, field)


def _write_image_or_fail(path: str | Path, image) -> Path:
    from plumbing.atomic import write_image

    out = _check_output_file(path)
    try:
        return write_image(out, image)
    except OSError as exc:
        raise InputError(out, f"cannot write: {exc.strerror or exc}", "output") from None


def build_parser() -> argparse.ArgumentParser:
    fmt = argparse.RawDescriptionHelpFormatter
    p = OneLineParser(prog="rctag", description=__doc__, epilog=EPILOG, formatter_class=fmt)
    sub = p.add_subparsers(dest="cmd", required=True, parser_class=OneLineParser)

    r = sub.add_parser(
        "render", help="render one tag as PNG", epilog="example: rctag render 42 -o t.png"
    )
    r.add_argument("id", type=_int_arg)
    r.add_argument("-o", "--output", help="output image (default rctag_ID.png)")
    r.add_argument(
        "--size", type=_int_arg, default=600, help="black square side in px (default 600)"
    )
    r.add_argument(
        "--quiet-zone", type=float, default=2.0, help="white margin in cells (default 2)"
    )
    r.add_argument("--family", choices=("rctag", "apriltag36h11"), default="rctag")

    s = sub.add_parser(
        "sheet",
        help="printable letter pages (PDF or 300 dpi PNG)",
        epilog="example: rctag sheet 42 123 -o tags.pdf",
    )
    s.add_argument("ids", type=_int_arg, nargs="+")
    s.add_argument("-o", "--output", required=True, help="FILE.pdf or FILE.png")
    s.add_argument(
        "--width-cm", type=float, default=15.5, help="printed black square (default 15.5)"
    )

    d = sub.add_parser(
        "detect", help="detect tags in images", epilog="example: rctag detect a.png --json"
    )
    d.add_argument("images", nargs="+")
    d.add_argument("--family", choices=DETECTOR_FAMILIES.declared(), default="rctag")
    d.add_argument("--profile", choices=("MLC3000", "LC310"), default=None)
    d.add_argument("--strict", action="store_true", help="accept no corrected bytes/bits")
    d.add_argument("--json", action="store_true", help="one JSON object per image")
    d.add_argument("--camera", help="fx,fy,cx,cy: with --tag-size, adds the pose (IPPE square)")
    d.add_argument("--tag-size", type=float, help="black square side (m) for the pose")

    c = sub.add_parser(
        "codes",
        help="valid/bad code counts and the distance histogram",
        epilog="example: rctag codes --json",
    )
    c.add_argument("--json", action="store_true")

    y = sub.add_parser(
        "synth",
        help="write a synthetic labelled folder (labels.csv + PNGs)",
        epilog="example: rctag synth /tmp/set --distances 1 2 3 --angles 0 30",
    )
    y.add_argument("folder")
    y.add_argument("--distances", type=float, nargs="+", default=[0.5, 1.0, 2.0, 3.0, 4.0, 5.0])
    y.add_argument(
        "--angles", type=float, nargs="+", default=[-60, -45, -30, -15, 0, 15, 30, 45, 60]
    )
    y.add_argument("--per", type=_int_arg, default=3, help="images per (distance, angle)")
    y.add_argument("--empty", type=_int_arg, default=0, help="tag-free images to add")
    y.add_argument("--seed", type=_int_arg, default=0)
    y.add_argument("--harsh", type=float, default=1.0, help="degradation strength (default 1)")

    t = sub.add_parser(
        "tune",
        help="sweep sigma, t_w, t_c over a labelled folder (fig. 3.13)",
        epilog="example: rctag tune /tmp/set --plot tune.png",
    )
    t.add_argument("folder")
    t.add_argument("--plot", default="rctag_tune.png", help="PNG output (default rctag_tune.png)")
    t.add_argument("--threshold", choices=("image", "tag"), default="image")
    t.add_argument("--json", action="store_true")

    v = sub.add_parser(
        "visibility",
        help="estimate the annulus sector (alpha, r, R)",
        epilog="example: rctag visibility /tmp/set --rate 0.9",
    )
    v.add_argument("folder")
    v.add_argument("--rate", type=float, default=0.9, help="detection rate to hold (default 0.9)")
    v.add_argument("--profile", choices=("MLC3000", "LC310"), default=None)
    v.add_argument("--plot", default="rctag_visibility.png")
    v.add_argument("--json", action="store_true")

    b = sub.add_parser(
        "bench",
        help="rctag vs cv2.aruco AprilTag 36h11 on the same frames",
        epilog="example: rctag bench --quick --json",
    )
    b.add_argument("--reps", type=_int_arg, default=2, help="frames per (width, angle) cell")
    b.add_argument("--empty", type=_int_arg, default=40, help="tag-free frames")
    b.add_argument("--harsh", type=float, default=0.7)
    b.add_argument("--quick", action="store_true", help="a small subset (smoke test)")
    b.add_argument("--json", action="store_true")

    m = sub.add_parser(
        "demo",
        help="render a tag, warp it into a real photo, detect it",
        epilog="example: rctag demo --id 42 --distance 2 --angle 45 -o demo.png",
    )
    m.add_argument("--id", type=_int_arg, default=42)
    m.add_argument("--distance", type=float, default=1.2)
    m.add_argument("--angle", type=float, default=30.0)
    m.add_argument("--background", default="astronaut", help="a skimage.data photo name")
    m.add_argument("-o", "--output", help="write the annotated frame as PNG")
    m.add_argument("--json", action="store_true")
    cli_calibrate.add_parser(sub)
    return p


def _cmd_render(a: argparse.Namespace) -> int:
    from codec.render import render, render_apriltag

    fn = render if a.family == "rctag" else render_apriltag
    out = _check_output_file(a.output or f"{a.family}_{a.id}.png")
    img = fn(a.id, a.size, quiet_zone=a.quiet_zone)  # raises InputError before any file exists
    _write_image_or_fail(out, img)
    print(out)
    return 0


def _cmd_sheet(a: argparse.Namespace) -> int:
    from codec.sheet import write_sheet

    _check_output_file(a.output)
    for p in write_sheet(a.ids, a.output, a.width_cm):
        print(p)
    return 0


def _camera(text: str):
    import numpy as np

    try:
        fx, fy, cx, cy = (float(v) for v in text.split(","))
    except ValueError:
        raise InputError("<arg>", f"expected fx,fy,cx,cy, got {text!r}", "camera") from None
    if not all(math.isfinite(v) for v in (fx, fy, cx, cy)) or fx <= 0 or fy <= 0:
        raise InputError("<arg>", f"fx, fy must be > 0 and all finite, got {text!r}", "camera")
    return np.array([[fx, 0, cx], [0, fy, cy], [0, 0, 1]], dtype=float)


def _cmd_detect(a: argparse.Namespace) -> int:
    from codec.detection import Detector
    from codec.image_input import load_image

    det = Detector(a.family, profile=a.profile, strict=a.strict)
    k = _camera(a.camera) if a.camera else None
    if (k is None) != (a.tag_size is None):
        raise InputError("<arg>", "--camera and --tag-size go together", "camera")
    if a.tag_size is not None:
        _check_range(a.tag_size, 1e-3, 10.0, "tag-size", " m")
    failed = 0
    for path in a.images:
        try:
            img = load_image(path)
            dets = det.detect(img, camera_matrix=k, tag_size=a.tag_size, source=path)
        except InputError as err:
            print(str(err), file=sys.stderr)
            failed += 1
            continue
        if a.json:
            print(json.dumps({"image": path, "detections": [d.to_json() for d in dets]}))
        else:
            shown = one_line(path)  # a file name may hold a newline: one line per detection
            if not dets:
                print(f"{shown}: no tags")
            for d in dets:
                cs = " ".join(f"({x:.1f},{y:.1f})" for x, y in d.corners)
                print(
                    f"{shown}: {d.family} {d.tag_id} corners {cs} corrected {d.corrected_bytes} "
                    f"quality {d.quality:.0f}"
                )
        sys.stdout.flush()
    if failed and len(a.images) > 1:  # one bad image: its own line says it all
        print(
            f"rctag detect: {failed} of {len(a.images)} image(s) could not be read", file=sys.stderr
        )
    if failed:
        return 2
    return 0


def _cmd_codes(a: argparse.Namespace) -> int:
    from codec.code_table import (
        BAD_DISTANCE,
        bad_ids,
        distance_histogram,
        pairwise_histogram,
        valid_ids,
    )

    hist = distance_histogram()
    pair = pairwise_histogram()
    out = {
        "ids": 4096,
        "valid": int(len(valid_ids())),
        "bad": int(len(bad_ids())),
        "bad_distance_max": BAD_DISTANCE,
        "min_distance_histogram": {str(k): v for k, v in hist.items()},
        "pairwise_valid_histogram": {str(k): v for k, v in pair.items()},
        "bad_ids": [int(i) for i in bad_ids()],
    }
    if a.json:
        print(json.dumps(out))
        return 0
    print(
        f"RCTag codes: {out['valid']} valid, {out['bad']} bad "
        f"(min Hamming distance <= {BAD_DISTANCE})"
    )
    print("minimum distance to any other code or rotation (all 4096 IDs):")
    for k, v in hist.items():
        print(f"  {k:2d}: {v:5d} {'#' * max(1, round(60 * v / 4096))}")
    print("distance between every pair of valid codes, in all 4 rotations (fig. 3.10):")
    top = max(pair.values())
    for k, v in pair.items():
        print(f"  {k:2d}: {v:9d} {'#' * round(60 * v / top)}")
    return 0


def _cmd_synth(a: argparse.Namespace) -> int:
    from codec.labels import make_labelled_set

    if not all(0.05 <= d <= 50 for d in a.distances):
        raise InputError("<arg>", "distances must be 0.05..50 m", "distances")
    if not all(-85 <= g <= 85 for g in a.angles):
        raise InputError("<arg>", "angles must be -85..85 deg", "angles")
    if a.per < 0 or a.empty < 0 or a.seed < 0:
        raise InputError("<arg>", "--per, --empty and --seed must be >= 0", "per")
    _check_range(a.harsh, 0.0, 3.0, "harsh")
    folder = Path(a.folder)
    if folder.exists() and not folder.is_dir():
        raise InputError(folder, "exists and is not a folder", "folder")
    n = len(a.distances) * len(a.angles) * a.per + a.empty
    if not 0 < n <= 100_000:
        raise InputError("<arg>", f"would write {n} images (allowed 1..100000)", "per")
    print(f"synth: writing {n} images to {a.folder}", file=sys.stderr)
    try:
        labels = make_labelled_set(folder, a.distances, a.angles, a.per, a.seed, a.harsh, a.empty)
    except OSError as exc:  # a read-only or full disk: the images are written one by one
        raise InputError(
            exc.filename or folder, f"cannot write: {exc.strerror}", "folder"
        ) from None
    print(f"{a.folder}: {len(labels)} images, labels.csv")
    return 0


def _cmd_tune(a: argparse.Namespace) -> int:
    from codec.labels import load_labelled_images
    from codec.tune import format_result, plot, tune

    _check_output_file(a.plot, "plot")  # before minutes of work
    labels, images = load_labelled_images(a.folder)
    res = tune(labels, images, threshold=a.threshold)
    plot(res, a.plot)
    res["plot"] = str(a.plot)
    print(json.dumps(res) if a.json else format_result(res) + f"\nplot: {a.plot}")
    return 0


def _cmd_visibility(a: argparse.Namespace) -> int:
    from codec.labels import load_labelled_images
    from codec.visibility import estimate, format_estimate, plot, rates

    if not 0 < a.rate <= 1:
        raise InputError("<arg>", f"rate must be in (0, 1], got {a.rate}", "rate")
    _check_output_file(a.plot, "plot")
    labels, images = load_labelled_images(a.folder)
    params = {} if a.profile is None else {"profile": a.profile}
    rows = rates(labels, images, **params)
    est = estimate(rows, a.rate)
    if "error" in est:
        raise InputError(a.folder, est["error"])
    plot(rows, est, a.plot)
    est["plot"] = str(a.plot)
    print(json.dumps(est) if a.json else format_estimate(est) + f"\nplot: {a.plot}")
    return 0


def _cmd_bench(a: argparse.Namespace) -> int:
    from codec import bench

    if not (1 <= a.reps <= 100 and 0 <= a.empty <= 10_000):
        raise InputError("<arg>", "--reps must be 1..100 and --empty 0..10000", "reps")
    _check_range(a.harsh, 0.0, 3.0, "harsh")
    if a.quick:
        out = bench.run(reps=1, n_empty=3, harsh=a.harsh, widths=(24, 96), angles=(0, 45))
    else:
        out = bench.run(reps=a.reps, n_empty=a.empty, harsh=a.harsh)
    print(json.dumps(out) if a.json else bench.format_report(out))
    return 0


def _cmd_demo(a: argparse.Namespace) -> int:
    from codec.code_table import is_valid_id
    from codec.demo import annotate, run_demo
    from codec.synth import BACKGROUNDS

    if not is_valid_id(a.id):
        raise InputError("<arg>", f"tag ID {a.id} is outside 0..4095 or a bad code", "id")
    if a.background not in BACKGROUNDS:
        raise InputError(
            "<arg>", f"unknown background {a.background!r} ({', '.join(BACKGROUNDS)})", "background"
        )
    _check_range(a.distance, 0.1, 20.0, "distance", " m")
    _check_range(a.angle, -80.0, 80.0, "angle", " deg")
    if a.output:
        _check_output_file(a.output)
    res = run_demo(a.id, a.distance, a.angle, a.background)
    img = res.pop("image")
    if a.output:
        _write_image_or_fail(a.output, annotate(img, res["detections"]))
        res["output"] = a.output
    if a.json:
        print(json.dumps(res))
    else:
        print(
            f"rendered RCTag {a.id}, warped into {res['background']} "
            f"at {a.distance} m, {a.angle} deg"
        )
        for d in res["detections"]:
            print(
                f"detected {d['family']} {d['tag_id']}: corners {d['corners']} "
                f"corrected {d['corrected_bytes']} quality {d['quality']}"
            )
        if res["detected"]:
            print(f"OK: max corner error {res['max_corner_error_px']} px")
        else:
            print("FAILED: tag not detected")
    return 0 if res["detected"] else 1


COMMANDS = {
    "render": _cmd_render,
    "sheet": _cmd_sheet,
    "detect": _cmd_detect,
    "codes": _cmd_codes,
    "synth": _cmd_synth,
    "tune": _cmd_tune,
    "visibility": _cmd_visibility,
    "bench": _cmd_bench,
    "demo": _cmd_demo,
    "calibrate-camera": cli_calibrate.run,
}


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    quiet_opencv()  # our one-line errors only, no OpenCV log lines around them
    try:
        return COMMANDS[args.cmd](args)
    except InputError as err:
        print(str(err), file=sys.stderr)
        return 2
    except BrokenPipeError:  # `rctag codes | head`
        return 0
    except OSError as err:  # an output the checks could not foresee (disk full, read-only)
        where = err.filename or "<output>"
        print(InputError(where, f"cannot write: {err.strerror or err}"), file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
