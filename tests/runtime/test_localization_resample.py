"""Resamplers: unbiased (expected copies of particle i = N·w_i), KLD bound, ESS."""

import math

import numpy as np
import pytest

from runtime.localization.kld import kld_bound
from runtime.localization.resample import RESAMPLERS, _low_variance, ess, resample

N = 30
K = 20_000


def weights():
    rng = np.random.default_rng(42)
    w = rng.gamma(0.5, size=N)
    w[3] = 1e-6  # a nearly impossible particle
    w[7] = 8.0  # a dominant one
    return w / w.sum()


def mean_copies(draw, w, k=K):
    counts = np.zeros(len(w))
    for _ in range(k):
        counts += np.bincount(draw(), minlength=len(w))
    return counts / k


def z_scores(mean, w, k=K):
    # the per-draw variance of the copies is at most max(N w (1 - w), 1/4) for all four
    # schemes (multinomial: N w (1 - w); the others less, systematic at most frac·(1 - frac))
    var = np.maximum(N * w * (1 - w), 0.25)
    return (mean - N * w) / np.sqrt(var / k)


@pytest.mark.parametrize("name", RESAMPLERS)
def test_resampler_is_unbiased(name):
    w = weights()
    rng = np.random.default_rng(7)
    draw = lambda: resample(name, w, rng)  # noqa: E731
    out = draw()
    assert out.shape == (N,) and out.min() >= 0 and out.max() < N
    z = z_scores(mean_copies(draw, w), w)
    assert np.max(np.abs(z)) < 4.5, (name, np.round(z, 2))


def test_the_unbiasedness_check_catches_a_biased_resampler():
    w = weights()
    # low-variance with r fixed at 0 instead of uniform in [0, 1/N): systematically biased
    z = z_scores(mean_copies(lambda: _low_variance(w, 0.0, N), w), w)
    assert np.max(np.abs(z)) > 10


def test_low_variance_keeps_copies_within_one_of_n_w():
    w = weights()
    rng = np.random.default_rng(1)
    for _ in range(200):
        c = np.bincount(resample("low-variance", w, rng), minlength=N)
        assert np.all(np.abs(c - N * w) < 1.0 + 1e-9)


def test_resampling_to_a_different_count():
    w = weights()
    out = resample("stratified", w, np.random.default_rng(0), n_out=1000)
    assert out.shape == (1000,)
    assert np.bincount(out, minlength=N)[7] == pytest.approx(1000 * w[7], abs=3)


def test_kld_bound_values():
    # Fox 2003: ε = 0.05, δ = 0.01 needs about 1000 samples for ~10 bins... grows ~linearly in k
    assert kld_bound(1, 0.05, 0.01) == 1.0
    n10, n100 = kld_bound(10, 0.05, 0.01), kld_bound(100, 0.05, 0.01)
    assert 150 < n10 < 250
    assert 1200 < n100 < 1500
    # χ² quantile check against scipy: n = χ²_{k-1, 1-δ} / (2ε)
    from scipy.stats import chi2

    assert n100 == pytest.approx(chi2.ppf(0.99, 99) / 0.1, rel=0.01)


def test_ess():
    assert ess(np.full(10, 0.1)) == pytest.approx(10)
    assert ess(np.array([1.0, 0.0, 0.0])) == pytest.approx(1)
    assert math.isclose(ess(np.array([0.5, 0.5])), 2)
