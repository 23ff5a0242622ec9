import numpy as np
import pytest
import reedsolo

import codec
from codec.encoding import all_rotated_words, codeword_bytes, grid_to_word, rotate_cw, word_to_grid


def test_encode_layout_is_12_data_bits_then_24_parity_bits_row_major():
    tag_id = 0xABC
    g = codec.encode(tag_id)
    assert g.shape == (6, 6) and g.dtype == np.uint8
    bits = g.reshape(-1)
    assert int("".join(map(str, bits[:12])), 2) == tag_id
    parity = bytes(reedsolo.RSCodec(3).encode(bytes([0x0A, 0xBC])))[2:]
    assert int("".join(map(str, bits[12:])), 2) == int.from_bytes(parity, "big")


def test_codeword_top_four_bits_are_zero_and_implicit():
    for tag_id in (0, 1, 4095, 1234):
        cw = codeword_bytes(tag_id)
        assert len(cw) == 5 and cw[0] >> 4 == 0


def test_thesis_rotation_matrix_is_a_clockwise_quarter_turn():
    a = np.arange(36).reshape(6, 6)
    b = np.fliplr(np.eye(6, dtype=int))
    c = (b @ a).T  # the thesis's (B A)^T
    assert np.array_equal(c, rotate_cw(a))
    assert a[0, 0] == c[0, 5]  # top-left went to top-right: clockwise


def test_rotated_word_table_matches_grid_rotation():
    rot = all_rotated_words()
    for tag_id in (3, 777, 4000):
        g = codec.encode(tag_id)
        for k in range(4):
            assert grid_to_word(rotate_cw(g, k)) == int(rot[tag_id, k])
        assert np.array_equal(word_to_grid(int(rot[tag_id, 0])), g)


@pytest.mark.parametrize("bad", [-1, 4096, 1.5, "7", True])
def test_encode_rejects_out_of_range(bad):
    with pytest.raises(codec.InputError):
        codec.encode(bad)
