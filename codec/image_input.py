"""Checking untrusted images (arrays and files) before any detector touches them."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from codec.errors import InputError

MAX_PIXELS = 40_000_000  # 40 MP: far above any webcam, well below what would exhaust memory
MAX_FILE_BYTES = 200 * 1024 * 1024
MIN_SIDE = 8


def as_gray(image: object, source: str = "<image>") -> np.ndarray:
    """Validate ``image`` and return it as a contiguous uint8 grayscale array.

    Accepts uint8 arrays shaped (H, W), (H, W, 1), (H, W, 3) (BGR) or (H, W, 4) (BGRA).
    """
    if not isinstance(image, np.ndarray):
        raise InputError(source, f"image must be a numpy array, got {type(image).__name__}")
    if image.size == 0:
        raise InputError(source, f"image is empty (shape {image.shape})")
    if image.dtype != np.uint8:
        raise InputError(source, f"image dtype must be uint8, got {image.dtype}")
    if image.ndim == 3 and image.shape[2] == 1:
        image = image[:, :, 0]
    if image.ndim not in (2, 3) or (image.ndim == 3 and image.shape[2] not in (3, 4)):
        raise InputError(source, f"image shape {image.shape} is not (H, W), (H, W, 3) or (H, W, 4)")
    h, w = image.shape[:2]
    if h < MIN_SIDE or w < MIN_SIDE:
        raise InputError(source, f"image {w}x{h} is too small (min {MIN_SIDE} px a side)")
    if h * w > MAX_PIXELS:
        raise InputError(source, f"image {w}x{h} is too large (max {MAX_PIXELS} pixels)")
    if image.ndim == 3:
        code = cv2.COLOR_BGR2GRAY if image.shape[2] == 3 else cv2.COLOR_BGRA2GRAY
        image = cv2.cvtColor(image, code)
    return np.ascontiguousarray(image)


def load_image(path: str | Path) -> np.ndarray:
    """Read an image file as uint8 grayscale, bounding its size before decoding it."""
    p = Path(path)
    if p.is_dir():
        raise InputError(p, "is a directory, not an image file")
    if p.exists() and not p.is_file():
        raise InputError(p, "is not a regular file (a device, pipe or socket)")
    if not p.is_file():
        raise InputError(p, "no such image file")
    if p.stat().st_size > MAX_FILE_BYTES:
        raise InputError(p, f"file is larger than {MAX_FILE_BYTES // 2**20} MiB")
    from PIL import Image

    try:
        with Image.open(p) as im:  # reads the header only
            w, h = im.size
    except Image.DecompressionBombError:  # the header claims far more than MAX_PIXELS
        raise InputError(p, f"image header claims more than {MAX_PIXELS} pixels") from None
    except Exception as exc:  # noqa: BLE001 - any decoder failure is "not an image"
        raise InputError(p, f"not a readable image ({type(exc).__name__})") from None
    if w * h > MAX_PIXELS:
        raise InputError(p, f"image {w}x{h} is too large (max {MAX_PIXELS} pixels)")
    img = cv2.imread(str(p), cv2.IMREAD_GRAYSCALE)
    if img is None:
        raise InputError(p, "not a readable image (OpenCV could not decode it)")
    return as_gray(img, str(p))
