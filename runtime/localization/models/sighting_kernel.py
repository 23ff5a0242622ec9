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
    """
    n = parts.shape[0]
    k_n = meas.shape[0]
    for i in range(n):
        x = parts[i, 0]
        y = parts[i, 1]
        c = cs[i, 0]
        s = cs[i, 1]
        acc = 0.0
        for k in range(k_n):
            mx = meas[k, 0]
            my = meas[k, 1]
            cpsi = math.cos(meas[k, 2])
            spsi = math.sin(meas[k, 2])
            cc = c * cpsi - s * spsi  # camera heading
            sc = s * cpsi + c * spsi
            dx = mx - (x + meas[k, 3] * cc)
            dy = my - (y + meas[k, 3] * sc)
            d = math.sqrt(dx * dx + dy * dy)
            if d < 1e-6:
                d = 1e-6
            ux = cc * meas[k, 4] - sc * meas[k, 5]  # measured direction, world frame
            uy = sc * meas[k, 4] + cc * meas[k, 5]
            cos_r = (ux * dx + uy * dy) / d
            chord2 = 2.0 * (1.0 - cos_r)  # = r² + O(r⁴) for a bearing residual r
            sb = meas[k, 7]
            lg = -0.5 * chord2 / (sb * sb) - math.log(sb) - LOG_2PI_HALF
            if use_range:
                sr = meas[k, 8]
                er = meas[k, 6] - d
                lg += -0.5 * er * er / (sr * sr) - math.log(sr) - LOG_2PI_HALF
            eps = meas[k, 9]
            lu = meas[k, 10]
            # log((1-eps) e^lg + eps e^lu), computed stably
            a = math.log(1.0 - eps) + lg
            b = math.log(eps) + lu
            if a > b:
                acc += a + math.log1p(math.exp(b - a))
            else:
                acc += b + math.log1p(math.exp(a - b))
        out[i] = acc
    return out


def weights_from_loglik(ll: np.ndarray) -> np.ndarray:
    """exp(ll − max ll): weights whose ratios are the likelihood ratios, the largest 1."""
    return np.exp(ll - ll.max())
