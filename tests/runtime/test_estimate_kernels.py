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


def _python_stats(p, w):
    """The weighted statistics as written before the wrap's fast path: particle order,
    ``(a + π) % 2π - π`` for every particle."""
    mx = my = s = c = 0.0
    for (x, y, th), wi in zip(p.tolist(), w.tolist()):
        if wi == 0.0:
            continue
        mx += wi * x
        my += wi * y
        s += wi * math.sin(th)
        c += wi * math.cos(th)
    mth = math.atan2(s, c) if (s * s + c * c) > 1e-24 else 0.0
    acc = [0.0] * 6
    for (x, y, th), wi in zip(p.tolist(), w.tolist()):
        if wi == 0.0:
            continue
        dx, dy = x - mx, y - my
        dt = (th - mth + math.pi) % (2.0 * math.pi) - math.pi
        terms = (wi * dx * dx, wi * dx * dy, wi * dx * dt, wi * dy * dy, wi * dy * dt, wi * dt * dt)
        for k, v in enumerate(terms):
            acc[k] += v
    return [mx, my, mth], acc


def test_weighted_stats_wrap_every_heading_as_before():
    rng = np.random.default_rng(8)
    p = rng.normal([1.0, 2.0, 3.0], [0.3, 0.3, 2.5], size=(3000, 3))  # headings far past ±π
    p[::7, 2] += 40.0  # and some many turns away
    w = rng.random(3000)
    w[::5] = 0.0
    w /= w.sum()
    from runtime.localization.estimate import weighted_stats

    mean, cov = weighted_stats(p, w)
    want_mean, acc = _python_stats(p, w)
    assert mean.tolist() == want_mean
    got = [cov[0, 0], cov[0, 1], cov[0, 2], cov[1, 1], cov[1, 2], cov[2, 2]]
    assert got == acc
