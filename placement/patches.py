"""Patches of the overlay grid (thesis §3.2) and the numba kernels that find them.

A **patch** is a maximal 4-connected region of free (navigable) cells whose cells are seen by
the same *set* of selected markers.  Cells are kept in a compact index ``0..F-1`` over the free
cells (see :class:`placement.problem.PlacementProblem`), with a neighbour table ``nbr (F, 4)``
(``-1`` = no free neighbour).  A selection of ``k`` markers gives every cell a *signature*:
``sig (F, W)`` uint64 words, bit ``s`` set when the marker in slot ``s`` sees the cell.

Why 4-connectivity: two cells touching only at a corner share no edge the robot can cross
without entering a third cell, and it is what ``scipy.ndimage.label`` uses by default, so the
thesis-faithful baseline and ours agree.

All areas here are in **cells** of the problem grid; :mod:`placement.problem` converts to dm².
"""

from __future__ import annotations

import numba as nb
import numpy as np

NB_INT = np.int32


@nb.njit(cache=True)
def build_signatures(indptr, cells, sel, n_cells, words):
    """Signature words ``(F, words)``: bit ``s`` = candidate ``sel[s]`` sees the cell."""
    sig = np.zeros((n_cells, words), np.uint64)
    for s in range(sel.shape[0]):
        j = sel[s]
        w = s // 64
        bit = np.uint64(1) << np.uint64(s % 64)
        for t in range(indptr[j], indptr[j + 1]):
            sig[cells[t], w] |= bit
    return sig


@nb.njit(cache=True)
def set_slot(sig, indptr, cells, j, slot, on):
    """Set (``on``) or clear the bit of ``slot`` on the cells candidate ``j`` sees."""
    w = slot // 64
    bit = np.uint64(1) << np.uint64(slot % 64)
    for t in range(indptr[j], indptr[j + 1]):
        if on:
            sig[cells[t], w] |= bit
        else:
            sig[cells[t], w] &= ~bit


@nb.njit(cache=True, inline="always")
def _same(sig, a, b, mask):
    for w in range(sig.shape[1]):  # noqa: SIM110  (numba wants a plain loop)
        if (sig[a, w] & mask[w]) != (sig[b, w] & mask[w]):
            return False
    return True


@nb.njit(cache=True)
def flood_waypoints(sig, mask, nbr, wp, cell_patch, stack):
    """Patches holding the waypoints (flood fill from each, identical masked signature).

    ``cell_patch`` must be all -1 on entry; on exit cells of waypoint patches hold their patch
    id.  Returns ``(patch_area, wp_patch, n_visited)``; the visited cells are ``stack[:n]``
    (so a caller can reset ``cell_patch`` cheaply).
    """
    m = wp.shape[0]
    wp_patch = np.empty(m, np.int32)
    areas = np.zeros(m, np.int64)
    n_p = 0
    top_all = 0
    for i in range(m):
        s = wp[i]
        if cell_patch[s] >= 0:
            wp_patch[i] = cell_patch[s]
            continue
        pid = n_p
        n_p += 1
        cell_patch[s] = pid
        start = top_all
        stack[top_all] = s
        top_all += 1
        head = start
        while head < top_all:
            c = stack[head]
            head += 1
            for d in range(4):
                n = nbr[c, d]
                if n >= 0 and cell_patch[n] < 0 and _same(sig, c, n, mask):
                    cell_patch[n] = pid
                    stack[top_all] = n
                    top_all += 1
        areas[pid] = top_all - start
        wp_patch[i] = pid
    return areas[:n_p].copy(), wp_patch, top_all


@nb.njit(cache=True)
def label_all(sig, mask, nbr):
    """Label every free cell by patch. Returns ``(labels (F,), areas (P,))``."""
    f = sig.shape[0]
    labels = np.full(f, -1, np.int32)
    stack = np.empty(f, np.int32)
    areas = np.zeros(f, np.int64)
    n_p = 0
    for s in range(f):
        if labels[s] >= 0:
            continue
        pid = n_p
        n_p += 1
        labels[s] = pid
        top = 0
        stack[top] = s
        top += 1
        cnt = 0
        while top > 0:
            top -= 1
            c = stack[top]
            cnt += 1
            for d in range(4):
                n = nbr[c, d]
                if n >= 0 and labels[n] < 0 and _same(sig, c, n, mask):
                    labels[n] = pid
                    stack[top] = n
                    top += 1
        areas[pid] = cnt
    return labels, areas[:n_p].copy()


@nb.njit(cache=True)
def add_eval(
    cell_patch,
    patch_area,
    wp_patch,
    wp,
    nbr,
    frow,
    fcol,
    vcells,
    bbox,
    work,
    stamp_state,
    out_area,
):
    """Per-waypoint patch areas after ADDING one marker (visible cells ``vcells``) to a base.

    The base is given by ``cell_patch`` (patch id of every cell in a waypoint patch, else -1),
    ``patch_area`` and ``wp_patch``.  Adding a marker only splits patches: a waypoint patch P
    becomes the pieces of ``P ∩ V`` and ``P \\ V``.  Pieces of ``P ∩ V`` are found by a flood
    bounded by |V|.  For ``P \\ V`` the flood is confined to the marker's bounding box
    ``bbox = (r0, r1, c0, c1)`` (V and the marker cell plus a margin): pieces that never step
    out of the box are whole components; if at most one piece is open, its area is the rest of
    P.  Only when two or more open pieces remain (V may really cut P in two) do we flood the
    whole of ``P \\ V`` from the waypoint.  The result is exact in every case.

    ``work`` is an ``(F, 4)`` int32 scratch array (stamps, piece ids, stack, flood stamps) and
    ``stamp_state`` a 1-element int64 epoch counter.  Returns the summed area (cells).
    """
    epoch = np.int32(stamp_state[0] + 1)
    stamp_state[0] = epoch
    in_v = work[:, 0]
    visit = work[:, 1]
    piece_of = work[:, 2]
    stack = work[:, 3]
    n_patches = patch_area.shape[0]
    touched = np.zeros(n_patches, np.int64)  # |P ∩ V|
    # mark V
    for t in range(vcells.shape[0]):
        c = vcells[t]
        in_v[c] = epoch
        p = cell_patch[c]
        if p >= 0:
            touched[p] += 1
    any_touched = False
    for p in range(n_patches):
        if touched[p] > 0:
            any_touched = True
            break
    total = 0
    if not any_touched:
        for i in range(wp.shape[0]):
            a = patch_area[wp_patch[i]]
            out_area[i] = a
            total += a
        return total
    r0, r1, c0, c1 = bbox[0], bbox[1], bbox[2], bbox[3]
    cap = vcells.shape[0] * 5 + 4
    piece_size = np.zeros(cap, np.int64)
    piece_open = np.zeros(cap, np.bool_)
    piece_in = np.zeros(cap, np.bool_)
    n_pieces = 0
    n_open_out = np.zeros(n_patches, np.int64)
    closed_out = np.zeros(n_patches, np.int64)
    # seeds: V ∩ P cells and their rim neighbours in P \ V
    for t in range(vcells.shape[0]):
        v = vcells[t]
        p = cell_patch[v]
        if p < 0:
            continue
        for q in range(5):
            if q == 0:
                s = v
            else:
                s = nbr[v, q - 1]
                if s < 0 or cell_patch[s] != p or in_v[s] == epoch:
                    continue
            if visit[s] == epoch:
                continue
            s_in = in_v[s] == epoch
            pid = n_pieces
            n_pieces += 1
            visit[s] = epoch
            piece_of[s] = pid
            top = 0
            stack[top] = s
            top += 1
            size = 0
            is_open = False
            while top > 0:
                top -= 1
                c = stack[top]
                size += 1
                for d in range(4):
                    n = nbr[c, d]
                    if n < 0 or visit[n] == epoch or cell_patch[n] != p:
                        continue
                    if (in_v[n] == epoch) != s_in:
                        continue
                    if frow[n] < r0 or frow[n] > r1 or fcol[n] < c0 or fcol[n] > c1:
                        is_open = True
                        continue
                    visit[n] = epoch
                    piece_of[n] = pid
                    stack[top] = n
                    top += 1
            piece_size[pid] = size
            piece_open[pid] = is_open
            piece_in[pid] = s_in
            if not s_in:
                if is_open:
                    n_open_out[p] += 1
                else:
                    closed_out[p] += size
    # per waypoint
    for i in range(wp.shape[0]):
        p = wp_patch[i]
        w = wp[i]
        if touched[p] == 0:
            a = patch_area[p]
        elif visit[w] == epoch and (piece_in[piece_of[w]] or not piece_open[piece_of[w]]):
            a = piece_size[piece_of[w]]
        elif n_open_out[p] <= 1:
            a = patch_area[p] - touched[p] - closed_out[p]
        else:
            # exact fallback: flood P \ V from w (stamp with -epoch so it never collides)
            a = _fallback(w, p, cell_patch, in_v, epoch, nbr, work)
        out_area[i] = a
        total += a
    return total


@nb.njit(cache=True)
def _fallback(w, p, cell_patch, in_v, epoch, nbr, work):
    # column 1 (visit) holds +epoch for bbox pieces; we mark fallback floods with -epoch in
    # column 2 (piece ids are >= 0) and keep the area of the flood that reached w.
    fb = work[:, 2]
    stack = work[:, 3]
    visit = work[:, 1]
    # reuse: a previous fallback in this epoch already covered w
    if visit[w] == -epoch:
        return np.int64(fb[w])
    top = 0
    stack[top] = w
    top += 1
    visit[w] = -epoch
    head = 0
    while head < top:
        c = stack[head]
        head += 1
        for d in range(4):
            n = nbr[c, d]
            if n < 0 or visit[n] == -epoch or cell_patch[n] != p or in_v[n] == epoch:
                continue
            visit[n] = -epoch
            stack[top] = n
            top += 1
    for t in range(top):
        fb[stack[t]] = top
    return np.int64(top)


def full_mask(words: int) -> np.ndarray:
    return np.full(words, np.uint64(0xFFFFFFFFFFFFFFFF), dtype=np.uint64)


def slot_mask(words: int, slot: int) -> np.ndarray:
    """A word mask with every bit set except ``slot`` (to ignore one marker)."""
    m = full_mask(words)
    m[slot // 64] &= ~np.uint64(1 << (slot % 64))
    return m


__all__ = [
    "add_eval",
    "build_signatures",
    "flood_waypoints",
    "full_mask",
    "label_all",
    "set_slot",
    "slot_mask",
]
