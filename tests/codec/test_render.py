import numpy as np
import pytest

import codec
from codec.encoding import full_grid


def test_render_size_covers_black_square_and_quiet_zone_is_outside():
    img = codec.render(42, 100, quiet_zone=2)
    assert img.shape == (140, 140) and img.dtype == np.uint8
    assert np.all(img[:20] == 255) and np.all(img[:, :20] == 255)
    core = img[20:120, 20:120]
    cells = core.reshape(10, 10, 10, 10).mean(axis=(1, 3))
    assert np.array_equal((cells > 127).astype(np.uint8), full_grid(42))


def test_render_without_quiet_zone():
    img = codec.render(42, 60, quiet_zone=0)
    assert img.shape == (60, 60)
    assert np.all(img[:12] == 0)  # 2-cell black border


def test_render_apriltag():
    img = codec.render_apriltag(3, 80, quiet_zone=2)
    assert img.shape == (112, 112)
    with pytest.raises(codec.InputError):
        codec.render_apriltag(587)


@pytest.mark.parametrize("size", [5, 0, 25000, 10.5])
def test_render_bad_size(size):
    with pytest.raises(codec.InputError):
        codec.render(42, size)
