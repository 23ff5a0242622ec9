"""The RCTag code table (thesis §3.3.1, fig. 3.10): minimum Hamming distances and bad codes.

For each ID the minimum Hamming distance is taken over (a) every other ID in each of its 4
rotations and (b) the ID's own 3 non-trivial rotations (a code that looks like itself turned
cannot give an orientation).  Codes at distance <= :data:`BAD_DISTANCE` are *bad*: never
rendered, never accepted by the detector.

The computation is vectorised (uint64 XOR + ``np.bitwise_count`` over a 4096 x 16384 table,
in chunks) and takes 0.5–1 s, which every ``robot-run`` and ``rctag`` start paid (the placement
check and the detector ask for it first).  So its result ships beside this module
(``code_table.npz``, 4096 bytes), loaded in a millisecond; ``tests/codec/test_code_table.py``
recomputes it and checks the bundled copy, and a missing or damaged copy is recomputed.
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

import numpy as np

from codec.encoding import N_BITS, N_IDS, all_rotated_words

N_BITS_PLUS_ONE = N_BITS + 1

BAD_DISTANCE = 4


BUNDLED = Path(__file__).with_name("code_table.npz")


@lru_cache(maxsize=1)
def min_distances() -> np.ndarray:
    """(4096,) int: each ID's minimum Hamming distance to all other codes and rotations (the
    bundled table, or :func:`compute_min_distances` when it is missing or not a valid copy)."""
    try:
        with np.load(BUNDLED, allow_pickle=False) as z:
            d = np.asarray(z["min_distances"], dtype=np.int64)
        if d.shape == (N_IDS,) and d.min() >= 0 and d.max() <= N_BITS:
            return d
    except (OSError, KeyError, ValueError):
        pass
    return compute_min_distances()


def compute_min_distances() -> np.ndarray:
    """:func:`min_distances` computed from the code words."""
    rot = all_rotated_words()  # (N, 4)
    flat = rot.reshape(-1)  # index = id * 4 + k
    base = rot[:, 0]
    out = np.empty(N_IDS, dtype=np.int64)
    chunk = 256
    owner = np.repeat(np.arange(N_IDS), 4)
    kk = np.tile(np.arange(4), N_IDS)
    for s in range(0, N_IDS, chunk):
        ids = np.arange(s, min(s + chunk, N_IDS))
        d = np.bitwise_count(base[ids, None] ^ flat[None, :]).astype(np.int64)
        # The code against itself unturned is distance 0 by definition: leave it out.
        d[(owner[None, :] == ids[:, None]) & (kk[None, :] == 0)] = 99
        out[ids] = d.min(axis=1)
    return out


@lru_cache(maxsize=1)
def _valid_mask() -> np.ndarray:
    m = min_distances() > BAD_DISTANCE
    m.setflags(write=False)
    return m


def is_valid_id(tag_id: object) -> bool:
    """True when ``tag_id`` is an int in 0..4095 whose code is not bad."""
    if isinstance(tag_id, bool) or not isinstance(tag_id, int | np.integer):
        return False
    return 0 <= int(tag_id) < N_IDS and bool(_valid_mask()[int(tag_id)])


def valid_ids() -> np.ndarray:
    """Sorted int array of the IDs that may be issued."""
    return np.flatnonzero(_valid_mask()).astype(np.int64)


def bad_ids() -> np.ndarray:
    """Sorted int array of the bad IDs (minimum distance <= 4)."""
    return np.flatnonzero(~_valid_mask()).astype(np.int64)


def distance_histogram() -> dict[int, int]:
    """{minimum distance: number of IDs} over all 4096 IDs (fig. 3.10)."""
    vals, counts = np.unique(min_distances(), return_counts=True)
    return {int(v): int(c) for v, c in zip(vals, counts)}


@lru_cache(maxsize=1)
def pairwise_histogram() -> dict[int, int]:
    """{distance: count} over every ordered pair of distinct valid codes, each in its 4 rotations,
    plus every valid code against its own 3 rotations (our reading of fig. 3.10)."""
    rot = all_rotated_words()
    ids = valid_ids()
    base = rot[ids, 0]
    flat = rot[ids].reshape(-1)
    counts = np.zeros(N_BITS_PLUS_ONE, dtype=np.int64)
    for s in range(0, len(ids), 256):
        d = np.bitwise_count(base[s : s + 256, None] ^ flat[None, :])
        own = np.arange(s, min(s + 256, len(ids)))
        d[np.arange(len(own)), own * 4] = 255  # a code against itself unturned
        counts += np.bincount(d.reshape(-1), minlength=256)[:N_BITS_PLUS_ONE]
    return {int(k): int(v) for k, v in enumerate(counts) if v}
