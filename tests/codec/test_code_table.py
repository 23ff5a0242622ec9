import numpy as np
import pytest

import codec
from codec.code_table import min_distances, pairwise_histogram


def test_bad_code_count_matches_thesis():
    hist = codec.distance_histogram()
    # Thesis §3.3.1: 220 bad codes at distance 0 or 4, every other code at distance 6.
    assert hist == {0: 8, 4: 212, 6: 3876}
    assert len(codec.bad_ids()) == 220
    assert len(codec.valid_ids()) == 3876


def test_min_distance_is_brute_force_correct_for_samples():
    from codec.encoding import all_rotated_words

    rot = all_rotated_words()
    for tag_id in (0, 5, 42, 1000, 4095):
        d = [
            int(np.bitwise_count(rot[tag_id, 0] ^ rot[j, k]))
            for j in range(4096)
            for k in range(4)
            if not (j == tag_id and k == 0)
        ]
        assert min(d) == min_distances()[tag_id]



def test_the_bundled_table_is_the_computed_one():
    from codec import code_table

    assert np.array_equal(min_distances(), code_table.compute_min_distances())


def test_a_damaged_bundled_table_is_recomputed(tmp_path, monkeypatch):
    from codec import code_table

    bad = tmp_path / "code_table.npz"
    bad.write_bytes(b"not an npz")
    monkeypatch.setattr(code_table, "BUNDLED", bad)
    code_table.min_distances.cache_clear()
    try:
        assert np.array_equal(code_table.min_distances(), code_table.compute_min_distances())
        np.savez(bad, min_distances=np.full(4096, 99, np.int8))  # out of range: not a copy
        code_table.min_distances.cache_clear()
        assert code_table.min_distances().max() == 6
    finally:
        code_table.min_distances.cache_clear()

def test_id_zero_the_all_black_square_is_bad():
    assert not np.any(codec.encode(0))
    assert not codec.is_valid_id(0)


def test_is_valid_id_edges():
    v = codec.valid_ids()
    assert np.all(np.diff(v) > 0)
    assert codec.is_valid_id(int(v[0])) and codec.is_valid_id(np.int64(v[-1]))
    for bad in (-1, 4096, 10**9, 2.0, "5", None, True):
        assert not codec.is_valid_id(bad)
    for b in codec.bad_ids()[:10]:
        assert not codec.is_valid_id(int(b))


def test_pairwise_histogram_starts_at_six():
    h = pairwise_histogram()
    assert min(h) == 6
    n = len(codec.valid_ids())
    assert sum(h.values()) == n * (4 * n - 1)


def test_render_rejects_bad_codes_and_out_of_range():
    with pytest.raises(codec.InputError, match="bad code"):
        codec.render(0)
    with pytest.raises(codec.InputError, match="outside"):
        codec.render(4096)
