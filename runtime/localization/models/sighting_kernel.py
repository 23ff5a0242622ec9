"""The numba kernel of the geometric models: p(bearing, range | particle) over a snapshot.

For each particle the product over the snapshot's measurements of the mixture
(1 − ε) N_b N_r + ε u (:mod:`.bearing`, :mod:`.range_bearing`).  No trigonometry per particle
(headings come as cos, sin; the bearing residual is measured by its chord, see :mod:`.bearing`).

Laid out for the vector units: the particles go in blocks of :data:`BLOCK`, copied into
contiguous columns; for each measurement one loop over the block computes the squared
residuals and a second one the mixture (with
:func:`runtime.localization.vector_math.exp_neg` instead of libm's ``exp``) and multiplies
it into the block's running products.  Both loops are plain arithmetic
that LLVM vectorizes; split in two, each is short enough for the CPU to overlap iterations.
Everything that depends on the measurement only (its direction, 1/2σ², the peak and floor of
the mixture) is computed once per snapshot.

Not ``fastmath``: the replay contract wants the same sums on every CPU.  Vector lanes do the
same IEEE operations as scalar code, in the same order, so the result does not depend on the
vector width either (``tests/runtime/test_replay_other_cpu.py``).
"""

from __future__ import annotations

import math

import numpy as np

from plumbing.kernel_cache import njit

from ..vector_math import exp_neg

LOG_2PI_HALF = 0.5 * math.log(2.0 * math.pi)
BLOCK = 256  # particles per block: the block's columns (a few kB) stay in L1
Q_MAX = 50.0  # exp(-q) under 2e-22 is nothing next to the outlier floor (>= 1e-6 ε u)
# A running product is folded into its logarithm once it leaves [1e-150, 1e150]; between two
# checks the factors can move it by at most exp(±RENORM_LOG), so it stays a normal double.
RENORM_LOG = 340.0


@njit(cache=True)
def _products(parts, cs, meas, use_range, prod, lacc):
    """Per particle i: prod[i]·exp(lacc[i]) = Π_k ((1 − ε) N_b N_r + ε u).

    ``meas`` (K, 11): marker x, y, camera yaw, lens offset, cos β, sin β, ρ, σ_b, σ_r,
    ε, log u (the uniform outlier density).  ``use_range`` False drops the range factor.
    Returns True when some product was folded into ``lacc`` (else ``lacc`` is all zero).
    """
    n = parts.shape[0]
    k_n = meas.shape[0]
    cpsi = np.empty(k_n)
    spsi = np.empty(k_n)
    hb = np.empty(k_n)  # 1 / (2 σ_b²)
    hr = np.empty(k_n)  # 1 / (2 σ_r²)
    peak = np.empty(k_n)  # (1 − ε) / (2π σ_b σ_r) (or / sqrt(2π) σ_b)
    floor = np.empty(k_n)  # ε u
    check = np.zeros(k_n, np.bool_)  # fold the products after this measurement
    lo = 0.0  # the bounds of the log of the factors since the last check
    hi = 0.0
    for k in range(k_n):
        cpsi[k] = math.cos(meas[k, 2])
        spsi[k] = math.sin(meas[k, 2])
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
        # each factor lies in [floor, peak + floor] (exp(-q) <= 1)
        l_lo = min(math.log(floor[k]), 0.0)
        l_hi = max(math.log(peak[k] + floor[k]), 0.0)
        if k > 0 and (lo + l_lo < -RENORM_LOG or hi + l_hi > RENORM_LOG):
            check[k - 1] = True
            lo = 0.0
            hi = 0.0
        lo += l_lo
        hi += l_hi
    if k_n > 0:
        check[k_n - 1] = True
    folded = False
    bx = np.empty(BLOCK)
    by = np.empty(BLOCK)
    bc = np.empty(BLOCK)
    bs = np.empty(BLOCK)
    bq = np.empty(BLOCK)
    bp = np.empty(BLOCK)
    ba = np.empty(BLOCK)
    for i0 in range(0, n, BLOCK):
        m = min(BLOCK, n - i0)
        for t in range(m):
            bx[t] = parts[i0 + t, 0]
            by[t] = parts[i0 + t, 1]
            bc[t] = cs[i0 + t, 0]
            bs[t] = cs[i0 + t, 1]
            bp[t] = 1.0
            ba[t] = 0.0
        for k in range(k_n):
            mx = meas[k, 0]
            my = meas[k, 1]
            off = meas[k, 3]
            ub = meas[k, 4]  # measured direction in the camera's frame: (cos β, sin β)
            vb = meas[k, 5]
            rho = meas[k, 6]
            cp = cpsi[k]
            sp = spsi[k]
            hbk = hb[k]
            hrk = hr[k]
            for t in range(m):
                c = bc[t]
                s = bs[t]
                cc = c * cp - s * sp  # camera heading
                sc = s * cp + c * sp
                dx = mx - (bx[t] + off * cc)
                dy = my - (by[t] + off * sc)
                d = max(math.sqrt(dx * dx + dy * dy), 1e-6)
                ux = cc * ub - sc * vb  # measured direction, world frame
                uy = sc * ub + cc * vb
                q = (2.0 - 2.0 * (ux * dx + uy * dy) / d) * hbk  # chord² = r² + O(r⁴)
                if use_range:
                    er = rho - d
                    q += er * er * hrk
                bq[t] = q
            pk = peak[k]
            fl = floor[k]
            for t in range(m):
                q = bq[t]
                e = exp_neg(min(q, Q_MAX))
                bp[t] *= (pk * e if q < Q_MAX else 0.0) + fl
            if check[k]:
                for t in range(m):
                    p = bp[t]
                    if p < 1e-150 or p > 1e150:
                        ba[t] += math.log(p)
                        bp[t] = 1.0
                        folded = True
        for t in range(m):
            prod[i0 + t] = bp[t]
            lacc[i0 + t] = ba[t]
    return folded


@njit(cache=True)
def sighting_loglik(parts, cs, meas, use_range, out):
    """Sum over measurements of log((1 − ε) N_b N_r + ε u) per particle, into ``out``."""
    lacc = np.empty(parts.shape[0])
    _products(parts, cs, meas, use_range, out, lacc)
    for i in range(out.shape[0]):
        out[i] = lacc[i] + math.log(out[i])
    return out


@njit(cache=True)
def sighting_likelihood(parts, cs, meas, use_range, out):
    """The likelihood of each particle divided by the largest, into ``out``; returns the log of
    the largest (the likelihoods' absolute scale).

    The ratios are those of ``exp(ll − max ll)`` with ``ll`` from :func:`sighting_loglik`, up to
    rounding; without a log or exp per particle when no product left [1e-150, 1e150].
    """
    n = parts.shape[0]
    lacc = np.empty(n)
    if _products(parts, cs, meas, use_range, out, lacc):
        for i in range(n):
            out[i] = lacc[i] + math.log(out[i])
        top = out.max()
        for i in range(n):
            out[i] = math.exp(out[i] - top)
        return top
    top = out.max()
    if not top > 0.0:  # every product underflowed (only with a hostile outlier density)
        out[:] = 0.0
        return -math.inf
    for i in range(n):
        out[i] = out[i] / top
    return math.log(top)
