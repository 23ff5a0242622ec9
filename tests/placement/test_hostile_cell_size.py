"""``--cell`` coarsening with absurd sizes: bounded memory, same result as the padded reference."""

from __future__ import annotations

import numpy as np
import pytest

from placement.occupancy import FREE, OCCUPIED, UNKNOWN, OccupancyMap
from placement.problem import resample_map


def _padded_reference(state: np.ndarray, factor: int) -> np.ndarray:
    """The earlier implementation: pad with UNKNOWN to whole blocks, then reduce each block."""
    rows, cols = state.shape
    r2, c2 = -(-rows // factor), -(-cols // factor)
    pad = np.full((r2 * factor, c2 * factor), UNKNOWN, np.uint8)
    pad[:rows, :cols] = state
    b = pad.reshape(r2, factor, c2, factor)
    out = np.full((r2, c2), UNKNOWN, np.uint8)
    out[(b == FREE).all(axis=(1, 3))] = FREE
    out[(b == OCCUPIED).any(axis=(1, 3))] = OCCUPIED
    return out


@pytest.mark.parametrize("factor", [2, 3, 5, 7, 40])
def test_block_reduction_equals_the_padded_reference(factor):
    rng = np.random.default_rng(factor)
    state = rng.choice([FREE, FREE, FREE, OCCUPIED, UNKNOWN], size=(23, 37)).astype(np.uint8)
    state[:8, :12] = FREE  # whole free blocks exist for the small factors
    occ = OccupancyMap(state, 0.05, (1.0, -2.0))
    got = resample_map(occ, 0.05 * factor)
    assert np.array_equal(got.state, _padded_reference(state, min(factor, 37)))
    assert got.origin == (1.0, -2.0)


def test_huge_cell_size_is_one_cell_not_terabytes():
    free = np.ones((30, 60), bool)
    occ = OccupancyMap.from_free_mask(free, 0.1)
    for size in (1e6, 1e300):
        got = resample_map(occ, size)  # was: MemoryError, 90 TiB for 1e6
        assert got.state.shape == (1, 1) and got.state[0, 0] == UNKNOWN
