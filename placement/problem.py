"""The placement problem: a grid, the candidate poses with their visibility grids, the waypoints.

:class:`PlacementProblem` precomputes everything the scorers and optimizers need:

* the free cells in a compact index ``0..F-1`` (``cell_index`` maps the grid to it) and a
  4-neighbour table ``nbr`` — patches use 4-connectivity (see :mod:`placement.patches`);
* each candidate's visibility grid as a CSR list of compact cell indices
  (``vis_indptr``/``vis_cells``) and its bounding box (for the incremental evaluation);
* the waypoint cells.

**Units.**  Scores and areas are reported in **dm²** (square decimetres, 0.01 m²): on the
thesis's decimetre grid that is exactly the cell count its tables use; on other grids a cell
counts ``(resolution / 0.1)²`` dm².  ``cell_area_dm2`` holds the factor.

**Grid.**  By default the problem lives on the map's own grid.  ``cell_size`` resamples it to a
coarser grid first (an integer factor; a coarse cell is free only if all its sub-cells are,
occupied if any is occupied, else unknown) — e.g. ``cell_size=0.1`` turns a 5 cm SLAM map into
the thesis's decimetre grid, four times fewer cells.  Waypoints that land on a non-free cell of
the coarse grid move to the nearest free cell.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from scipy import ndimage as ndi

from placement.candidates import candidate_poses
from placement.occupancy import FREE, OCCUPIED, UNKNOWN, OccupancyMap
from placement.site import MarkerModel, Site
from placement.visibility import visibility_batch
from plumbing.errors import InputError

DM2_PER_M2 = 100.0
BBOX_MARGIN = 2  # cells around V ∪ marker cell, see patches.add_eval


def resample_map(occ: OccupancyMap, cell_size: float) -> OccupancyMap:
    """Coarsen ``occ`` by the integer factor ``round(cell_size / resolution)`` (>= 1).

    A coarse cell is OCCUPIED if any fine cell in it is, FREE only if all of them are (a block
    that runs past the map's edge is never free), else UNKNOWN.  Block-wise reductions, not a
    padded copy: a factor larger than the map must not allocate factor² cells.
    """
    rows, cols = occ.shape
    factor = int(round(min(cell_size / occ.resolution, max(rows, cols))))
    if factor <= 1:
        return occ
    r0, c0 = np.arange(0, rows, factor), np.arange(0, cols, factor)

    def blocks(fn: np.ufunc, mask: np.ndarray) -> np.ndarray:
        return fn.reduceat(fn.reduceat(mask, r0, axis=0), c0, axis=1)

    any_occ = blocks(np.logical_or, occ.state == OCCUPIED)
    all_free = blocks(np.logical_and, occ.state == FREE)
    if rows % factor:
        all_free[-1, :] = False
    if cols % factor:
        all_free[:, -1] = False
    state = np.full(any_occ.shape, UNKNOWN, np.uint8)
    state[all_free] = FREE
    state[any_occ] = OCCUPIED
    return OccupancyMap(state, occ.resolution * factor, occ.origin, occ.source)


def _visibility_in_blocks(occ, candidates, model, free, progress, blocks: int = 20):
    """:func:`visibility_batch` in ``blocks`` pieces, reporting ``progress(done, total)`` after
    each (the largest phase before an optimizer starts: minutes on a big real map).  The CSR
    result is the same as one call's: each candidate's grid is independent of the others."""
    n = len(candidates)
    if progress is None or n <= blocks:
        out = visibility_batch(occ, candidates, model, free)
        if progress is not None:
            progress(n, n)
        return out
    edges = np.linspace(0, n, blocks + 1).round().astype(np.int64)
    ptrs, rows, cols = [np.zeros(1, np.int64)], [], []
    for a, b in zip(edges[:-1], edges[1:]):
        ip, r, c = visibility_batch(occ, candidates[a:b], model, free)
        ptrs.append(np.asarray(ip[1:], dtype=np.int64) + ptrs[-1][-1])
        rows.append(r)
        cols.append(c)
        progress(int(b), n)
    return np.concatenate(ptrs), np.concatenate(rows), np.concatenate(cols)


@dataclass
class PlacementProblem:
    """Everything precomputed for scoring selections of candidate poses.

    ``candidates`` is ``(N, 3)`` x, y (m), theta (rad).  A *selection* is a sequence of
    candidate indices ``0..N-1`` without repeats.
    """

    occ: OccupancyMap
    model: MarkerModel
    candidates: np.ndarray
    waypoints: np.ndarray  # (M, 2) metres, as given
    cell_index: np.ndarray  # (rows, cols) int32, compact free index or -1
    frow: np.ndarray  # (F,) int32
    fcol: np.ndarray  # (F,) int32
    nbr: np.ndarray  # (F, 4) int32
    vis_indptr: np.ndarray  # (N+1,) int64
    vis_cells: np.ndarray  # (nnz,) int32 compact indices
    bbox: np.ndarray  # (N, 4) int32 r0, r1, c0, c1
    wp_cells: np.ndarray  # (M,) int32 compact indices
    sample_fraction: float | None = None
    seed: int | None = None
    site: Site | None = None
    extra: dict = field(default_factory=dict)

    # ---- sizes and units -----------------------------------------------------------------
    @property
    def n_candidates(self) -> int:
        return int(self.candidates.shape[0])

    @property
    def n_cells(self) -> int:
        return int(self.frow.shape[0])

    @property
    def n_waypoints(self) -> int:
        return int(self.wp_cells.shape[0])

    @property
    def free(self) -> np.ndarray:
        return self.cell_index >= 0

    @property
    def cell_area_dm2(self) -> float:
        """dm² per cell (1.0 on a decimetre grid)."""
        return (self.occ.resolution * 10.0) ** 2

    # ---- construction --------------------------------------------------------------------
    @classmethod
    def from_site(
        cls,
        site: Site,
        sample_fraction: float = 0.15,
        seed: int | None = None,
        candidates: np.ndarray | None = None,
        cell_size: float | None = None,
        progress=None,
    ) -> PlacementProblem:
        """Build from a :class:`Site`; candidates sampled at ``sample_fraction`` unless given.

        ``progress(done, total)``: called as the candidates' visibility grids are computed."""
        prob = cls.from_map(
            site.map,
            site.waypoints,
            site.marker_model,
            sample_fraction=sample_fraction,
            seed=seed,
            candidates=candidates,
            cell_size=cell_size,
            progress=progress,
        )
        prob.site = site
        return prob

    @classmethod
    def from_map(
        cls,
        occ: OccupancyMap,
        waypoints: np.ndarray,
        model: MarkerModel | None = None,
        sample_fraction: float = 0.15,
        seed: int | None = None,
        candidates: np.ndarray | None = None,
        cell_size: float | None = None,
        progress=None,
    ) -> PlacementProblem:
        model = model or MarkerModel()
        if cell_size is not None:
            if not (math.isfinite(cell_size) and cell_size > 0):
                raise InputError("<arg>", f"must be a positive size in m, got {cell_size}", "cell")
            occ = resample_map(occ, cell_size)
        sampled: float | None = sample_fraction  # None: the candidates were given
        if candidates is None:
            candidates = candidate_poses(occ, sample_fraction, seed)
        else:
            sampled = None
        candidates = np.asarray(candidates, dtype=np.float64).reshape(-1, 3)
        free = occ.state == FREE
        rows, cols = occ.shape
        cell_index = np.full((rows, cols), -1, np.int32)
        fr, fc = np.nonzero(free)
        cell_index[fr, fc] = np.arange(fr.size, dtype=np.int32)
        nbr = np.full((fr.size, 4), -1, np.int32)
        for d, (dr, dc) in enumerate(((1, 0), (-1, 0), (0, -1), (0, 1))):
            rr, cc = fr + dr, fc + dc
            ok = (rr >= 0) & (rr < rows) & (cc >= 0) & (cc < cols)
            nbr[ok, d] = cell_index[rr[ok], cc[ok]]
        indptr, vr, vc = _visibility_in_blocks(occ, candidates, model, free, progress)
        vis_cells = cell_index[vr, vc].astype(np.int32)
        # bounding boxes of V ∪ the marker cell, plus a margin
        mr, mc = occ.world_to_cell(candidates[:, 0], candidates[:, 1])
        mr = np.clip(np.atleast_1d(mr), 0, rows - 1)
        mc = np.clip(np.atleast_1d(mc), 0, cols - 1)
        bbox = np.empty((len(candidates), 4), np.int32)
        for j in range(len(candidates)):
            a, b = indptr[j], indptr[j + 1]
            r_all = np.append(vr[a:b], mr[j])
            c_all = np.append(vc[a:b], mc[j])
            bbox[j] = (
                max(0, r_all.min() - BBOX_MARGIN),
                min(rows - 1, r_all.max() + BBOX_MARGIN),
                max(0, c_all.min() - BBOX_MARGIN),
                min(cols - 1, c_all.max() + BBOX_MARGIN),
            )
        wps = np.asarray(waypoints, dtype=np.float64).reshape(-1, 2)
        if len(wps) == 0:
            raise InputError("<site>", "the route has no waypoints", "route")
        wp_cells = _snap_waypoints(occ, free, cell_index, wps)
        return cls(
            occ=occ,
            model=model,
            candidates=candidates,
            waypoints=wps,
            cell_index=cell_index,
            frow=fr.astype(np.int32),
            fcol=fc.astype(np.int32),
            nbr=nbr,
            vis_indptr=indptr.astype(np.int64),
            vis_cells=vis_cells,
            bbox=bbox,
            wp_cells=wp_cells,
            sample_fraction=sampled,
            seed=seed,
        )

    # ---- helpers -------------------------------------------------------------------------
    def check_selection(self, indices: Sequence[int]) -> np.ndarray:
        """Validate a selection; returns it as an int64 array."""
        sel = np.asarray(list(indices), dtype=np.int64).reshape(-1)
        if sel.size and (sel.min() < 0 or sel.max() >= self.n_candidates):
            raise ValueError(f"candidate index out of range 0..{self.n_candidates - 1}")
        if np.unique(sel).size != sel.size:
            raise ValueError("a selection must not repeat a candidate")
        return sel

    def visible_cells(self, j: int) -> np.ndarray:
        """Compact indices of the free cells candidate ``j`` sees."""
        return self.vis_cells[self.vis_indptr[j] : self.vis_indptr[j + 1]]

    def visibility_grid_of(self, j: int) -> np.ndarray:
        """Dense bool grid of candidate ``j``'s visibility grid."""
        return self.to_grid(np.isin(np.arange(self.n_cells), self.visible_cells(j)), False)

    def to_grid(self, values: np.ndarray, fill: float = 0) -> np.ndarray:
        """Scatter a per-free-cell array ``(F,)`` to the grid, ``fill`` on non-free cells."""
        values = np.asarray(values)
        out = np.full(self.occ.shape, fill, dtype=values.dtype)
        out[self.frow, self.fcol] = values
        return out

    def overlap_counts(self, indices: Sequence[int]) -> np.ndarray:
        """Number of selected visibility grids covering each free cell, ``(F,)`` int64."""
        sel = self.check_selection(indices)
        if sel.size == 0:
            return np.zeros(self.n_cells, np.int64)
        parts = [self.visible_cells(j) for j in sel]
        return np.bincount(np.concatenate(parts), minlength=self.n_cells)

    def candidate_signatures(self) -> np.ndarray:
        """Every cell's set of candidates that see it: ``(F, ceil(N/64))`` uint64 bitmasks
        (bit ``j`` = candidate ``j``), computed once.  Restrict to a selection with
        :meth:`selection_mask` (``sig & mask``); the optimizers use the compact per-selection
        :meth:`signatures` instead (k bits, usually one word)."""
        if "cand_sig" not in self.extra:
            from placement.patches import build_signatures

            words = max(1, -(-self.n_candidates // 64))
            sel = np.arange(self.n_candidates, dtype=np.int64)
            self.extra["cand_sig"] = build_signatures(
                self.vis_indptr, self.vis_cells, sel, self.n_cells, words
            )
        return self.extra["cand_sig"]

    def selection_mask(self, indices: Sequence[int]) -> np.ndarray:
        """Word mask of a selection for :meth:`candidate_signatures`."""
        sel = self.check_selection(indices)
        words = max(1, -(-self.n_candidates // 64))
        mask = np.zeros(words, np.uint64)
        for j in sel:
            mask[j // 64] |= np.uint64(1) << np.uint64(j % 64)
        return mask

    def signatures(self, indices: Sequence[int]) -> np.ndarray:
        """Bitmask signatures ``(F, W)`` uint64: bit ``s`` = the marker in slot ``s`` sees it."""
        from placement.patches import build_signatures

        sel = self.check_selection(indices)
        words = max(1, -(-sel.size // 64))
        return build_signatures(self.vis_indptr, self.vis_cells, sel, self.n_cells, words)


def _snap_waypoints(occ, free, cell_index, wps) -> np.ndarray:
    r, c = occ.world_to_cell(wps[:, 0], wps[:, 1])
    r = np.atleast_1d(r)
    c = np.atleast_1d(c)
    inside = (r >= 0) & (r < occ.shape[0]) & (c >= 0) & (c < occ.shape[1])
    if not inside.all():
        i = int(np.flatnonzero(~inside)[0])
        raise InputError("<site>", f"waypoint {i} is off the map", f"route.{i}")
    if not free.any():
        raise InputError(occ.source, "the map has no free cells")
    ok = free[r, c]
    if not ok.all():
        _, (ir, ic) = ndi.distance_transform_edt(~free, return_indices=True)
        r, c = np.where(ok, r, ir[r, c]), np.where(ok, c, ic[r, c])
    return cell_index[r, c].astype(np.int32)


def make_problem(site: Site, poses, progress: bool = False) -> PlacementProblem:
    """The :class:`PlacementProblem` of ``site`` with candidate poses ``(N, 3)``; ``progress``
    shows the visibility precompute on stderr."""
    from plumbing.progress import ProgressLine

    bar = ProgressLine(f"visibility of {len(poses)} candidates", enabled=progress)
    try:
        return PlacementProblem.from_site(
            site, candidates=np.asarray(poses, dtype=float).reshape(-1, 3), progress=bar
        )
    finally:
        bar.close()


__all__ = ["DM2_PER_M2", "PlacementProblem", "make_problem", "resample_map"]
