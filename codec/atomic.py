"""Atomic file output: write to a temporary file beside the target, then rename over it."""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable
from pathlib import Path


def write_atomic(
    path: str | Path, writer: Callable[[Path], None], suffix: str | None = None
) -> Path:
    """Call ``writer(tmp_path)`` and move the result to ``path``; on failure no file is left."""
    path = Path(path)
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


def write_image(path: str | Path, image) -> Path:
    """cv2.imwrite, atomically, raising OSError when OpenCV cannot encode the format."""
    import cv2

    def _w(tmp: Path) -> None:
        if not cv2.imwrite(str(tmp), image):
            raise OSError(f"cannot write image {path}")

    return write_atomic(path, _w)
