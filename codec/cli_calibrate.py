"""``rctag calibrate-camera``: camera intrinsics from photos of a chessboard or ChArUco board.

Registered by :mod:`codec.cli`; the work is :func:`codec.camera_calibration.calibrate_photos`.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import tempfile
from pathlib import Path

from plumbing.errors import InputError

HELP = "camera intrinsics from board photos (cv2.calibrateCamera) -> cam.yaml"
EPILOG = """Photograph the printed board 10-20 times with the camera to calibrate, at the resolution
it will run at: fill much of the frame, tilt the board 20-45 degrees in different directions,
reach the corners of the image. Photos that cannot be read or show no board are reported and
skipped; at least 3 must remain. Progress goes to stderr, one line per photo.

--cols/--rows count INNER corners of a chessboard (a 10x7-square board is 9x6) and SQUARES of a
ChArUco board. The square size only scales the board poses: the intrinsics do not depend on it.

examples:
  rctag calibrate-camera cam0/*.png -o cam0.yaml --cols 9 --rows 6 --square-m 0.025
  rctag calibrate-camera shots/*.jpg -o cam1.yaml --board charuco --cols 7 --rows 5 \\
      --square-m 0.035 --marker-m 0.026 --dictionary DICT_5X5_100 --json

then name the file in robot.yaml:  cameras: [{device: 0, model: MLC3000, mount_yaw_deg: 0,
calibration: cam0.yaml}]
"""


def _int_arg(text: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None


def _float_arg(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"not a finite number: {text!r}")
    return v


def add_parser(sub) -> argparse.ArgumentParser:
    """Add ``calibrate-camera`` to the ``rctag`` subparsers ``sub``."""
    c = sub.add_parser(
        "calibrate-camera",
        help=HELP,
        description=HELP,
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    c.add_argument("photos", nargs="*", help="photos of the board (PNG, JPEG, ...)")
    c.add_argument("-o", "--output", required=True, help="calibration YAML to write (cam.yaml)")
    c.add_argument("--board", choices=("chessboard", "charuco"), default="chessboard")
    c.add_argument(
        "--cols", type=_int_arg, required=True, help="inner corners (chessboard), squares (charuco)"
    )
    c.add_argument("--rows", type=_int_arg, required=True, help="same, the other way")
    c.add_argument(
        "--square-m", type=_float_arg, default=0.025, help="square side in m (default 0.025)"
    )
    c.add_argument(
        "--marker-m", type=_float_arg, help="charuco: marker side in m (default 0.75 x square)"
    )
    c.add_argument("--dictionary", help="charuco: cv2.aruco dictionary (default DICT_5X5_100)")
    c.add_argument("--json", action="store_true", help="print the result as one JSON object")
    return c


def _check_writable_folder(out: Path) -> None:
    """Refuse an output whose folder cannot take a new file, before the photos are read: the
    file is written last, after the (possibly long) calibration."""
    folder = out.parent
    while not folder.exists() and folder != folder.parent:
        folder = folder.parent  # write_atomic creates the missing folders below this one
    if not folder.is_dir():
        raise InputError(out, f"{folder} is not a folder", "output")
    try:
        fd, probe = tempfile.mkstemp(prefix=f".{out.name}.", dir=folder)
    except OSError as err:
        raise InputError(
            out, f"cannot write in {folder}: {err.strerror or err}", "output"
        ) from None
    os.close(fd)
    os.unlink(probe)


def run(a: argparse.Namespace) -> int:
    from codec.calibration_board import make_board
    from codec.calibration_file import write_camera_calibration
    from codec.camera_calibration import calibrate_photos, format_calibration
    from plumbing.atomic import check_replaceable

    if a.board == "chessboard" and (a.marker_m is not None or a.dictionary is not None):
        raise InputError("<arg>", "only for --board charuco", "marker-m/dictionary")
    board = make_board(a.board, a.cols, a.rows, a.square_m, a.marker_m, a.dictionary)
    if not a.photos:
        raise InputError("<arg>", "no photos given", "photos")
    out = check_replaceable(a.output)  # before minutes of work
    _check_writable_folder(out)
    print(f"calibrate-camera: {len(a.photos)} photo(s), {board.describe()}", file=sys.stderr)

    def progress(line: str) -> None:
        print(f"calibrate-camera: {line}", file=sys.stderr, flush=True)

    cal = calibrate_photos(a.photos, board, progress)
    try:
        write_camera_calibration(out, cal)
    except OSError as err:  # the folder changed under us, or the disk is full
        raise InputError(out, f"cannot write: {err.strerror or err}", "output") from None
    if a.json:
        print(json.dumps({"output": str(out), **cal.to_yaml_dict(), "hfov_deg": cal.hfov_deg}))
    else:
        print(format_calibration(cal))
        print(f"wrote {out}")
    return 0


__all__ = ["EPILOG", "HELP", "add_parser", "run"]
