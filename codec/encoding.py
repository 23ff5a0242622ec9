"""RCTag encoding (thesis §3.3.1, fig. 3.11).

A tag ID has 12 bits (0..4095).  It becomes a 2-byte message ``[id >> 8, id & 0xFF]`` (so the
top 4 bits are always 0) and ``reedsolo.RSCodec(3)`` appends 3 parity bytes (GF(2^8), the
package's default primitive polynomial 0x11d and generator).  That is 40 bits; the 4 leading
zero bits are implicit and never drawn, leaving 36 bits: 12 data bits then 24 parity bits.
They are laid out row-major (MSB first) in a 6x6 grid, black = 0, white = 1.

Rotation: the thesis rotates the grid clockwise by ``C = (B A)^T`` with ``B`` the anti-identity.
``B A`` reverses the row order and the transpose then turns it, which is ``np.rot90(A, -1)``.
(The thesis calls ``B`` a reflection "about the line y = x"; it is the reflection that reverses
the rows, i.e. about the horizontal mid-line.  The result, a clockwise turn, is the same.)

Reed-Solomon here is a shortened RS(5, 2) code over GF(2^8): 3 parity bytes correct one byte
error (as 2 would; the third adds detection, as the thesis notes) — "one byte" counting the
4 drawn bits of the first byte as a symbol too.  A correction that would set any of the 4
undrawn bits is rejected by the detector.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import reedsolo

from plumbing.errors import InputError

N_IDS = 4096
DATA_BITS = 12
N_BITS = 36
GRID = 6
BORDER = 2
CELLS = GRID + 2 * BORDER  # 10 cells across the black square

_RS = reedsolo.RSCodec(3)


def check_id_range(tag_id: object, source: str = "<arg>") -> int:
    """Return ``tag_id`` as int, or raise :class:`InputError` when it is not in 0..4095."""
    if isinstance(tag_id, bool) or not isinstance(tag_id, int | np.integer):
        raise InputError(source, f"tag ID must be an integer, got {tag_id!r}", "tag_id")
    if not 0 <= int(tag_id) < N_IDS:
        raise InputError(source, f"tag ID {tag_id} is outside 0..{N_IDS - 1}", "tag_id")
    return int(tag_id)


def codeword_bytes(tag_id: int) -> bytes:
    """The 5 Reed-Solomon bytes (2 message + 3 parity) of ``tag_id``."""
    tag_id = check_id_range(tag_id)
    return bytes(_RS.encode(bytes([tag_id >> 8, tag_id & 0xFF])))


def bytes_to_word(cw: bytes) -> int:
    """The 36 drawn bits of a 5-byte codeword as an int (bit 35 = grid cell (0, 0))."""
    return int.from_bytes(cw, "big") & ((1 << N_BITS) - 1)


def word_to_bytes(word: int) -> bytes:
    """The 5-byte codeword with the 4 implicit zero bits put back in front."""
    return int(word).to_bytes(5, "big")


def word_to_grid(word: int) -> np.ndarray:
    """36-bit int -> 6x6 uint8 bits, row-major, MSB first."""
    shifts = np.arange(N_BITS - 1, -1, -1, dtype=np.uint64)
    bits = (np.uint64(word) >> shifts) & np.uint64(1)
    return bits.astype(np.uint8).reshape(GRID, GRID)


def grid_to_word(grid: np.ndarray) -> int:
    """6x6 bits -> 36-bit int (inverse of :func:`word_to_grid`)."""
    flat = np.asarray(grid, dtype=np.uint64).reshape(-1)
    return int((flat << np.arange(N_BITS - 1, -1, -1, dtype=np.uint64)).sum())


def rotate_cw(grid: np.ndarray, k: int = 1) -> np.ndarray:
    """Rotate a square bit grid clockwise by ``k`` quarter turns (thesis's ``(B A)^T``)."""
    return np.rot90(grid, -k)


@lru_cache(maxsize=1)
def all_words() -> np.ndarray:
    """The 36-bit words of all 4096 IDs as uint64, index = ID."""
    return np.array([bytes_to_word(codeword_bytes(i)) for i in range(N_IDS)], dtype=np.uint64)


def _rotation_permutation() -> np.ndarray:
    """perm such that bits of rotate_cw(grid) (flattened) = grid.flat[perm]."""
    idx = np.arange(N_BITS).reshape(GRID, GRID)
    return rotate_cw(idx).reshape(-1)


@lru_cache(maxsize=1)
def all_rotated_words() -> np.ndarray:
    """(4096, 4) uint64: the word of every ID turned clockwise by 0, 1, 2 and 3 quarter turns."""
    words = all_words()
    shifts = np.arange(N_BITS - 1, -1, -1, dtype=np.uint64)
    bits = ((words[:, None] >> shifts[None, :]) & np.uint64(1)).astype(np.uint64)  # (N, 36)
    perm = _rotation_permutation()
    out = np.empty((N_IDS, 4), dtype=np.uint64)
    cur = bits
    for k in range(4):
        out[:, k] = (cur << shifts[None, :]).sum(axis=1)
        cur = cur[:, perm]
    return out


def encode(tag_id: int) -> np.ndarray:
    """The 6x6 uint8 bit grid of ``tag_id`` (black = 0, white = 1), bad codes included."""
    return word_to_grid(int(all_words()[check_id_range(tag_id)]))


def full_grid(tag_id: int) -> np.ndarray:
    """The 10x10 cell grid: the 6x6 bits inside a 2-cell black (0) border."""
    g = np.zeros((CELLS, CELLS), dtype=np.uint8)
    g[BORDER : BORDER + GRID, BORDER : BORDER + GRID] = encode(tag_id)
    return g
