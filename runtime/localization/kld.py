"""KLD-adaptive particle count (Fox 2003, "Adapting the sample size in particle filters
through KLD-sampling").

While resampling, particles are drawn one at a time and dropped into a histogram over
(x, y, θ); with k occupied bins, drawing stops once n ≥ n_χ(k), the number of samples that
bounds the KL divergence between the sample-based and the true posterior by ε with probability
1 − δ (Wilson–Hilferty approximation of the χ² quantile):

    n_χ(k) = (k − 1)/(2ε) · (1 − 2/(9(k − 1)) + sqrt(2/(9(k − 1))) · z_{1−δ})³

bounded by [n_min, n_max].
"""

from __future__ import annotations

import math

import numpy as np
from scipy.special import ndtri  # norm.ppf's own kernel; scipy.stats costs 1.1 s to import

from plumbing.kernel_cache import njit


def kld_bound(k: int, epsilon: float, delta: float) -> float:
    """n_χ(k) of Fox 2003, eq. 12 (k occupied bins)."""
    if k <= 1:
        return 1.0
    z = float(ndtri(1.0 - delta))
    a = 2.0 / (9.0 * (k - 1))
    return (k - 1) / (2.0 * epsilon) * (1.0 - a + math.sqrt(a) * z) ** 3


@njit(cache=True)
def _kld_draw(cum, parts, u, x0, y0, inv_bxy, inv_bth, nbx, nby, nbth, flags, c1, z, n_min):
    """Draw indices by inverse CDF on ``cum`` until the KLD bound holds; returns (idx, n)."""
    n_max = u.shape[0]
    n = cum.shape[0]
    out = np.empty(n_max, np.int64)
    touched = np.empty(n_max, np.int64)
    k = 0
    drawn = 0
    target = n_min
    for m in range(n_max):
        # binary search: first i with cum[i] >= u
        lo = 0
        hi = n - 1
        t = u[m] * cum[n - 1]
        while lo < hi:
            mid = (lo + hi) // 2
            if cum[mid] < t:
                lo = mid + 1
            else:
                hi = mid
        out[m] = lo
        drawn = m + 1
        bx = int(math.floor((parts[lo, 0] - x0) * inv_bxy))
        by = int(math.floor((parts[lo, 1] - y0) * inv_bxy))
        bt = int(math.floor((parts[lo, 2] + math.pi) * inv_bth))
        bx = min(max(bx, 0), nbx - 1)
        by = min(max(by, 0), nby - 1)
        bt = min(max(bt, 0), nbth - 1)
        key = (bx * nby + by) * nbth + bt
        if flags[key] == 0:
            flags[key] = 1
            touched[k] = key
            k += 1
            if k > 1:
                a = 2.0 / (9.0 * (k - 1))
                b = 1.0 - a + math.sqrt(a) * z
                target = max(n_min, int(math.ceil((k - 1) * c1 * b * b * b)))
        if drawn >= target:
            break
    for q in range(k):
        flags[touched[q]] = 0
    return out[:drawn], k


class KldSampler:
    """Holds the bin flags for one map so that each resampling allocates nothing large."""

    def __init__(self, bounds, bin_xy, bin_theta, epsilon, delta, n_min, n_max):
        (x0, y0, x1, y1) = bounds
        self.x0, self.y0 = x0 - bin_xy, y0 - bin_xy
        self.inv_bxy = 1.0 / bin_xy
        self.nbx = int(math.ceil((x1 - x0) / bin_xy)) + 3
        self.nby = int(math.ceil((y1 - y0) / bin_xy)) + 3
        self.nbth = max(1, int(math.ceil(2 * math.pi / bin_theta)))
        self.inv_bth = self.nbth / (2 * math.pi)
        size = self.nbx * self.nby * self.nbth
        if size > 200_000_000:
            raise ValueError("KLD histogram too large: raise kld_bin_xy")
        self.flags = np.zeros(size, np.uint8)
        self.c1 = 1.0 / (2.0 * epsilon)
        self.z = float(ndtri(1.0 - delta))
        self.n_min, self.n_max = int(n_min), int(n_max)
        self.last_bins = 0

    def draw(self, parts: np.ndarray, w: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        cum = np.cumsum(w)
        u = rng.random(self.n_max)
        idx, k = _kld_draw(
            cum,
            parts,
            u,
            self.x0,
            self.y0,
            self.inv_bxy,
            self.inv_bth,
            self.nbx,
            self.nby,
            self.nbth,
            self.flags,
            self.c1,
            self.z,
            self.n_min,
        )
        self.last_bins = int(k)
        return idx
