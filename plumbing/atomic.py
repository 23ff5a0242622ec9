"""Atomic file output: write to a temporary file beside the target, then rename over it."""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable
from pathlib import Path

from plumbing.errors import InputError


def write_atomic(
    path: str | Path, writer: Callable[[Path], None], suffix: str | None = None
) -> Path:
    """Call ``writer(tmp_path)`` and move the result to ``path``; on failure no file is left.

    An existing ``path`` that is not a regular file is refused (InputError) before anything is
    written: the rename would replace a directory's entry or a device node (run as root,
    ``-o /dev/null`` replaced /dev/null itself with a regular file).
    """
    path = Path(path)
    check_replaceable(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(
        prefix=f".{path.name}.", suffix=suffix or path.suffix, dir=path.parent
    )
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        writer(tmp_path)
        os.replace(tmp_path, path)
    except BaseException:
        tmp_path.unlink(missing_ok=True)
        raise
    return path


def check_replaceable(path: str | Path, field: str = "output") -> Path:
    """``path`` when it is absent or a regular file (so an atomic rename may replace it)."""
    path = Path(path)
    if path.is_dir():
        raise InputError(path, "is a directory; give a file name", field)
    if os.path.lexists(path) and not path.is_file():
        raise InputError(path, "exists and is not a regular file (a device, pipe or socket)", field)
    return path


def write_image(path: str | Path, image) -> Path:
    """cv2.imwrite, atomically, raising OSError when OpenCV cannot encode the format."""
    import cv2

    if not cv2.haveImageWriter(str(path)):  # checked first: no temporary file for nothing
        raise OSError(f"no image encoder for {Path(path).suffix or 'a name without suffix'}")

    def _w(tmp: Path) -> None:
        try:
            ok = cv2.imwrite(str(tmp), image)
        except cv2.error as exc:  # OpenCV raises (not returns False) for some formats
            raise OSError(
                f"cannot write image {path}: {str(exc).strip().splitlines()[-1]}"
            ) from None
        if not ok:
            raise OSError(f"cannot write image {path}")

    return write_atomic(path, _w)
