"""The geometric models' numba kernel against the plain-numpy formula of the benchmark."""

from __future__ import annotations

import math

import numpy as np
import pytest

from runtime.localization.bench import sighting_loglik_numpy
from runtime.localization.models.sighting_kernel import sighting_likelihood, sighting_loglik


def _case(rng, n, k):
    parts = np.column_stack(
        [rng.normal(0, 2, n), rng.normal(0, 2, n), rng.uniform(-math.pi, math.pi, n)]
    )
    beta = rng.uniform(-0.5, 0.5, k)
    meas = np.column_stack(
        [rng.normal(0, 4, k), rng.normal(0, 4, k), rng.uniform(-math.pi, math.pi, k),
         rng.uniform(0, 0.2, k), np.cos(beta), np.sin(beta), rng.uniform(0.3, 8, k),
         rng.uniform(0.005, 0.1, k), rng.uniform(0.01, 0.5, k), rng.uniform(0.01, 0.2, k),
         np.full(k, -math.log(2 * math.pi) - math.log(8.0))]
    )  # fmt: skip
    return parts, meas


# 256 sightings: the products leave [1e-150, 1e150] and are folded into logs on the way
@pytest.mark.parametrize("k", [1, 3, 11, 40, 256])
@pytest.mark.parametrize("use_range", [True, False])
def test_kernel_matches_numpy(k, use_range):
    rng = np.random.default_rng(k)
    n = 1000 + 77  # not a multiple of the kernel's block
    parts, meas = _case(rng, n, k)
    cs = np.column_stack([np.cos(parts[:, 2]), np.sin(parts[:, 2])])
    ref = sighting_loglik_numpy(parts, meas, use_range)
    ll = sighting_loglik(parts, cs, meas, use_range, np.empty(n))
    # the chord 2(1 − cos r) cancels: last-bit differences of cos and sin grow to ~1e-12
    assert np.abs(ll - ref).max() <= 1e-9 * max(1.0, np.abs(ref).max())
    w = np.empty(n)
    top = sighting_likelihood(parts, cs, meas, use_range, w)
    assert top == pytest.approx(ref.max(), rel=1e-12, abs=1e-9)
    assert w.max() == 1.0
    want = np.exp(ref - ref.max())
    assert np.allclose(w, want, rtol=1e-8, atol=1e-300)


def test_far_particles_get_the_outlier_floor():
    # a particle far from every sighting gets ε·u per sighting, not zero
    rng = np.random.default_rng(3)
    parts, meas = _case(rng, 4, 5)
    parts[:] = (500.0, 500.0, 0.0)
    cs = np.column_stack([np.cos(parts[:, 2]), np.sin(parts[:, 2])])
    ll = sighting_loglik(parts, cs, meas, True, np.empty(4))
    floor = np.sum(np.log(meas[:, 9]) + meas[:, 10])
    assert np.allclose(ll, floor, rtol=1e-9)
