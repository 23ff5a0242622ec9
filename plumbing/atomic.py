"""Atomic file output: write to a temporary file beside the target, then rename over it.

Every file a command writes goes through :func:`write_atomic`, so a failed or killed command
leaves either the old file or the new one, never half of one, and never renames over a
directory or a device node.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable
from pathlib import Path

from plumbing.errors import InputError


def write_atomic(
    path: str | Path, writer: Callable[[Path], object], suffix: str | None = None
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
        # mkstemp makes the file 0600; give it the mode a plain open() would have given.
        os.chmod(tmp_path, 0o666 & ~_umask())
        os.replace(tmp_path, path)
    except BaseException:
        tmp_path.unlink(missing_ok=True)
        raise
    return path


def atomic_write_bytes(path: str | Path, data: bytes) -> Path:
    """``data`` written to ``path`` through :func:`write_atomic`."""
    return write_atomic(path, lambda tmp: tmp.write_bytes(data), suffix=".tmp")


def atomic_write_text(path: str | Path, text: str) -> Path:
    """``text`` written to ``path`` as UTF-8 through :func:`write_atomic`."""
    return atomic_write_bytes(path, text.encode("utf-8"))


def _umask() -> int:
    """The process's umask: read from /proc on Linux, else set and set straight back (a
    moment in which another thread's new file would get 0o022)."""
    try:
        with open("/proc/self/status", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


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
