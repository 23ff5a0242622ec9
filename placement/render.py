"""Pictures of a placement, like thesis figs. 3.7 and 5.4.

The map (walls dark, unknown grey, free space pale orange as in fig. 3.6), the patches of the
overlay grid coloured (each maximal connected region seen by the same *set* of markers gets its
own colour; the patches that hold a waypoint are drawn opaque, the others faded), every
visibility grid outlined in blue, the route and its numbered waypoints in red, and the markers
as white circles with a tick in their facing direction and their tag ID.

Rendering uses matplotlib's Agg canvas directly (no pyplot state), and writes atomically.
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from placement.occupancy import FREE, OCCUPIED
from placement.placement_file import Placement
from placement.site import Site

WALL = (0.106, 0.165, 0.286)  # dark blue, the thesis's non-navigable colour
UNKNOWN_RGB = (0.62, 0.62, 0.62)
FREE_RGB = (0.988, 0.894, 0.741)  # pale orange: navigable, seen by no marker
OUTLINE = "#1f5fd6"


def visibility_stack(site: Site, poses: np.ndarray) -> np.ndarray:
    """(M, rows, cols) bool visibility grids of the marker poses."""
    from placement.visibility import visibility_grid

    poses = np.asarray(poses, dtype=float).reshape(-1, 3)
    out = np.zeros((len(poses), *site.map.shape), dtype=bool)
    for i, (x, y, t) in enumerate(poses):
        out[i] = visibility_grid(site.map, float(x), float(y), float(t), site.marker_model)
    return out


def patch_labels(free: np.ndarray, grids: np.ndarray, connectivity: int = 1) -> np.ndarray:
    """Patch label per cell (0 = not free): maximal connected regions with one signature.

    ``connectivity`` 1 = 4-neighbour, 2 = 8-neighbour (skimage convention).
    """
    from skimage.measure import label

    rows, cols = free.shape
    if len(grids) == 0:
        sig = np.zeros(free.size, dtype=np.int64)
    else:
        packed = np.packbits(grids.reshape(len(grids), -1), axis=0)  # (B, cells)
        _, sig = np.unique(np.ascontiguousarray(packed.T), axis=0, return_inverse=True)
        sig = sig.reshape(-1)
    sig = sig.reshape(rows, cols) + 1
    sig[~free] = 0
    return label(sig, background=0, connectivity=connectivity)


def render_site(
    site: Site,
    poses: np.ndarray,
    ids=None,
    path: str | Path | None = None,
    title: str | None = None,
    connectivity: int = 1,
    dpi: int = 110,
    show_patches: bool = True,
    candidates: np.ndarray | None = None,
) -> bytes:
    """Render markers ``poses`` (M, 3) on ``site``; returns the PNG bytes (and writes ``path``)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.colors import hsv_to_rgb
    from matplotlib.figure import Figure
    from skimage.measure import find_contours

    occ = site.map
    poses = np.asarray(poses, dtype=float).reshape(-1, 3)
    ids = list(ids) if ids is not None else list(range(len(poses)))
    res, (ox, oy) = occ.resolution, occ.origin
    rows, cols = occ.shape

    rgb = np.empty((rows, cols, 3))
    rgb[:] = UNKNOWN_RGB
    rgb[occ.state == OCCUPIED] = WALL
    free = occ.state == FREE
    rgb[free] = FREE_RGB
    grids = visibility_stack(site, poses)
    if show_patches and len(poses):
        labels = patch_labels(free, grids, connectivity)
        seen = grids.any(axis=0)
        n = int(labels.max())
        # Golden-ratio hues: neighbouring labels get well separated colours, deterministically.
        h = (np.arange(n + 1) * 0.61803398875) % 1.0
        s = 0.45 + 0.35 * ((np.arange(n + 1) * 7) % 3) / 2
        palette = hsv_to_rgb(np.stack([h, s, np.full(n + 1, 0.92)], axis=1))
        wp_labels = set()
        for x, y in site.waypoints:
            r, c = occ.world_to_cell(x, y)
            if occ.in_bounds(r, c):
                wp_labels.add(int(labels[r, c]))
        strong = np.zeros(n + 1, dtype=bool)
        strong[list(wp_labels)] = True
        cell_col = palette[labels]
        alpha = np.where(strong[labels], 1.0, 0.45)[..., None]
        mix = alpha * cell_col + (1 - alpha) * np.asarray(FREE_RGB)
        covered = free & seen
        rgb[covered] = mix[covered]

    extent = (ox, ox + cols * res, oy, oy + rows * res)
    aspect = rows / max(cols, 1)
    width_in = 9.0
    fig = Figure(figsize=(width_in, max(3.0, width_in * aspect + 0.6)), dpi=dpi)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    ax.imshow(rgb, origin="lower", extent=extent, interpolation="nearest")
    for g in grids:
        for cont in find_contours(np.pad(g, 1).astype(float), 0.5):
            # contour coords are (row, col) in the padded grid; cell centres at +0.5
            xs = ox + (cont[:, 1] - 1 + 0.5) * res
            ys = oy + (cont[:, 0] - 1 + 0.5) * res
            ax.plot(xs, ys, color=OUTLINE, lw=0.8, alpha=0.9)
    if candidates is not None and len(candidates):
        c = np.asarray(candidates)
        ax.plot(c[:, 0], c[:, 1], ".", color="#ff7f0e", ms=2.5, label="candidates")
    wps = site.waypoints
    ax.plot(wps[:, 0], wps[:, 1], "-", color="#2aa198", lw=1.0, alpha=0.9)
    ax.plot(wps[:, 0], wps[:, 1], "o", color="#d62728", ms=4.5, zorder=5)
    span = max(extent[1] - extent[0], extent[3] - extent[2])
    off = 0.012 * span
    for i, (x, y) in enumerate(wps, start=1):
        ax.annotate(
            str(i), (x, y), xytext=(x + off, y + off), fontsize=7, color="#8b0000", zorder=6
        )
    tick = 0.02 * span
    for (x, y, t), tag in zip(poses, ids):
        ax.plot([x, x + tick * np.cos(t)], [y, y + tick * np.sin(t)], color="k", lw=1.0, zorder=7)
        ax.plot(x, y, "o", mfc="white", mec="k", ms=5.5, mew=0.8, zorder=8)
        ax.annotate(str(tag), (x, y), xytext=(x - off, y - 1.8 * off), fontsize=6, zorder=9)
    ax.set_xlim(extent[0], extent[1])
    ax.set_ylim(extent[2], extent[3])
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal")
    if title:
        ax.set_title(title, fontsize=9)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    data = buf.getvalue()
    if path is not None:
        from plumbing.atomic import atomic_write_bytes

        atomic_write_bytes(Path(path), data)
    return data


def render_placement(
    placement: Placement, path: str | Path | None = None, connectivity: int = 1, **kw
) -> bytes:
    """Render a loaded :class:`Placement` (title from its provenance)."""
    prov = placement.provenance or {}
    bits = [placement.site.name, f"{len(placement.markers)} markers"]
    if prov.get("algorithm"):
        bits.append(str(prov["algorithm"]).upper())
    if prov.get("score") is not None:
        bits.append(f"score {prov['score']:.6g} ({prov.get('scorer') or 'set'})")
    return render_site(
        placement.site,
        placement.poses(),
        placement.ids.tolist(),
        path,
        title=" - ".join(bits),
        connectivity=connectivity,
        **kw,
    )


__all__ = ["patch_labels", "render_placement", "render_site", "visibility_stack"]
