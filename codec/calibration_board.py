"""Calibration boards: a chessboard or a ChArUco board, its 3-D corner grid, its detection.

A board is flat (z = 0 in its own frame, metres).  Conventions follow OpenCV's:

* **chessboard**: ``cols`` × ``rows`` are the *inner* corners (a 10×7-square board has 9×6),
  found with ``cv2.findChessboardCornersSB`` (sub-pixel by construction), falling back to
  ``cv2.findChessboardCorners`` on photos the SB detector misses, on a copy of at most
  :data:`DETECT_MAX_SIDE` px a side, then refined with ``cv2.cornerSubPix`` on the full photo;
* **charuco**: ``cols`` × ``rows`` are the *squares*; the ArUco markers (``marker_m`` a side,
  ``dictionary`` such as ``DICT_5X5_100``) sit in the white squares and identify each inner
  corner, so a partly visible board still gives a usable view (``cv2.aruco.CharucoDetector``,
  the OpenCV ≥ 4.7 API).
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from plumbing.errors import InputError

BOARD_TYPES = ("chessboard", "charuco")
MAX_BOARD_SIDE = 64  # corners or squares a side: far above any printed board
MIN_CHARUCO_CORNERS = 6  # fewer inner corners than this constrain a view too weakly
DETECT_MAX_SIDE = 1024  # chessboard search image (the corners are refined at full size)


@dataclass(frozen=True)
class BoardSpec:
    """What was printed: the board type, its grid and its physical size."""

    type: str = "chessboard"
    cols: int = 9
    rows: int = 6
    square_m: float = 0.025
    marker_m: float | None = None  # charuco only
    dictionary: str | None = None  # charuco only, a cv2.aruco DICT_* name

    def to_dict(self) -> dict:
        out: dict = {
            "type": self.type,
            "cols": self.cols,
            "rows": self.rows,
            "square_m": self.square_m,
        }
        if self.type == "charuco":
            out["marker_m"] = self.marker_m
            out["dictionary"] = self.dictionary
        return out

    def describe(self) -> str:
        if self.type == "chessboard":
            return f"chessboard {self.cols}x{self.rows} inner corners, {self.square_m} m squares"
        return (
            f"charuco {self.cols}x{self.rows} squares, {self.square_m} m squares, "
            f"{self.marker_m} m {self.dictionary} markers"
        )

    @property
    def n_corners(self) -> int:
        """Corners of a fully visible board."""
        if self.type == "chessboard":
            return self.cols * self.rows
        return (self.cols - 1) * (self.rows - 1)


def dictionary_id(name: str) -> int:
    """The cv2.aruco predefined-dictionary constant for ``DICT_5X5_100`` (or ``5x5_100``)."""
    return getattr(cv2.aruco, dictionary_name(name))


def dictionary_name(name: str) -> str:
    """The canonical cv2.aruco name (``DICT_APRILTAG_36h11``) of ``name``, any case."""
    key = name.strip().upper()
    if not key.startswith("DICT_"):
        key = "DICT_" + key
    known = {k.upper(): k for k in dir(cv2.aruco) if k.startswith("DICT_")}
    if key not in known or not isinstance(getattr(cv2.aruco, known[key]), int):
        examples = ", ".join(sorted(known.values())[:4])
        raise InputError("<arg>", f"unknown dictionary {name!r} (e.g. {examples})", "dictionary")
    return known[key]


def make_board(
    board_type: str,
    cols: int,
    rows: int,
    square_m: float,
    marker_m: float | None = None,
    dictionary: str | None = None,
) -> BoardSpec:
    """A checked :class:`BoardSpec`; InputError (field = the option) for anything impossible."""
    if board_type not in BOARD_TYPES:
        raise InputError("<arg>", f"must be one of {', '.join(BOARD_TYPES)}", "board")
    lo = 2 if board_type == "chessboard" else 3  # a charuco board needs 2x2 inner corners
    for name, v in (("cols", cols), ("rows", rows)):
        if not lo <= v <= MAX_BOARD_SIDE:
            raise InputError("<arg>", f"must be {lo}..{MAX_BOARD_SIDE}, got {v}", name)
    if not (np.isfinite(square_m) and 1e-4 <= square_m <= 10.0):
        raise InputError("<arg>", f"must be 0.0001..10 m, got {square_m}", "square-m")
    if board_type == "chessboard":
        return BoardSpec("chessboard", cols, rows, float(square_m))
    if marker_m is None:
        marker_m = round(0.75 * square_m, 9)
    if not (np.isfinite(marker_m) and 0.1 * square_m <= marker_m < square_m):
        raise InputError(
            "<arg>", f"must be below --square-m and above a tenth of it, got {marker_m}", "marker-m"
        )
    name = dictionary_name(dictionary or "DICT_5X5_100")
    dict_id = getattr(cv2.aruco, name)
    dict_size = cv2.aruco.getPredefinedDictionary(dict_id).bytesList.shape[0]
    needed = (cols * rows) // 2
    if needed > dict_size:
        raise InputError(
            "<arg>",
            f"a {cols}x{rows} board needs {needed} markers, {name} has {dict_size}",
            "dictionary",
        )
    return BoardSpec("charuco", cols, rows, float(square_m), float(marker_m), name)


def charuco_board(spec: BoardSpec) -> cv2.aruco.CharucoBoard:
    dictionary = cv2.aruco.getPredefinedDictionary(dictionary_id(spec.dictionary or ""))
    return cv2.aruco.CharucoBoard((spec.cols, spec.rows), spec.square_m, spec.marker_m, dictionary)


def chessboard_object_points(spec: BoardSpec) -> np.ndarray:
    """(cols·rows, 3) inner-corner positions, row by row, in the order OpenCV reports them."""
    gx, gy = np.meshgrid(np.arange(spec.cols), np.arange(spec.rows))
    pts = np.stack([gx.ravel(), gy.ravel(), np.zeros(gx.size)], axis=1) * spec.square_m
    return pts.astype(np.float32)


def _refine_corners(gray: np.ndarray, corners: np.ndarray, cols: int) -> np.ndarray:
    """``cv2.cornerSubPix`` with a window of about a third of the board's square in the photo
    (a larger window would reach the next corner)."""
    grid = corners.reshape(-1, cols, 2)
    spacing = float(np.median(np.linalg.norm(np.diff(grid, axis=1), axis=2)))
    half = int(np.clip(0.3 * spacing, 2, 25))
    crit = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 50, 1e-3)
    pts = corners.reshape(-1, 1, 2).astype(np.float32)
    return cv2.cornerSubPix(gray, pts, (half, half), (-1, -1), crit).reshape(-1, 2)


class BoardDetector:
    """Finds the board in grey photos: (object points, image points) per view, or None."""

    def __init__(self, spec: BoardSpec) -> None:
        self.spec = spec
        if spec.type == "charuco":
            self._board = charuco_board(spec)
            self._detector = cv2.aruco.CharucoDetector(self._board)
        else:
            self._obj = chessboard_object_points(spec)

    def detect(self, gray: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
        """``(obj (N,3) float32, img (N,2) float32)`` for one photo, None when the board is
        not found (or too little of a ChArUco board is visible)."""
        if self.spec.type == "charuco":
            return self._detect_charuco(gray)
        return self._detect_chessboard(gray)

    def _detect_chessboard(self, gray: np.ndarray):
        size = (self.spec.cols, self.spec.rows)
        # The detectors' cost grows with the pixels, and most with no board in view (uniform
        # noise: 0.5 s at 640x480 and over a minute at 1920x1080 with the exhaustive search),
        # so they run on a copy of at most DETECT_MAX_SIDE px a side and the corners are then
        # refined on the full photo.  The exhaustive search is never used for that reason.
        scale = min(1.0, DETECT_MAX_SIDE / max(gray.shape[:2]))
        work = gray
        if scale < 1.0:
            w, h = round(gray.shape[1] * scale), round(gray.shape[0] * scale)
            work = cv2.resize(gray, (w, h), interpolation=cv2.INTER_AREA)
            scale = w / gray.shape[1]
        ok, corners = cv2.findChessboardCornersSB(work, size, flags=cv2.CALIB_CB_ACCURACY)
        refine = scale < 1.0
        if not ok:  # the classic detector finds some boards SB misses; FAST_CHECK rejects fast
            flags = (
                cv2.CALIB_CB_ADAPTIVE_THRESH
                | cv2.CALIB_CB_NORMALIZE_IMAGE
                | cv2.CALIB_CB_FAST_CHECK
            )
            ok, corners = cv2.findChessboardCorners(work, size, flags=flags)
            if not ok:
                return None
            refine = True
        img = np.asarray(corners, dtype=np.float32).reshape(-1, 2)
        if img.shape[0] != self._obj.shape[0]:
            return None
        if scale < 1.0:  # pixel centres sit at integers in both images
            img = (img + 0.5) / scale - 0.5
        if refine:
            img = _refine_corners(gray, img, self.spec.cols)
        return self._obj.copy(), img

    def _detect_charuco(self, gray: np.ndarray):
        corners, ids, _marker_corners, _marker_ids = self._detector.detectBoard(gray)
        if ids is None or corners is None or len(ids) < MIN_CHARUCO_CORNERS:
            return None
        obj, img = self._board.matchImagePoints(corners, ids)
        if obj is None or len(obj) < MIN_CHARUCO_CORNERS:
            return None
        obj = np.asarray(obj, dtype=np.float32).reshape(-1, 3)
        img = np.asarray(img, dtype=np.float32).reshape(-1, 2)
        # Corners all on one line of the board constrain nothing (a homography needs a plane).
        if np.linalg.matrix_rank(obj[:, :2] - obj[:, :2].mean(axis=0), tol=1e-9) < 2:
            return None
        return obj, img


__all__ = [
    "BOARD_TYPES",
    "BoardDetector",
    "BoardSpec",
    "charuco_board",
    "chessboard_object_points",
    "dictionary_id",
    "dictionary_name",
    "make_board",
]
