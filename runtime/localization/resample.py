"""Resamplers: low-variance (thesis Algorithm 1), multinomial, stratified, residual.

Each returns the indices of the chosen particles; all are unbiased (the expected number of
copies of particle i is N·w_i; the tests check it). They differ in variance: multinomial has
the most, residual and stratified less, low-variance (systematic) the least in practice.

Algorithm 1 note: its inner loop ``while u > c`` can walk past the last particle when the
cumulative sum of float weights ends slightly below 1; we stop at the last index.
"""

from __future__ import annotations

import numpy as np

from plumbing.kernel_cache import njit

RESAMPLERS = ("low-variance", "multinomial", "stratified", "residual")


@njit(cache=True)
def _walk(w, u, out):
    """Indices for sorted positions ``u`` in [0, 1) against the cumulative weights."""
    n = w.shape[0]
    i = 0
    c = w[0]
    for m in range(u.shape[0]):
        while u[m] > c and i < n - 1:
            i += 1
            c += w[i]
        out[m] = i
    return out


@njit(cache=True)
def _low_variance(w, r, n_out):
    """Thesis Algorithm 1 (Thrun et al.): one random r in [0, 1/N), positions r + m/N."""
    out = np.empty(n_out, np.int64)
    n = w.shape[0]
    i = 0
    c = w[0]
    step = 1.0 / n_out
    for m in range(n_out):
        u = r + step * m
        while u > c and i < n - 1:
            i += 1
            c += w[i]
        out[m] = i
    return out


def low_variance(w: np.ndarray, rng: np.random.Generator, n_out: int | None = None) -> np.ndarray:
    n_out = len(w) if n_out is None else n_out
    return _low_variance(w, rng.random() / n_out, n_out)


def multinomial(w: np.ndarray, rng: np.random.Generator, n_out: int | None = None) -> np.ndarray:
    """N independent draws; sorted uniforms from normalized exponential spacings, O(N)."""
    n_out = len(w) if n_out is None else n_out
    e = rng.standard_exponential(n_out + 1)
    u = np.cumsum(e)
    u = u[:-1] / u[-1]
    return _walk(w, u, np.empty(n_out, np.int64))


def stratified(w: np.ndarray, rng: np.random.Generator, n_out: int | None = None) -> np.ndarray:
    """One uniform in each stratum [m/N, (m+1)/N)."""
    n_out = len(w) if n_out is None else n_out
    u = (np.arange(n_out) + rng.random(n_out)) / n_out
    return _walk(w, u, np.empty(n_out, np.int64))


def residual(w: np.ndarray, rng: np.random.Generator, n_out: int | None = None) -> np.ndarray:
    """floor(N w_i) copies of each particle, the remainder multinomially on the residuals."""
    n_out = len(w) if n_out is None else n_out
    nw = n_out * w
    copies = np.floor(nw).astype(np.int64)
    det = np.repeat(np.arange(len(w)), copies)
    rest = n_out - int(copies.sum())
    if rest <= 0:
        return det[:n_out]
    res = nw - copies
    res = res / res.sum()
    return np.concatenate([det, multinomial(res, rng, rest)])


_FUNCS = {
    "low-variance": low_variance,
    "multinomial": multinomial,
    "stratified": stratified,
    "residual": residual,
}


def resample(
    name: str, w: np.ndarray, rng: np.random.Generator, n_out: int | None = None
) -> np.ndarray:
    """Indices drawn by resampler ``name`` from normalized weights ``w``."""
    return _FUNCS[name](w, rng, n_out)


@njit(cache=True)
def gather(parts, cs, idx):
    """parts[idx], cs[idx] (a plain loop: faster than numpy fancy indexing of (n, 3))."""
    n = idx.shape[0]
    p2 = np.empty((n, 3))
    c2 = np.empty((n, 2))
    for m in range(n):
        i = idx[m]
        p2[m, 0] = parts[i, 0]
        p2[m, 1] = parts[i, 1]
        p2[m, 2] = parts[i, 2]
        c2[m, 0] = cs[i, 0]
        c2[m, 1] = cs[i, 1]
    return p2, c2


def ess(w: np.ndarray) -> float:
    """Effective sample size 1/Σw² of normalized weights."""
    return float(1.0 / np.dot(w, w))
