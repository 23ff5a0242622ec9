"""Checking untrusted images (arrays and files) before any detector touches them.

Files are checked from their header before a pixel is decoded (Pillow reads headers only on
``Image.open``): the format, the size against a pixel bound (a PNG of zeros claiming 20000 x 20000
px is 400 MB once decoded), and that the file is complete, since OpenCV's decoders fill a
half JPEG with grey and say so only through libjpeg on stderr.  Then OpenCV decodes.
"""

from __future__ import annotations

import contextlib
import io
import os
import re
import sys
import tempfile
import threading
import warnings
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from plumbing.errors import InputError

MAX_PIXELS = 40_000_000  # 40 MP: far above any webcam, well below what would exhaust memory
MAX_FILE_BYTES = 200 * 1024 * 1024
MIN_SIDE = 8
# OpenCV's remap (the detector samples tag cells with it) asserts every side < SHRT_MAX, so a
# 33000x400 panorama, well under MAX_PIXELS, would crash deep inside detection.
MAX_SIDE = 32766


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
    _check_size(w, h, source)
    if image.ndim == 3:
        code = cv2.COLOR_BGR2GRAY if image.shape[2] == 3 else cv2.COLOR_BGRA2GRAY
        image = cv2.cvtColor(image, code)
    return np.ascontiguousarray(image)


def _check_size(w: int, h: int, source) -> None:
    if w * h > MAX_PIXELS:
        raise InputError(source, f"image {w}x{h} is too large (max {MAX_PIXELS} pixels)")
    if max(w, h) > MAX_SIDE:
        raise InputError(source, f"image {w}x{h} is too long (max {MAX_SIDE} px a side)")


_PIL_LOCK = threading.Lock()


class ImageHeaderError(ValueError):
    """The header is missing, damaged, of a format we do not read, or the file is cut short."""


@dataclass(frozen=True)
class ImageHeader:
    format: str  # Pillow's name: "PNG", "JPEG", "PPM" (PBM/PGM/PPM), "BMP", "TIFF", ...
    width: int
    height: int
    mode: str  # Pillow's pixel mode: "L", "RGB", "I;16", "F" (32-bit float), ...


# Pixel modes OpenCV's decoders read into 8-bit grey (32-bit float or integer samples: not).
_DECODABLE_MODES = {"1", "L", "LA", "P", "PA", "RGB", "RGBA", "RGBX", "CMYK", "YCbCr", "I;16",
                    "I;16B", "I;16L", "I;16N", "LAB", "HSV"}  # fmt: skip


def image_header(data: bytes) -> ImageHeader:
    """Format, size and pixel mode from an image file's bytes, without decoding its pixels."""
    from PIL import Image

    # Pillow's own bomb check would refuse a huge header before telling its size; the callers
    # bound the size themselves (and nothing is decoded here), so it is off while reading.
    with _PIL_LOCK, warnings.catch_warnings():
        warnings.simplefilter("ignore")
        saved, Image.MAX_IMAGE_PIXELS = Image.MAX_IMAGE_PIXELS, None
        try:
            with Image.open(io.BytesIO(data)) as im:
                return ImageHeader(str(im.format), int(im.size[0]), int(im.size[1]), im.mode)
        except Exception as exc:  # noqa: BLE001 - any header failure is "not an image"
            raise ImageHeaderError(f"not a readable image ({type(exc).__name__})") from None
        finally:
            Image.MAX_IMAGE_PIXELS = saved


def check_complete(data: bytes, header: ImageHeader) -> None:
    """Raise ImageHeaderError("truncated image") when the file stops before its image ends.

    JPEG must end with its EOI marker (a complete file with trailing bytes is confirmed by a
    Pillow decode), PNG with its IEND chunk, binary PGM/PPM must hold every sample its header
    declares.
    """
    tail = data[-65536:].rstrip(b"\0\r\n \t")
    if header.format == "JPEG" and not tail.endswith(b"\xff\xd9"):
        from PIL import Image

        try:  # rare: bytes after the EOI marker; decode to be sure it is complete
            with Image.open(io.BytesIO(data)) as im:
                im.load()
        except Exception:  # noqa: BLE001 - Pillow: "image file is truncated" and the like
            raise ImageHeaderError("truncated image (the JPEG ends before its last scan)") from None
    elif header.format == "PNG" and b"IEND" not in data[-64:]:
        raise ImageHeaderError("truncated image (no PNG IEND chunk)")
    elif header.format == "PPM" and data[:2] in (b"P4", b"P5", b"P6"):
        from PIL import Image

        with Image.open(io.BytesIO(data)) as im:
            offset = im.tile[0].offset if im.tile else 0
        w, h = header.width, header.height
        if data[:2] == b"P4":
            need = (w + 7) // 8 * h
        else:
            bands = 3 if data[:2] == b"P6" else 1
            need = w * h * bands * (2 if header.mode.startswith("I") else 1)
        if len(data) < offset + need:
            raise ImageHeaderError(
                f"truncated image ({len(data) - offset} of {need} bytes of pixels)"
            )


def decode_gray(data: bytes, source, max_pixels: int = MAX_PIXELS) -> np.ndarray:
    """Decode image bytes to uint8 grey after the header, size and completeness checks.

    Raises ImageHeaderError (``source`` is only used by the caller's message).
    """
    header = image_header(data)
    w, h = header.width, header.height
    if w <= 0 or h <= 0 or w * h > max_pixels:
        raise ImageHeaderError(
            f"image {w}x{h} is too large: header claims more than {max_pixels} pixels"
        )
    if max(w, h) > MAX_SIDE:
        raise ImageHeaderError(f"image {w}x{h} is too long (max {MAX_SIDE} px a side)")
    # "I": Pillow's mode for 16-bit PGM/PNG (OpenCV reads those); elsewhere 32-bit integers.
    sixteen = header.mode == "I" and header.format in ("PPM", "PNG")
    if header.mode not in _DECODABLE_MODES and not sixteen:
        raise ImageHeaderError(f"unsupported pixel format {header.mode!r} ({header.format})")
    check_complete(data, header)
    with _decoder_messages() as said:
        try:
            img = cv2.imdecode(np.frombuffer(data, dtype=np.uint8), cv2.IMREAD_GRAYSCALE)
        except cv2.error:
            img = None
    if img is None or img.shape != (h, w):
        raise ImageHeaderError("not a readable image (OpenCV could not decode it)")
    if said:
        # libjpeg/libpng warn on their own stderr and decode on (a damaged JPEG comes out with
        # grey or smeared blocks): that is damaged data, reported in our one line.
        raise ImageHeaderError(f"damaged image ({said[0][:160]})")
    return img


_FD2_LOCK = threading.Lock()


@contextlib.contextmanager
def _decoder_messages():
    """Collect what C decoders write to file descriptor 2 while decoding (a list of lines).

    The libraries print straight to the descriptor, past Python and OpenCV's logger.  Other
    threads' stderr output in that window is passed on afterwards, not lost.
    """
    lines: list[str] = []
    with _FD2_LOCK, tempfile.TemporaryFile() as tmp:
        try:
            sys.stderr.flush()
            saved = os.dup(2)
        except (OSError, ValueError):  # no usable fd 2 (embedded use): nothing to collect
            yield lines
            return
        os.dup2(tmp.fileno(), 2)
        try:
            yield lines
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            tmp.seek(0)
            text = tmp.read(1 << 16).decode("utf-8", "replace")
            for line in text.splitlines():
                if _DECODER_SAYS.search(line):
                    lines.append(line.strip())
                elif line.strip():
                    print(line, file=sys.stderr)


# libjpeg's and libpng's warnings and errors ("Corrupt JPEG data: ...", "libpng warning: ...").
_DECODER_SAYS = re.compile(r"JPEG|libpng|Premature end|Invalid|Corrupt|[Bb]ogus")


def quiet_opencv() -> None:
    """Commands report through their own one-line errors: OpenCV's logger stays silent."""
    cv2.utils.logging.setLogLevel(cv2.utils.logging.LOG_LEVEL_SILENT)


def load_image(path: str | Path) -> np.ndarray:
    """Read an image file as uint8 grayscale, bounding its size before decoding it."""
    p = Path(path)
    if p.is_dir():
        raise InputError(p, "is a directory, not an image file")
    if p.exists() and not p.is_file():
        raise InputError(p, "is not a regular file (a device, pipe or socket)")
    if not p.is_file():
        if p.is_symlink():  # exists() follows links: a loop or a dangling link lands here
            raise InputError(p, "is a symlink to nothing readable (dangling or a loop)")
        raise InputError(p, "no such image file")
    if p.stat().st_size > MAX_FILE_BYTES:
        raise InputError(p, f"file is larger than {MAX_FILE_BYTES // 2**20} MiB")
    try:
        data = p.read_bytes()
    except OSError as err:
        raise InputError(p, f"cannot be read: {err.strerror or err}") from None
    try:
        img = decode_gray(data, p)
    except ImageHeaderError as err:
        raise InputError(p, str(err)) from None
    return as_gray(img, str(p))
