"""The default scorer: g' (eq. 3.15) with patches labelled by the set of markers seeing them.

f'(w) = area of the 4-connected patch of free cells holding waypoint ``w`` whose cells all have
the same marker set; g' = Σ_w f'(w), in dm² (see :mod:`placement.problem`).  Waypoints that share
a patch each count its area (eq. 3.15 sums over waypoints).

Evaluation floods from each waypoint only (never labels the whole map).  The
:class:`SetEvaluator` adds the incremental path the optimizers use: a *base* (the waypoint
patches of a selection) is computed once, then "base plus candidate j" costs about the size of
j's visibility grid (:func:`placement.patches.add_eval`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from placement.patches import (
    add_eval,
    add_eval_many,
    build_signatures,
    flood_waypoints,
    full_mask,
    patch_keys,
    set_slot,
    swap_accept,
    swap_eval,
    touched_keys,
)
from placement.problem import PlacementProblem


@dataclass
class Base:
    """Waypoint patches of a selection: per-cell patch id (-1 outside), areas (cells)."""

    indices: tuple[int, ...]
    cell_patch: np.ndarray
    patch_area: np.ndarray
    wp_patch: np.ndarray

    def score_cells(self) -> int:
        return int(self.patch_area[self.wp_patch].sum())


class SetEvaluator:
    """Full and incremental evaluation of the ``set`` scorer on one problem."""

    def __init__(self, problem: PlacementProblem) -> None:
        self.p = problem
        f = problem.n_cells
        self._cell_patch = np.full(f, -1, np.int32)
        self._stack = np.empty(max(1, f), np.int32)
        self._work = np.zeros((max(1, f), 4), np.int32)
        self._stamp = np.zeros(2, np.int64)  # epoch, cells of the last swap's new patches
        self._out = np.zeros(problem.n_waypoints, np.int64)

    def _flood(self, indices: Sequence[int]):
        p = self.p
        sel = np.asarray(list(indices), dtype=np.int64)
        words = max(1, -(-sel.size // 64))
        sig = build_signatures(p.vis_indptr, p.vis_cells, sel, p.n_cells, words)
        areas, wp_patch, n = flood_waypoints(
            sig, full_mask(words), p.nbr, p.wp_cells, self._cell_patch, self._stack
        )
        return areas, wp_patch, n

    def waypoint_cells(self, indices: Sequence[int]) -> np.ndarray:
        """f'(w) per waypoint in cells."""
        areas, wp_patch, n = self._flood(indices)
        self._cell_patch[self._stack[:n]] = -1
        return areas[wp_patch]

    def full(self, indices: Sequence[int]) -> float:
        return float(self.waypoint_cells(indices).sum()) * self.p.cell_area_dm2

    def make_base(self, indices: Sequence[int]) -> Base:
        areas, wp_patch, n = self._flood(indices)
        cell_patch = self._cell_patch.copy()
        self._cell_patch[self._stack[:n]] = -1
        return Base(tuple(int(i) for i in indices), cell_patch, areas, wp_patch)

    def add_cells(self, base: Base, j: int) -> int:
        """g'(base ∪ {j}) in cells; per-waypoint areas are left in ``self.last_areas``."""
        p = self.p
        a, b = p.vis_indptr[j], p.vis_indptr[j + 1]
        return int(
            add_eval(
                base.cell_patch,
                base.patch_area,
                base.wp_patch,
                p.wp_cells,
                p.nbr,
                p.frow,
                p.fcol,
                p.vis_cells[a:b],
                p.bbox[j],
                self._work,
                self._stamp,
                self._out,
            )
        )

    def add_many(self, base: Base, js) -> np.ndarray:
        """g'(base ∪ {j}) in dm² for every j in ``js`` (one numba call)."""
        p = self.p
        cells = add_eval_many(
            base.cell_patch,
            base.patch_area,
            base.wp_patch,
            p.wp_cells,
            p.nbr,
            p.frow,
            p.fcol,
            p.vis_indptr,
            p.vis_cells,
            p.bbox,
            np.asarray(js, dtype=np.int64),
            self._work,
            self._stamp,
            self._out,
        )
        return cells.astype(np.float64) * p.cell_area_dm2

    def base_score(self, base: Base) -> float:
        return base.score_cells() * self.p.cell_area_dm2

    def touch_keys(self, base: Base, js) -> list[frozenset]:
        """Per candidate, the waypoint patches of ``base`` its grid touches, as (key, area)
        pairs (key = smallest cell index).  Equal sets in two greedy rounds mean the same
        patches, so the candidate's score change carries over (see ``optimizers.gh``)."""
        keys = patch_keys(base.cell_patch, len(base.patch_area))
        if not hasattr(self, "_kscratch"):
            self._kscratch = np.zeros(max(1, self.p.n_cells), np.int32)
            self._kstamp = np.zeros(1, np.int64)
        indptr, ka = touched_keys(
            base.cell_patch,
            keys,
            base.patch_area,
            self.p.vis_indptr,
            self.p.vis_cells,
            np.asarray(js, dtype=np.int64),
            self._kscratch,
            self._kstamp,
        )
        pairs = list(map(tuple, ka.tolist()))
        return [frozenset(pairs[indptr[t] : indptr[t + 1]]) for t in range(len(js))]

    # --- one-marker swaps of a current placement (HC, SA) ---------------------------------
    def swap_begin(self, indices: Sequence[int]) -> float:
        """Make ``indices`` the current placement; returns its score (dm²)."""
        p = self.p
        self._cur = [int(i) for i in indices]
        words = max(1, -(-len(self._cur) // 64))
        self._sig = build_signatures(
            p.vis_indptr, p.vis_cells, np.asarray(self._cur, np.int64), p.n_cells, words
        )
        self._cur_base = self._base_from_sig()
        self._pending: tuple[int, int, int] | None = None
        return self._cur_base.score_cells() * p.cell_area_dm2

    def _base_from_sig(self) -> Base:
        p = self.p
        areas, wp_patch, n = flood_waypoints(
            self._sig,
            full_mask(self._sig.shape[1]),
            p.nbr,
            p.wp_cells,
            self._cell_patch,
            self._stack,
        )
        cell_patch = self._cell_patch.copy()
        self._cell_patch[self._stack[:n]] = -1
        return Base(tuple(self._cur), cell_patch, areas, wp_patch)

    def swap_try(self, slot: int, j: int) -> float:
        """Score (dm²) with the marker in ``slot`` moved to candidate ``j``; then call
        :meth:`swap_commit`."""
        p = self.p
        old = self._cur[slot]
        b = self._cur_base
        wp_area = b.patch_area[b.wp_patch]
        total = swap_eval(
            self._sig,
            p.nbr,
            p.wp_cells,
            b.cell_patch,
            wp_area,
            b.wp_patch,
            p.visible_cells(old),
            p.visible_cells(j),
            slot,
            self._work,
            self._stamp,
            self._out,
        )
        self._pending = (slot, old, int(j))
        return float(total) * p.cell_area_dm2

    def swap_commit(self, accept: bool) -> None:
        assert self._pending is not None, "swap_commit without swap_try"
        slot, old, new = self._pending
        self._pending = None
        if accept:
            self._cur[slot] = new
            b = self._cur_base
            if len(b.patch_area) > 4 * self.p.n_waypoints + 64:
                self._cur_base = self._base_from_sig()  # compact the patch ids now and then
            else:
                b.patch_area = swap_accept(
                    b.cell_patch,
                    b.patch_area,
                    b.wp_patch,
                    self.p.wp_cells,
                    self.p.nbr,
                    self._work,
                    self._stamp,
                )
                b.indices = tuple(self._cur)
        else:
            p = self.p
            set_slot(self._sig, p.vis_indptr, p.vis_cells, new, slot, False)
            set_slot(self._sig, p.vis_indptr, p.vis_cells, old, slot, True)

    @property
    def last_areas(self) -> np.ndarray:
        return self._out.copy()

    def add_to(self, base: Base, j: int) -> float:
        return self.add_cells(base, j) * self.p.cell_area_dm2


class SetScorer:
    """g' with set-labelled patches (dm²); the default scorer."""

    name = "set"

    def __init__(self) -> None:
        self._cache: dict[int, SetEvaluator] = {}

    def evaluator(self, problem: PlacementProblem) -> SetEvaluator:
        ev = self._cache.get(id(problem))
        if ev is None or ev.p is not problem:
            ev = SetEvaluator(problem)
            self._cache = {id(problem): ev}
        return ev

    def score(self, problem: PlacementProblem, indices: Sequence[int]) -> float:
        problem.check_selection(indices)
        return self.evaluator(problem).full(indices)


def waypoint_areas(problem: PlacementProblem, indices: Sequence[int]) -> np.ndarray:
    """f'(w) for every waypoint, in dm² (set-labelled patches)."""
    problem.check_selection(indices)
    cells = SetEvaluator(problem).waypoint_cells(indices)
    return cells.astype(np.float64) * problem.cell_area_dm2
