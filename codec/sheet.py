"""Printable sheets: one tag per letter page, the ID printed small below it.

PDF pages are drawn with matplotlib (``PdfPages``); the tag is placed at its exact physical
width (default 15.5 cm, the thesis's 600 px tag on letter paper, §3.3.3); its white quiet
zone is the paper around it (at least 3 cm each side at 15.5 cm).  PNG pages are 2550 x 3300 px
(letter at 300 dpi); with several IDs each page is its own file, ``STEM_IIII.png``.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from codec.render import render
from plumbing.atomic import write_atomic, write_image
from plumbing.errors import InputError

LETTER_IN = (8.5, 11.0)
DPI = 300
DEFAULT_WIDTH_CM = 15.5


def _check(ids: list[int], width_cm: float) -> list[np.ndarray]:
    if not ids:
        raise InputError("<arg>", "no tag IDs given", "ids")
    if not 1.0 <= width_cm <= 20.0:
        raise InputError(
            "<arg>", f"tag width must be 1..20 cm on letter paper, got {width_cm}", "width_cm"
        )
    # No drawn quiet zone: the white paper around the tag is the quiet zone (a 2-cell drawn one
    # would not fit a 15.5 cm tag across letter paper).
    return [render(i, 600, quiet_zone=0) for i in ids]  # validates every ID before any output


def page_png(tag: np.ndarray, tag_id: int, width_cm: float) -> np.ndarray:
    w, h = int(LETTER_IN[0] * DPI), int(LETTER_IN[1] * DPI)
    page = np.full((h, w), 255, np.uint8)
    black_px = int(round(width_cm / 2.54 * DPI))
    full = int(round(black_px * tag.shape[0] / 600))
    img = cv2.resize(tag, (full, full), interpolation=cv2.INTER_NEAREST)
    x0, y0 = (w - full) // 2, (h - full) // 3
    page[y0 : y0 + full, x0 : x0 + full] = img
    text = f"RCTag {tag_id}"
    (tw, th), _ = cv2.getTextSize(text, cv2.FONT_HERSHEY_SIMPLEX, 1.2, 2)
    cv2.putText(
        page,
        text,
        ((w - tw) // 2, y0 + full + th + 20),
        cv2.FONT_HERSHEY_SIMPLEX,
        1.2,
        0,
        2,
        cv2.LINE_AA,
    )
    return page


def write_sheet(ids: list[int], out: str | Path, width_cm: float = DEFAULT_WIDTH_CM) -> list[Path]:
    """Write the sheet; returns the files written.  Format from the suffix: .pdf or .png."""
    out = Path(out)
    suffix = out.suffix.lower()
    if suffix not in (".pdf", ".png"):
        raise InputError(out, "sheet output must end in .pdf or .png", "output")
    tags = _check(ids, width_cm)
    if suffix == ".png":
        if len(ids) == 1:
            return [write_image(out, page_png(tags[0], ids[0], width_cm))]
        paths = [out.with_name(f"{out.stem}_{i:04d}.png") for i in ids]
        return [write_image(p, page_png(t, i, width_cm)) for p, t, i in zip(paths, tags, ids)]

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.backends.backend_pdf import PdfPages

    def _pdf(tmp: Path) -> None:
        with PdfPages(tmp) as pdf:
            for tag, tag_id in zip(tags, ids):
                fig = plt.figure(figsize=LETTER_IN)
                side_in = width_cm / 2.54 * tag.shape[0] / 600
                left = (LETTER_IN[0] - side_in) / 2 / LETTER_IN[0]
                bottom = 1 - (LETTER_IN[1] / 3 + side_in) / LETTER_IN[1]
                ax = fig.add_axes([left, bottom, side_in / LETTER_IN[0], side_in / LETTER_IN[1]])
                ax.imshow(tag, cmap="gray", vmin=0, vmax=255, interpolation="nearest")
                ax.set_axis_off()
                fig.text(0.5, bottom - 0.02, f"RCTag {tag_id}", ha="center", va="top", fontsize=9)
                pdf.savefig(fig)
                plt.close(fig)

    return [write_atomic(out, _pdf)]
