"""Rendering tags to grayscale images (thesis §3.3.1, §3.3.3).

``size_px`` is the side of the black square (the 10x10 cells: 6x6 bits plus the 2-cell black
border), as in the thesis's 600 px tags (about 15.5 cm printed on letter paper).  The white quiet
zone is added *outside* it, ``quiet_zone`` cells wide on every side, so the returned image is
``size_px + 2 * round(quiet_zone * size_px / 10)`` pixels square.  Cells are drawn with nearest
neighbour scaling, so when ``size_px`` is not a multiple of 10 cells differ by at most 1 px.
"""

from __future__ import annotations

import cv2
import numpy as np

from codec.code_table import is_valid_id
from codec.encoding import CELLS, check_id_range, full_grid
from plumbing.errors import InputError

DEFAULT_QUIET_ZONE = 2.0  # cells; what the sheet prints and the simulator's walls show


def _check_render_args(size_px: int, quiet_zone: float, source: str) -> None:
    if isinstance(size_px, bool) or not isinstance(size_px, int | np.integer) or size_px < CELLS:
        raise InputError(source, f"size must be an integer >= {CELLS} px, got {size_px!r}", "size")
    if size_px > 20000:
        raise InputError(source, f"size {size_px} px is too large (max 20000)", "size")
    if not (0 <= float(quiet_zone) <= 20):
        raise InputError(
            source, f"quiet zone must be 0..20 cells, got {quiet_zone!r}", "quiet_zone"
        )


def _grid_to_image(grid: np.ndarray, size_px: int, quiet_zone: float) -> np.ndarray:
    img = cv2.resize(
        grid.astype(np.uint8) * 255, (size_px, size_px), interpolation=cv2.INTER_NEAREST
    )
    q = int(round(quiet_zone * size_px / CELLS))
    if q:
        img = cv2.copyMakeBorder(img, q, q, q, q, cv2.BORDER_CONSTANT, value=255)
    return img


def render(
    tag_id: int,
    size_px: int = 600,
    quiet_zone: float = DEFAULT_QUIET_ZONE,
    source: str = "<arg>",
) -> np.ndarray:
    """Render RCTag ``tag_id`` as a uint8 grayscale image (0 black, 255 white).

    Raises :class:`InputError` for an ID outside 0..4095 or a bad code (they are never issued).
    """
    tag_id = check_id_range(tag_id, source)
    if not is_valid_id(tag_id):
        raise InputError(
            source, f"tag ID {tag_id} is a bad code (min Hamming distance <= 4)", "tag_id"
        )
    _check_render_args(size_px, quiet_zone, source)
    return _grid_to_image(full_grid(tag_id), int(size_px), quiet_zone)


def render_apriltag(
    tag_id: int,
    size_px: int = 600,
    quiet_zone: float = DEFAULT_QUIET_ZONE,
    source: str = "<arg>",
) -> np.ndarray:
    """Render AprilTag 36h11 ``tag_id`` with OpenCV; ``size_px`` is its black square (8 cells).

    ``quiet_zone`` is in cells of the RCTag grid (size_px / 10) so both families printed at the
    same ``size_px`` get the same white margin in pixels.
    """
    dictionary = cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_APRILTAG_36h11)
    n = int(dictionary.bytesList.shape[0])
    if isinstance(tag_id, bool) or not isinstance(tag_id, int | np.integer) or not 0 <= tag_id < n:
        raise InputError(
            source, f"AprilTag 36h11 ID must be in 0..{n - 1}, got {tag_id!r}", "tag_id"
        )
    _check_render_args(size_px, quiet_zone, source)
    marker = cv2.aruco.generateImageMarker(dictionary, int(tag_id), 8, borderBits=1)
    return _grid_to_image(marker // 255, int(size_px), quiet_zone)
