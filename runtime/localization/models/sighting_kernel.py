"""The numba kernel of the geometric models: log p(bearing, range | particle) per sighting.

One pass over the particles, an inner loop over the snapshot's measurements; no trigonometry
per particle (headings come as cos, sin; the bearing residual is measured by its chord, see
:mod:`.bearing`).  Not ``fastmath``: the replay contract wants the same sums on every CPU.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

LOG_2PI_HALF = 0.5 * math.log(2.0 * math.pi)


@njit(cache=True)
def sighting_loglik(parts, cs, meas, use_range, out):
    """Sum over measurements of log((1 − ε) N_b N_r + ε u) per particle, into ``out``.

    ``meas`` (K, 11): marker x, y, camera yaw, lens offset, cos β, sin β, ρ, σ_b, σ_r,
    ε, log u (the uniform outlier density).  ``use_range`` False drops the range factor.
    Everything that depends on the sighting only is computed once, before the particle loop;
    per particle and sighting there is one square root and at most one exponential, and the product
    of the mixtures is taken in linear space, renormalized before it could under- or overflow.
    """
    n = parts.shape[0]
    k_n = meas.shape[0]
    cpsi = np.empty(k_n)
    spsi = np.empty(k_n)
    ub = np.empty(k_n)  # measured direction in the camera-heading frame, rotated: (cos, sin)
    vb = np.empty(k_n)
    hb = np.empty(k_n)  # 1 / (2 σ_b²)
    hr = np.empty(k_n)  # 1 / (2 σ_r²)
    peak = np.empty(k_n)  # (1 − ε) / (2π σ_b σ_r) (or / sqrt(2π) σ_b)
    floor = np.empty(k_n)  # ε u
    for k in range(k_n):
        cpsi[k] = math.cos(meas[k, 2])
        spsi[k] = math.sin(meas[k, 2])
        ub[k] = meas[k, 4]
        vb[k] = meas[k, 5]
        sb = meas[k, 7]
        hb[k] = 0.5 / (sb * sb)
        lpk = math.log(1.0 - meas[k, 9]) - math.log(sb) - LOG_2PI_HALF
        if use_range:
            sr = meas[k, 8]
            hr[k] = 0.5 / (sr * sr)
            lpk += -math.log(sr) - LOG_2PI_HALF
        else:
            hr[k] = 0.0
        peak[k] = math.exp(lpk)
        floor[k] = math.exp(math.log(meas[k, 9]) + meas[k, 10])
    for i in range(n):
        x = parts[i, 0]
        y = parts[i, 1]
        c = cs[i, 0]
        s = cs[i, 1]
        acc = 0.0
        prod = 1.0
        for k in range(k_n):
            cc = c * cpsi[k] - s * spsi[k]  # camera heading
            sc = s * cpsi[k] + c * spsi[k]
            dx = meas[k, 0] - (x + meas[k, 3] * cc)
            dy = meas[k, 1] - (y + meas[k, 3] * sc)
            d = math.sqrt(dx * dx + dy * dy)
            if d < 1e-6:
                d = 1e-6
            ux = cc * ub[k] - sc * vb[k]  # measured direction, world frame
            uy = sc * ub[k] + cc * vb[k]
            chord2 = 2.0 - 2.0 * (ux * dx + uy * dy) / d  # = r² + O(r⁴), residual r
            q = chord2 * hb[k]
            if use_range:
                er = meas[k, 6] - d
                q += er * er * hr[k]
            # exp(-q) under 1e-22 is nothing next to the outlier floor (>= 1e-6 ε u): skip it
            if q < 50.0:
                prod *= peak[k] * math.exp(-q) + floor[k]
            else:
                prod *= floor[k]
            if prod < 1e-150 or prod > 1e150:
                acc += math.log(prod)
                prod = 1.0
        out[i] = acc + math.log(prod)
    return out


def weights_from_loglik(ll: np.ndarray) -> np.ndarray:
    """exp(ll − max ll): weights whose ratios are the likelihood ratios, the largest 1."""
    return np.exp(ll - ll.max())
