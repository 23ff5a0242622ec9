"""``robot-sim render``: one camera's view of a placement from a robot pose, as an image file."""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

from plumbing.atomic import write_atomic
from plumbing.errors import InputError

EPILOG = """examples:
  robot-sim render --placement cd.yaml --pose 6 2.5 0 -o frame.png
  robot-sim render --placement my.yaml --pose 9.8 2.5 1.57 --camera 4 --no-clutter -o f.jpg
  robot-sim render --placement cd.yaml --pose 6 2.5 0 --camera 4 --detect --json -o f.png

Cameras: 0..4 at yaw 0, 72, 144, 216, 288 degrees (MLC3000, LC310, MLC3000, LC310, MLC3000).
Prints the markers truly in view (id, distance, view angle, width in px); --detect also runs the
real RCTag detector on the frame.  Bad input: one line on stderr, exit 2, no file written.
"""

IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".ppm", ".pgm", ".tif", ".tiff")


def _fail(parser: argparse.ArgumentParser):
    def error(message: str):  # one line, like every other bad input
        print(f"robot-sim {parser.prog.split()[-1]}: <arg>: {message}", file=sys.stderr)
        raise SystemExit(2)

    return error


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "render",
        help="render one simulated camera frame to an image file",
        description="Render one camera's view (walls, floor, printed RCTags, lighting, noise, "
        "MJPG) of a placement's site from a robot pose.",
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.error = _fail(p)
    p.add_argument("--placement", required=True, help="placement YAML or bundled name")
    p.add_argument(
        "--pose",
        nargs=3,
        required=True,
        metavar=("X", "Y", "THETA"),
        help="robot pose: metres, metres, radians (map frame)",
    )
    p.add_argument("--camera", default="0", help="camera index 0..4 (default 0, forward)")
    p.add_argument("--seed", default="0", help="sensor-noise seed (default 0)")
    p.add_argument(
        "--velocity",
        nargs=2,
        default=("0", "0"),
        metavar=("V", "OMEGA"),
        help="robot velocity m/s and rad/s, for motion blur (default 0 0)",
    )
    p.add_argument("--no-clutter", action="store_true", help="no posters/boards/boxes")
    p.add_argument("--detect", action="store_true", help="also run the RCTag detector")
    p.add_argument("--json", action="store_true", help="print a JSON summary")
    p.add_argument("-o", "--output", required=True, help="output image (.png, .jpg, ...)")
    p.set_defaults(func=run)


def _number(text: str, field: str, integer: bool = False) -> float:
    try:
        v = int(text) if integer else float(text)
    except ValueError:
        kind = "an integer" if integer else "a number"
        raise InputError("<arg>", f"must be {kind}, got {text!r}", field) from None
    if not math.isfinite(v):
        raise InputError("<arg>", f"must be finite, got {text!r}", field)
    return v


def run(args) -> int:
    import cv2

    from placement.placement_file import load_placement
    from runtime.camera_models import thesis_rig
    from runtime.sim.camera_render import CameraRenderer, SceneConfig, scene_from_placement

    out = Path(args.output)
    if out.is_dir():
        raise InputError(out, "is a directory, not an image file", "output")
    if out.suffix.lower() not in IMAGE_SUFFIXES:
        raise InputError(
            out,
            f"unsupported image type {out.suffix!r} (use {', '.join(IMAGE_SUFFIXES)})",
            "output",
        )
    if not out.parent.is_dir():
        raise InputError(out, "output folder does not exist", "output")
    x, y, th = (_number(v, f"pose.{i}") for i, v in enumerate(args.pose))
    cam = int(_number(args.camera, "camera", integer=True))
    seed = int(_number(args.seed, "seed", integer=True))
    if not 0 <= seed < 2**31:  # numpy refuses negative seeds (a traceback before)
        raise InputError("<arg>", f"must be in 0..{2**31 - 1}, got {seed}", "seed")
    v, w = (_number(s, f"velocity.{i}") for i, s in enumerate(args.velocity))
    rig = thesis_rig()
    if not 0 <= cam < len(rig):
        raise InputError("<arg>", f"camera index {cam} is not in 0..{len(rig) - 1}", "camera")
    placement = load_placement(args.placement)
    occ = placement.site.map
    x0, y0 = float(occ.origin[0]), float(occ.origin[1])
    inside = x0 <= x <= x0 + occ.width_m and y0 <= y <= y0 + occ.height_m
    # Outside the map first: a pose like 1e308 overflows the cell arithmetic of is_free_xy.
    if not inside or not occ.is_free_xy(x, y):
        raise InputError(
            "<arg>", f"robot pose ({x:.4g}, {y:.4g}) is not in free space of the map", "pose"
        )
    scene = scene_from_placement(placement, SceneConfig(clutter=not args.no_clutter))
    mount = rig[cam]
    cx, cy, cz, yaw = rig.camera_pose((x, y, th), cam)
    ren = CameraRenderer(scene, mount.model, seed=seed)
    frame, info = ren.render(
        cx, cy, yaw, velocity=(v, w), mount_yaw=mount.yaw, cam_z=cz, with_info=True
    )
    detections = []
    if args.detect:
        import codec

        detections = codec.Detector("rctag", profile=mount.model.profile).detect(frame)
    def _write(tmp: Path) -> None:  # through a temporary file: never a half-written image
        if not cv2.imwrite(str(tmp), frame):
            raise InputError(out, "could not write the image", "output")

    write_atomic(out, _write)
    visible = [
        {
            "id": t.tag_id,
            "distance_m": round(t.distance, 3),
            "view_angle_deg": round(math.degrees(t.view_angle), 1),
            "bearing_deg": round(math.degrees(t.bearing), 1),
            "width_px": round(t.width_px, 1),
            "in_frame": t.in_frame,
            "visible_fraction": round(t.visible_fraction, 3),
        }
        for t in info.tags
        if t.visible_fraction > 0
    ]
    summary = {
        "output": str(out),
        "camera": cam,
        "model": mount.model.name,
        "camera_pose": [round(cx, 4), round(cy, 4), round(cz, 4), round(yaw, 6)],
        "exposure_gain": round(info.exposure, 3),
        "motion_blur_px": round(info.blur_px, 2),
        "markers_in_view": visible,
    }
    if args.detect:
        summary["detected"] = [d.to_json() for d in detections]
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        print(f"wrote {out} (camera {cam}, {mount.model.name}, {frame.shape[1]}x{frame.shape[0]})")
        for t in visible:
            print(
                f"  marker {t['id']}: {t['distance_m']:.2f} m, view angle "
                f"{t['view_angle_deg']:.0f}°, {t['width_px']:.0f} px"
                + ("" if t["in_frame"] else " (partly outside the frame)")
            )
        if args.detect:
            print(f"  detected: {[d.tag_id for d in detections]}")
    return 0
