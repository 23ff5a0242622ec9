"""Labelled image folders for ``rctag tune`` and ``rctag visibility``.

Convention: a folder holds images and one ``labels.csv`` with a header row and the columns

=============  ==========================================================================
``filename``   image file name, relative to the folder
``tag_id``     the RCTag ID visible in the image, or ``-1`` when the image holds no tag
``distance_m`` camera-to-tag distance in metres (``nan`` when unknown)
``angle_deg``  the tag's turn about its vertical axis relative to facing the camera, in
               degrees, signed (left negative), as in the thesis's fig. 3.15
=============  ==========================================================================

Extra columns (e.g. ``camera``, ``lighting``) are allowed and ignored.  ``rctag synth DIR``
writes such a folder from synthetic scenes (:mod:`codec.synth`).
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from plumbing.atomic import write_atomic, write_image
from plumbing.errors import InputError

LABELS_FILE = "labels.csv"
COLUMNS = ("filename", "tag_id", "distance_m", "angle_deg")
MAX_ROWS = 200_000
MAX_TOTAL_PIXELS = 2_000_000_000  # 2 GB of gray images: about 6500 VGA frames


@dataclass(frozen=True)
class Label:
    filename: str
    tag_id: int
    distance_m: float
    angle_deg: float


def load_labels(folder: str | Path) -> list[Label]:
    folder = Path(folder)
    if not folder.is_dir():
        raise InputError(folder, "not a folder")
    path = folder / LABELS_FILE
    if not path.is_file():
        raise InputError(path, "missing: a labelled folder needs labels.csv (see codec/labels.py)")
    if path.stat().st_size > 50 * 2**20:
        raise InputError(path, "labels file is larger than 50 MiB")
    try:
        out = _read_rows(path)
    except UnicodeDecodeError as err:
        raise InputError(path, f"not UTF-8 text (byte {err.start})") from None
    except csv.Error as err:  # a NUL byte, a field over csv's size limit, a stray quote
        raise InputError(path, f"malformed CSV: {err}") from None
    if not out:
        raise InputError(path, "no labelled images")
    return out


def _read_rows(path: Path) -> list[Label]:
    with path.open(newline="", encoding="utf-8") as fh:
        reader = csv.DictReader(fh)
        missing = [c for c in COLUMNS if c not in (reader.fieldnames or [])]
        if missing:
            raise InputError(path, f"missing column(s) {', '.join(missing)}", "header")
        out = []
        for n, row in enumerate(reader, start=2):
            if n > MAX_ROWS:
                raise InputError(path, f"more than {MAX_ROWS} rows")
            out.append(_parse_row(path, n, row))
    return out


def _parse_row(path: Path, n: int, row: dict) -> Label:
    name = (row.get("filename") or "").strip()
    parts = Path(name).parts
    if not name or not name.isprintable() or Path(name).is_absolute() or ".." in parts:
        raise InputError(path, f"bad file name {name!r}", f"line {n}: filename")
    try:
        tag_id = int(row["tag_id"])
    except (TypeError, ValueError):
        raise InputError(
            path, f"tag_id must be an integer, got {row['tag_id']!r}", f"line {n}: tag_id"
        ) from None
    if not -1 <= tag_id < 4096:
        raise InputError(path, f"tag_id {tag_id} outside -1..4095", f"line {n}: tag_id")
    vals = []
    for col in ("distance_m", "angle_deg"):
        try:
            v = float(row[col])
        except (TypeError, ValueError):
            raise InputError(
                path, f"{col} must be a number, got {row[col]!r}", f"line {n}: {col}"
            ) from None
        if math.isinf(v):
            raise InputError(path, f"{col} must be finite", f"line {n}: {col}")
        vals.append(v)
    return Label(name, tag_id, vals[0], vals[1])


def write_labels(folder: str | Path, labels: list[Label]) -> Path:
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(COLUMNS)
    for lb in labels:
        w.writerow([lb.filename, lb.tag_id, f"{lb.distance_m:.3f}", f"{lb.angle_deg:.1f}"])
    return write_atomic(Path(folder) / LABELS_FILE, lambda p: p.write_text(buf.getvalue()))


def make_labelled_set(
    folder: str | Path,
    distances: list[float],
    angles: list[float],
    per_cell: int = 2,
    seed: int = 0,
    harsh: float = 1.0,
    n_empty: int = 0,
    tag_id: int | None = None,
) -> list[Label]:
    """Write synthetic labelled images (one tag each, random valid ID unless ``tag_id``)."""
    from codec.code_table import valid_ids
    from codec.synth import Effects, scene

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    ids = valid_ids()
    labels = []
    k = 0
    for di, d in enumerate(distances):
        for ai, a in enumerate(angles):
            for r in range(per_cell):
                rng = np.random.default_rng([seed, di, ai, r])
                tid = int(ids[rng.integers(len(ids))]) if tag_id is None else int(tag_id)
                img, _ = scene(
                    rng, "rctag", tid, float(d), float(a), Effects.random(rng, harsh), roll_deg=0.0
                )
                name = f"img_{k:05d}.png"
                write_image(folder / name, img)
                labels.append(Label(name, tid, float(d), float(a)))
                k += 1
    for e in range(n_empty):
        rng = np.random.default_rng([seed, 10_000, e])
        img, _ = scene(rng, None, 0, 1.0, 0.0, Effects.random(rng, harsh))
        name = f"img_{k:05d}.png"
        write_image(folder / name, img)
        labels.append(Label(name, -1, float("nan"), float("nan")))
        k += 1
    write_labels(folder, labels)
    return labels


def load_labelled_images(folder: str | Path) -> tuple[list[Label], list[np.ndarray]]:
    """Labels and their images (uint8 gray); a missing/unreadable image raises InputError."""
    from codec.image_input import load_image

    folder = Path(folder)
    labels = load_labels(folder)
    images, total = [], 0
    for lb in labels:
        images.append(load_image(folder / lb.filename))
        total += images[-1].size
        if total > MAX_TOTAL_PIXELS:  # every image is held at once: bound the memory
            raise InputError(
                folder, f"the labelled images hold more than {MAX_TOTAL_PIXELS} pixels in all"
            )
    return labels, images
