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

import numpy as np

from plumbing.kernel_cache import njit

NB_INT = np.int32


@njit(cache=True)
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


@njit(cache=True)
def set_slot(sig, indptr, cells, j, slot, on):
    """Set (``on``) or clear the bit of ``slot`` on the cells candidate ``j`` sees."""
    w = slot // 64
    bit = np.uint64(1) << np.uint64(slot % 64)
    for t in range(indptr[j], indptr[j + 1]):
        if on:
            sig[cells[t], w] |= bit
        else:
            sig[cells[t], w] &= ~bit


@njit(cache=True, inline="always")
def _same(sig, a, b, mask):
    for w in range(sig.shape[1]):  # noqa: SIM110  (numba wants a plain loop)
        if (sig[a, w] & mask[w]) != (sig[b, w] & mask[w]):
            return False
    return True


@njit(cache=True, inline="always")
def _flood(sig, mask, nbr, labels, queue, seed, start, pid):
    """Label the patch of cell ``seed`` (cells with the same signature, 4-connected) ``pid``,
    breadth-first through ``queue[start:]``; returns the end of the queued cells (so the patch
    is ``queue[start:end]``).  ``labels`` is -1 where no patch was labelled yet."""
    labels[seed] = pid
    queue[start] = seed
    head, top = start, start + 1
    while head < top:
        c = queue[head]
        head += 1
        for d in range(4):
            n = nbr[c, d]
            if n >= 0 and labels[n] < 0 and _same(sig, c, n, mask):
                labels[n] = pid
                queue[top] = n
                top += 1
    return top


@njit(cache=True)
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
        end = _flood(sig, mask, nbr, cell_patch, stack, s, top_all, pid)
        areas[pid] = end - top_all
        top_all = end
        wp_patch[i] = pid
    return areas[:n_p].copy(), wp_patch, top_all


@njit(cache=True)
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
        areas[pid] = _flood(sig, mask, nbr, labels, stack, s, 0, pid)
    return labels, areas[:n_p].copy()


@njit(cache=True)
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
    becomes the pieces of ``P ∩ V`` and of ``P \\ V``.

    1. Pieces of ``P ∩ V`` and the pieces of ``P \\ V`` that touch V ("rim" pieces) are
       flooded inside the marker's bounding box ``bbox = (r0, r1, c0, c1)`` (V and the marker
       cell plus a margin).  A piece that never steps out of the box is a whole component.
    2. If a patch has at most one *open* rim piece, that piece's component is all the rest of
       P (every component of ``P \\ V`` touches V, so it has a rim piece).
    3. Otherwise the open pieces grow outward together, breadth-first from their exits, merging
       when they meet (union-find), until at most one group is still growing: finished groups
       have exact sizes and the last one is the rest.  The work is about the size of the
       smaller sides, not of P.

    Exact in every case.  ``work`` is an ``(F, 4)`` int32 scratch array, ``stamp_state`` a
    1-element int64 epoch counter.  Returns the summed area (cells); ``out_area`` gets the
    per-waypoint areas.
    """
    epoch = np.int32(stamp_state[0] + 1)
    stamp_state[0] = epoch
    in_v = work[:, 0]
    visit = work[:, 1]
    piece_of = work[:, 2]
    queue = work[:, 3]
    n_patches = patch_area.shape[0]
    touched = np.zeros(n_patches, np.int64)  # |P ∩ V|
    n_touched = 0
    for t in range(vcells.shape[0]):
        c = vcells[t]
        in_v[c] = epoch
        p = cell_patch[c]
        if p >= 0:
            if touched[p] == 0:
                n_touched += 1
            touched[p] += 1
    total = 0
    if n_touched == 0:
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
    piece_patch = np.zeros(cap, np.int32)
    ecap = 4 * ((r1 - r0 + 1) + (c1 - c0 + 1)) + 16
    exit_cell = np.empty(ecap, np.int32)
    exit_piece = np.empty(ecap, np.int32)
    n_exit = 0
    n_pieces = 0
    n_open_out = np.zeros(n_patches, np.int64)
    closed_out = np.zeros(n_patches, np.int64)
    # 1. pieces inside the box, seeded from V ∩ P and its rim in P \ V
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
            queue[top] = s
            top += 1
            size = 0
            is_open = False
            while top > 0:
                top -= 1
                c = queue[top]
                size += 1
                for d in range(4):
                    n = nbr[c, d]
                    if n < 0 or visit[n] == epoch or cell_patch[n] != p:
                        continue
                    if (in_v[n] == epoch) != s_in:
                        continue
                    if frow[n] < r0 or frow[n] > r1 or fcol[n] < c0 or fcol[n] > c1:
                        is_open = True
                        if n_exit < ecap:
                            exit_cell[n_exit] = n
                            exit_piece[n_exit] = pid
                            n_exit += 1
                        continue
                    visit[n] = epoch
                    piece_of[n] = pid
                    queue[top] = n
                    top += 1
            piece_size[pid] = size
            piece_open[pid] = is_open
            piece_in[pid] = s_in
            piece_patch[pid] = p
            if not s_in:
                if is_open:
                    n_open_out[p] += 1
                else:
                    closed_out[p] += size
    # 3. patches with several open pieces: grow them together (union-find over piece ids)
    parent = np.arange(cap).astype(np.int32)
    pending = np.zeros(cap, np.int64)
    finished = np.zeros(cap, np.bool_)
    rest = np.zeros(n_patches, np.int64)  # area of the single still-growing group
    for p in range(n_patches):
        if touched[p] == 0 or n_open_out[p] <= 1:
            rest[p] = patch_area[p] - touched[p] - closed_out[p]
            continue
        head = 0
        tail = 0
        for e in range(n_exit):
            pid = exit_piece[e]
            if piece_patch[pid] != p:
                continue
            n = exit_cell[e]
            g = _find(parent, pid)
            if visit[n] == epoch:
                h = _find(parent, piece_of[n])
                if h != g:
                    _union(parent, piece_size, pending, g, h)
                continue
            visit[n] = epoch
            piece_of[n] = g
            piece_size[g] += 1
            pending[g] += 1
            queue[tail] = n
            tail += 1
        active = 0
        for pid in range(n_pieces):
            ok = piece_patch[pid] == p and piece_open[pid] and not piece_in[pid]
            if ok and parent[pid] == pid and pending[pid] > 0:
                active += 1
        while head < tail and active > 1:
            c = queue[head]
            head += 1
            g = _find(parent, piece_of[c])
            pending[g] -= 1
            for d in range(4):
                n = nbr[c, d]
                if n < 0 or cell_patch[n] != p or in_v[n] == epoch:
                    continue
                if visit[n] == epoch:
                    h = _find(parent, piece_of[n])
                    if h != g:
                        g = _union(parent, piece_size, pending, g, h)
                        active -= 1
                    continue
                visit[n] = epoch
                piece_of[n] = g
                piece_size[g] += 1
                pending[g] += 1
                queue[tail] = n
                tail += 1
            if pending[g] == 0:
                finished[g] = True
                active -= 1
        done_sum = 0
        for pid in range(n_pieces):
            ok = piece_patch[pid] == p and not piece_in[pid] and piece_open[pid]
            if ok and parent[pid] == pid and finished[pid]:
                done_sum += piece_size[pid]
        rest[p] = patch_area[p] - touched[p] - closed_out[p] - done_sum
    # per waypoint
    for i in range(wp.shape[0]):
        p = wp_patch[i]
        w = wp[i]
        if touched[p] == 0:
            a = patch_area[p]
        elif visit[w] == epoch:
            g = piece_of[w]
            if piece_in[g] or not piece_open[g]:
                a = piece_size[g]
            else:
                g = _find(parent, g)
                a = piece_size[g] if finished[g] else rest[p]
        else:
            a = rest[p]
        out_area[i] = a
        total += a
    return total


@njit(cache=True, inline="always")
def _find(parent, a):
    while parent[a] != a:
        parent[a] = parent[parent[a]]
        a = parent[a]
    return a


@njit(cache=True, inline="always")
def _union(parent, size, pending, a, b):
    """Merge roots a and b; returns the new root (sizes and pending counts add up)."""
    if size[a] < size[b]:
        a, b = b, a
    parent[b] = a
    size[a] += size[b]
    pending[a] += pending[b]
    return a


def full_mask(words: int) -> np.ndarray:
    return np.full(words, np.uint64(0xFFFFFFFFFFFFFFFF), dtype=np.uint64)


def slot_mask(words: int, slot: int) -> np.ndarray:
    """A word mask with every bit set except ``slot`` (to ignore one marker)."""
    m = full_mask(words)
    m[slot // 64] &= ~np.uint64(1 << (slot % 64))
    return m


@njit(cache=True)
def add_eval_many(
    cell_patch,
    patch_area,
    wp_patch,
    wp,
    nbr,
    frow,
    fcol,
    vis_indptr,
    vis_cells,
    bboxes,
    cands,
    work,
    stamp_state,
    out_area,
):
    """:func:`add_eval` for every candidate in ``cands`` (one call, no Python per candidate).

    Returns the summed areas (cells) per candidate."""
    res = np.empty(cands.shape[0], np.int64)
    for t in range(cands.shape[0]):
        j = cands[t]
        res[t] = add_eval(
            cell_patch,
            patch_area,
            wp_patch,
            wp,
            nbr,
            frow,
            fcol,
            vis_cells[vis_indptr[j] : vis_indptr[j + 1]],
            bboxes[j],
            work,
            stamp_state,
            out_area,
        )
    return res


@njit(cache=True)
def swap_eval(
    sig, nbr, wp, cell_patch, wp_area, wp_patch, vis_old, vis_new, slot, work, stamp_state, out_area
):
    """Per-waypoint patch areas after moving the marker of ``slot`` (cells ``vis_old`` ->
    ``vis_new``), given the current placement's waypoint patches.

    ``sig`` is updated in place (the caller undoes it with the reverse swap on rejection).
    Only cells in ``vis_old ∪ vis_new`` change signature, so a current waypoint patch that
    neither contains nor touches such a cell keeps its area (it can neither split nor merge);
    the waypoints of the other patches are flooded afresh.  Returns the summed area (cells).
    """
    epoch = np.int32(stamp_state[0] + 1)
    stamp_state[0] = epoch
    visit = work[:, 1]
    comp = work[:, 2]
    queue = work[:, 3]
    w = slot // 64
    bit = np.uint64(1) << np.uint64(slot % 64)
    for t in range(vis_old.shape[0]):
        sig[vis_old[t], w] &= ~bit
    for t in range(vis_new.shape[0]):
        sig[vis_new[t], w] |= bit
    n_patches = 0
    for i in range(wp_patch.shape[0]):
        if wp_patch[i] + 1 > n_patches:
            n_patches = wp_patch[i] + 1
    affected = np.zeros(n_patches, np.bool_)
    for which in range(2):
        vv = vis_old if which == 0 else vis_new
        for t in range(vv.shape[0]):
            c = vv[t]
            if cell_patch[c] >= 0:
                affected[cell_patch[c]] = True
            for d in range(4):
                n = nbr[c, d]
                if n >= 0 and cell_patch[n] >= 0:
                    affected[cell_patch[n]] = True
    mask = np.full(sig.shape[1], np.uint64(0xFFFFFFFFFFFFFFFF), np.uint64)
    sizes = np.zeros(wp.shape[0], np.int64)
    n_comp = 0
    total = 0
    tail = 0  # the new patches lie one after the other in queue[:tail] (for swap_accept)
    for i in range(wp.shape[0]):
        if not affected[wp_patch[i]]:
            a = wp_area[i]
        else:
            s = wp[i]
            if visit[s] == epoch:
                a = sizes[comp[s]]
            else:
                cid = n_comp
                n_comp += 1
                visit[s] = epoch
                comp[s] = cid
                head = tail
                start = tail
                queue[tail] = s
                tail += 1
                while head < tail:
                    c = queue[head]
                    head += 1
                    for d in range(4):
                        n = nbr[c, d]
                        if n >= 0 and visit[n] != epoch and _same(sig, c, n, mask):
                            visit[n] = epoch
                            comp[n] = cid
                            queue[tail] = n
                            tail += 1
                sizes[cid] = tail - start
                a = tail - start
        out_area[i] = a
        total += a
    stamp_state[1] = tail
    return total


@njit(cache=True)
def swap_accept(cell_patch, patch_area, wp_patch, wp, nbr, work, stamp_state):
    """Commit the swap last evaluated by :func:`swap_eval` to the waypoint patches.

    The affected waypoints are those :func:`swap_eval` flooded (stamped this epoch): their old
    patches are cleared and the new ones (laid out in the queue) written with fresh ids, so
    the cost is about the size of the changed patches.  ``wp_patch`` is updated in place;
    returns the new ``patch_area`` (old ids of cleared patches stay as unused entries).
    """
    epoch = np.int32(stamp_state[0])
    n_total = stamp_state[1]
    visit = work[:, 1]
    comp = work[:, 2]
    queue = work[:, 3]
    stack = np.empty(cell_patch.shape[0], np.int32)
    for i in range(wp.shape[0]):
        s = wp[i]
        if visit[s] != epoch:
            continue
        p = wp_patch[i]
        if cell_patch[s] != p:
            continue  # already cleared through another waypoint of the same patch
        cell_patch[s] = -1
        top = 0
        stack[top] = s
        top += 1
        while top > 0:
            top -= 1
            c = stack[top]
            for d in range(4):
                n = nbr[c, d]
                if n >= 0 and cell_patch[n] == p:
                    cell_patch[n] = -1
                    stack[top] = n
                    top += 1
    n_comp = 0
    for t in range(n_total):
        if comp[queue[t]] + 1 > n_comp:
            n_comp = comp[queue[t]] + 1
    base_id = patch_area.shape[0]
    new_area = np.zeros(base_id + n_comp, np.int64)
    new_area[:base_id] = patch_area
    for t in range(n_total):
        c = queue[t]
        cell_patch[c] = base_id + comp[c]
        new_area[base_id + comp[c]] += 1
    for i in range(wp.shape[0]):
        if visit[wp[i]] == epoch:
            wp_patch[i] = base_id + comp[wp[i]]
    return new_area


@njit(cache=True)
def patch_keys(cell_patch, n_patches):
    """A stable key per waypoint patch: its smallest compact cell index.

    A patch that survives from one greedy round to the next unchanged keeps its cells, so its
    key (with its area) identifies it across rounds."""
    keys = np.full(n_patches, np.int64(1) << 62, np.int64)
    for c in range(cell_patch.shape[0]):
        p = cell_patch[c]
        if p >= 0 and c < keys[p]:
            keys[p] = c
    return keys


@njit(cache=True)
def touched_keys(cell_patch, keys, areas, vis_indptr, vis_cells, cands, scratch, stamp_state):
    """For each candidate, the (key, area) pairs of the waypoint patches its grid touches.

    Returns CSR ``(indptr, key_area (nnz, 2))``; ``scratch`` is an (F,) int32 array, never
    shared with other kernels' stamps."""
    n = cands.shape[0]
    indptr = np.zeros(n + 1, np.int64)
    out = np.empty((0, 2), np.int64)
    buf = np.empty((max(1, areas.shape[0]), 2), np.int64)
    tmp = []
    for t in range(n):
        epoch = np.int32(stamp_state[0] + 1)
        stamp_state[0] = epoch
        j = cands[t]
        m = 0
        for q in range(vis_indptr[j], vis_indptr[j + 1]):
            p = cell_patch[vis_cells[q]]
            if p >= 0 and scratch[p] != epoch:
                scratch[p] = epoch
                buf[m, 0] = keys[p]
                buf[m, 1] = areas[p]
                m += 1
        tmp.append(buf[:m].copy())
        indptr[t + 1] = indptr[t] + m
    out = np.empty((indptr[n], 2), np.int64)
    for t in range(n):
        out[indptr[t] : indptr[t + 1]] = tmp[t]
    return indptr, out


__all__ = [
    "add_eval",
    "add_eval_many",
    "build_signatures",
    "flood_waypoints",
    "full_mask",
    "label_all",
    "patch_keys",
    "set_slot",
    "slot_mask",
    "swap_accept",
    "swap_eval",
    "touched_keys",
]
