"""Image dimensions read from the file header, before any pixel is decoded.

A hostile map image can be tiny on disk and enormous in memory (a PNG of zeros claiming
20000 x 20000 px deflates to 400 MB; a PGM header may claim 100000 x 100000 px).  OpenCV's own
guard (``CV_IO_MAX_IMAGE_PIXELS``, 2**30 px by default, read once per process) is far above what
a map may use, so the loader asks this module for the size first and refuses before decoding.

Only the formats map_server maps come in here are accepted: PGM/PPM/PBM/PAM, PNG, BMP, JPEG.
"""

from __future__ import annotations

import re
import struct

_PNM_MAGIC = (b"P1", b"P2", b"P3", b"P4", b"P5", b"P6")
_JPEG_SOF = {0xC0, 0xC1, 0xC2, 0xC3, 0xC5, 0xC6, 0xC7, 0xC9, 0xCA, 0xCB, 0xCD, 0xCE, 0xCF}


class ImageHeaderError(ValueError):
    """The header is missing, truncated or of a format this project does not read."""


def image_size(data: bytes) -> tuple[str, int, int]:
    """``(format, width, height)`` from the first bytes of an image file."""
    if data.startswith(b"\x89PNG\r\n\x1a\n"):
        return ("PNG", *_png(data))
    if data[:2] in _PNM_MAGIC:
        return ("PNM", *_pnm(data))
    if data.startswith(b"P7"):
        return ("PAM", *_pam(data))
    if data.startswith(b"BM"):
        return ("BMP", *_bmp(data))
    if data.startswith(b"\xff\xd8"):
        return ("JPEG", *_jpeg(data))
    raise ImageHeaderError("not a PGM, PNG, BMP or JPEG image")


def _png(data: bytes) -> tuple[int, int]:
    if len(data) < 24 or data[12:16] != b"IHDR":
        raise ImageHeaderError("truncated PNG header (no IHDR chunk)")
    w, h = struct.unpack(">II", data[16:24])
    return w, h


def _pnm(data: bytes) -> tuple[int, int]:
    # Magic, then width and height as ASCII decimals separated by white space; '#' starts a
    # comment to the end of the line (Netpbm).  Only the first bytes are looked at.
    head = re.sub(rb"#[^\n\r]*", b" ", data[2:4096])
    fields = head.split()
    if len(fields) < 2 or not (fields[0].isdigit() and fields[1].isdigit()):
        raise ImageHeaderError("truncated or malformed PGM header")
    if len(fields[0]) > 9 or len(fields[1]) > 9:
        raise ImageHeaderError("PGM header claims an absurd size")
    return int(fields[0]), int(fields[1])


def _pam(data: bytes) -> tuple[int, int]:
    head = data[:4096]
    w = re.search(rb"\nWIDTH\s+(\d{1,9})\b", head)
    h = re.search(rb"\nHEIGHT\s+(\d{1,9})\b", head)
    if not (w and h):
        raise ImageHeaderError("truncated or malformed PAM header")
    return int(w.group(1)), int(h.group(1))


def _bmp(data: bytes) -> tuple[int, int]:
    if len(data) < 26:
        raise ImageHeaderError("truncated BMP header")
    w, h = struct.unpack("<ii", data[18:26])
    return abs(w), abs(h)  # a negative height means rows stored top-down


def _jpeg(data: bytes) -> tuple[int, int]:
    i = 2
    while i + 4 <= len(data):
        if data[i] != 0xFF:
            raise ImageHeaderError("malformed JPEG (bad segment marker)")
        marker = data[i + 1]
        if marker == 0xFF:  # fill byte
            i += 1
            continue
        (length,) = struct.unpack(">H", data[i + 2 : i + 4])
        if marker in _JPEG_SOF:
            if i + 9 > len(data):
                break
            h, w = struct.unpack(">HH", data[i + 5 : i + 9])
            return w, h
        if length < 2:
            raise ImageHeaderError("malformed JPEG (bad segment length)")
        i += 2 + length
    raise ImageHeaderError("truncated JPEG (no frame header)")


__all__ = ["ImageHeaderError", "image_size"]
