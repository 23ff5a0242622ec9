"""The estimate's compiled helpers give numpy's numbers bit for bit (replay depends on it)."""

import math

import numpy as np

from runtime.localization.estimate import _bounds, _kernel_weights, _taper1


def _numpy_taper(d2: np.ndarray, r: float) -> np.ndarray:
    return np.array([_taper1(float(v), r) for v in d2])


def test_bounds_and_kernel_weights_are_numpys():
    rng = np.random.default_rng(4)
    p = rng.normal([3.0, -2.0, 0.0], [0.4, 0.7, 1.0], size=(5000, 3))
    w = rng.random(5000)
    w /= w.sum()
    x, y = p[:, 0], p[:, 1]  # strided views, as the filter's
    assert _bounds(x, y) == (x.min(), x.max(), y.min(), y.max())
    cx, cy, r = 3.1, -2.2, 0.5
    want = w * _numpy_taper(np.ascontiguousarray((x - cx) ** 2 + (y - cy) ** 2), r)
    got = _kernel_weights(x, y, w, cx, cy, r)
    assert np.array_equal(got, want)
    assert 0 < np.count_nonzero(got) < 5000  # the cut-off and the taper are both exercised


def test_a_nan_makes_its_axis_nan_as_in_numpy():
    x = np.array([1.0, math.nan, 3.0])
    y = np.array([2.0, 5.0, -1.0])
    x0, x1, y0, y1 = _bounds(x, y)
    assert math.isnan(x0) and math.isnan(x1)
    assert (y0, y1) == (-1.0, 5.0)
