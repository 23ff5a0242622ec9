"""The dominant mode's search (estimate.py): the capped mean shift and the converged one."""

import numpy as np
import pytest

from plumbing.errors import InputError
from runtime.localization import load_filter_config
from runtime.localization.estimate import (
    MODE_STEPS_CONVERGED,
    _mean_shift,
    _mean_shift_converged,
    dominant_mode,
    make_estimate,
)


def flat_cloud(n: int = 5000, seed: int = 3):
    """A wide cloud of nearly even density (4 m x 2 m, weight rising 5 % a metre in x): the
    kind of cloud on which a plain mean shift crawls."""
    rng = np.random.default_rng(seed)
    x = rng.uniform(0.0, 4.0, n)
    y = rng.uniform(0.0, 2.0, n)
    w = 1.0 + 0.05 * x
    return x, y, w / w.sum()


def test_the_capped_search_stops_short_of_the_mode_on_a_flat_cloud_and_the_converged_reaches_it():
    x, y, w = flat_cloud()
    fixed = _mean_shift(x, y, w, 2.0, 1.0, 0.5, 100_000)  # plain steps until one is < 1e-12 m
    capped = _mean_shift(x, y, w, 2.0, 1.0, 0.5)
    cx, cy, steps, converged = _mean_shift_converged(x, y, w, 2.0, 1.0, 0.5)
    assert np.hypot(capped[0] - fixed[0], capped[1] - fixed[1]) > 0.3  # the slip: 50 steps
    assert converged and steps < MODE_STEPS_CONVERGED
    assert np.hypot(cx - fixed[0], cy - fixed[1]) < 1e-9


def test_the_converged_search_needs_far_fewer_steps_than_plain_mean_shift():
    x, y, w = flat_cloud()
    _cx, _cy, steps, converged = _mean_shift_converged(x, y, w, 1.0, 1.0, 0.5)
    plain = 0
    cx, cy = 1.0, 1.0
    while True:  # plain steps one at a time, counted
        nx, ny = _mean_shift(x, y, w, cx, cy, 0.5, 1)
        plain += 1
        if abs(nx - cx) + abs(ny - cy) < 1e-12:
            break
        cx, cy = nx, ny
    assert converged and plain > 100
    assert steps < plain / 3


def test_a_search_that_ends_within_the_plain_steps_is_the_capped_one_bit_for_bit():
    # a cloud with particles at the kernel's rim, started off its centre: 6 plain steps (the
    # default filter's searches take 1-5), so no extrapolation may happen before the end
    rng = np.random.default_rng(1)
    x = rng.normal(3.0, 0.15, 3000)
    y = rng.normal(-1.0, 0.105, 3000)
    w = rng.uniform(0.5, 1.5, 3000)
    w /= w.sum()
    capped = _mean_shift(x, y, w, 3.2, -0.9, 0.5)
    cx, cy, steps, converged = _mean_shift_converged(x, y, w, 3.2, -0.9, 0.5)
    assert converged and steps == 6
    assert (cx, cy) == capped
    # the estimate built on it, both ways
    poses = np.column_stack([x, y, rng.normal(0.3, 0.02, 3000)])
    a = dominant_mode(poses, w, search="capped")
    b = dominant_mode(poses, w, search="converged")
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1]) and a[2] == b[2]


def test_the_converged_search_ends_where_plain_steps_end_next_to_a_heavier_wide_cluster():
    # the start bin is the tight cluster's; a wider, heavier cluster 1.2 m away pulls at the
    # kernel's rim: the search must end at the tight one's mode, as plain steps do
    rng = np.random.default_rng(0)
    a = rng.normal([0.0, 0.0, 0.0], [0.1, 0.1, 0.05], (1500, 3))
    b = rng.normal([1.2, 0.0, 0.0], [0.6, 0.6, 0.05], (3500, 3))
    poses = np.vstack([a, b])
    w = np.full(5000, 1 / 5000)
    mean, _cov, _weight = dominant_mode(poses, w, search="converged")
    assert np.hypot(mean[0], mean[1]) < 0.2
    x, y = poses[:, 0].copy(), poses[:, 1].copy()
    start = dominant_mode(poses, w, search="capped")[0]
    fixed = _mean_shift(x, y, w, start[0], start[1], 0.5, 100_000)
    cx, cy, _steps, converged = _mean_shift_converged(x, y, w, start[0], start[1], 0.5)
    assert converged and np.hypot(cx - fixed[0], cy - fixed[1]) < 1e-9
    est = make_estimate(poses, w, 5000.0, {}, use_mode=True, mode_search="converged")
    assert np.array_equal(est.mean, mean)


def random_multimodal(seed: int):
    """2-4 clusters of random size, spread and weight, and a random start among them."""
    rng = np.random.default_rng(seed)
    xs, ys = [], []
    for _ in range(rng.integers(2, 5)):
        c = rng.uniform(-1.5, 1.5, 2)
        s = rng.uniform(0.05, 0.8)
        n = rng.integers(300, 2000)
        xs.append(rng.normal(c[0], s, n))
        ys.append(rng.normal(c[1], s * rng.uniform(0.3, 1), n))
    x, y = np.concatenate(xs), np.concatenate(ys)
    w = rng.uniform(0.2, 1, len(x))
    sx, sy = rng.uniform(-1, 1, 2)
    return x, y, w / w.sum(), sx, sy


@pytest.mark.parametrize("seed", [41, 122])  # the extrapolation overshoots without a guard:
def test_the_guards_keep_the_search_in_its_basin(seed):  # 41 the length's, 122 the direction's
    x, y, w, sx, sy = random_multimodal(seed)
    fixed = _mean_shift(x, y, w, sx, sy, 0.5, 20_000)
    cx, cy, _steps, converged = _mean_shift_converged(x, y, w, sx, sy, 0.5)
    assert converged and np.hypot(cx - fixed[0], cy - fixed[1]) < 1e-9


def test_an_unknown_search_is_refused():
    x, y, w = flat_cloud(200)
    with pytest.raises(ValueError, match="mode search"):
        dominant_mode(np.column_stack([x, y, np.zeros_like(x)]), w, search="newton")


def test_the_filter_config_takes_the_search_and_names_a_bad_one():
    assert load_filter_config("thesis").mode_search == "converged"
    cfg = load_filter_config({"base": "thesis", "mode_search": "capped"})
    assert cfg.mode_search == "capped"
    with pytest.raises(InputError) as err:
        load_filter_config({"base": "thesis", "mode_search": "fast"})
    assert err.value.field == "mode_search"
