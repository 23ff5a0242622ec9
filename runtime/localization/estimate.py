"""The filter's output after each step: pose estimate, covariance, ESS, spread, particles."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numba import njit
from numpy.typing import ArrayLike


@dataclass
class Estimate:
    """One step's belief summary.

    ``mean``: weighted mean (x, y, θ); θ is the circular mean atan2(Σw sinθ, Σw cosθ).
    ``cov``: 3×3 weighted covariance; θ deviations are wrapped around the circular mean.
    ``ess``: effective sample size 1/Σw² of the weights of the *last weighting*, taken before
    resampling (after resampling the weights are uniform and the ESS would always read N).
    ``spread``: sqrt(trace of the x–y covariance) = RMS distance of the particles from the mean, m.
    ``particles`` (n, 3) and ``weights`` (n,): the current set (weights sum to 1).
    ``timing``: milliseconds of the last predict / update / resample / estimate.

    The dominant mode (:func:`dominant_mode`): ``mode_mean`` / ``mode_cov`` are the weighted
    mean and covariance of the particles in the heaviest cluster, ``mode_weight`` its share of
    the weight.  ``mean`` and ``cov`` are the mode's when the filter's ``estimate`` is ``mode``
    and the whole cloud's (``cloud_mean``, ``cloud_cov``) when it is ``mean`` (the thesis).
    ``lost`` says the estimate is not to be trusted: the cloud is split (the mode holds less
    than ``lost_mode_weight`` of the weight) or spread (the mode's RMS radius exceeds
    ``lost_spread_m``); ``lost_reason`` says which.
    """

    mean: np.ndarray
    cov: np.ndarray
    ess: float
    spread: float
    particles: np.ndarray
    weights: np.ndarray
    n: int
    timing: dict[str, float] = field(default_factory=dict)
    cloud_mean: np.ndarray | None = None
    cloud_cov: np.ndarray | None = None
    mode_mean: np.ndarray | None = None
    mode_cov: np.ndarray | None = None
    mode_weight: float = 1.0
    lost: bool = False
    lost_reason: str = ""

    @property
    def pose(self) -> tuple[float, float, float]:
        return (float(self.mean[0]), float(self.mean[1]), float(self.mean[2]))


@dataclass
class UpdateInfo:
    """What one update did (for logs and tests)."""

    kind: str  # 'markers' | 'bump'
    n_detected: int = 0
    unknown_ids: list[int] = field(default_factory=list)
    mean_likelihood: float = float("nan")  # Σ w_prev · p(z|s): the AMCL w_avg
    ess: float = float("nan")  # before resampling
    resampled: bool = False
    injected: int = 0  # random particles added by augmented-MCL recovery
    zero_weights: str | None = None  # None, 'keep' or 'reinit' when all weights were zero
    refused: int = 0  # measurements the model refused (degenerate corners, ...)
    n_particles: int = 0
    timing: dict[str, float] = field(default_factory=dict)


def wrap_angle(a: ArrayLike) -> np.ndarray:
    """Wrap to [-π, π)."""
    return (np.asarray(a) + math.pi) % (2.0 * math.pi) - math.pi


def weighted_stats(poses: np.ndarray, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Weighted mean (circular for θ) and covariance of (n, 3) poses; ``w`` sums to 1."""
    mx = float(np.dot(w, poses[:, 0]))
    my = float(np.dot(w, poses[:, 1]))
    s = float(np.dot(w, np.sin(poses[:, 2])))
    c = float(np.dot(w, np.cos(poses[:, 2])))
    mth = math.atan2(s, c) if (s * s + c * c) > 1e-24 else 0.0
    dev = np.empty_like(poses)
    dev[:, 0] = poses[:, 0] - mx
    dev[:, 1] = poses[:, 1] - my
    dev[:, 2] = wrap_angle(poses[:, 2] - mth)
    cov = (dev * w[:, None]).T @ dev
    return np.array([mx, my, mth]), cov


MODE_MAX_BINS = 128  # per axis: the mode search costs O(n + bins²) whatever the cloud's size


@njit(cache=True, inline="always")
def _taper1(d2, r):
    """The mode kernel at squared distance ``d2``: 1 within ``r``, a cosine taper to 0 at
    1.5 r.  A particle's share of the mode changes smoothly with its position, so a last-bit
    difference in a particle (another CPU) moves the mode's mean by a last-bit amount, not by
    a particle's weight (a hard radius would)."""
    r15 = 1.5 * r
    if d2 >= r15 * r15:
        return 0.0
    d = math.sqrt(d2)
    if d <= r:
        return 1.0
    return 0.5 * (1.0 + math.cos(math.pi * ((d - r) / (0.5 * r))))


@njit(cache=True)
def _taper(d2, r):
    """:func:`_taper1` of each squared distance in ``d2``."""
    out = np.empty_like(d2)
    for i in range(d2.shape[0]):
        out[i] = _taper1(d2[i], r)
    return out


@njit(cache=True)
def _mean_shift(x, y, w, cx, cy, r, max_steps=50):
    """Mean shift of the tapered flat kernel (:func:`_taper1`) from (cx, cy) to convergence.

    One pass over the particles per step, with no temporaries: in numpy each step allocated
    five arrays of N, and the search cost more than the filter update it follows (measured:
    ~40 ms of a 5000-particle estimate under load).  Not ``fastmath``: replay reproduces it."""
    for _ in range(max_steps):
        ws = 0.0
        sx = 0.0
        sy = 0.0
        for i in range(x.shape[0]):
            dx = x[i] - cx
            dy = y[i] - cy
            k = w[i] * _taper1(dx * dx + dy * dy, r)
            if k == 0.0:
                continue
            ws += k
            sx += k * x[i]
            sy += k * y[i]
        if ws <= 0.0:
            break
        nxt = sx / ws
        nyt = sy / ws
        done = abs(nxt - cx) + abs(nyt - cy) < 1e-12
        cx = nxt
        cy = nyt
        if done:
            break
    return cx, cy


def dominant_mode(
    poses: np.ndarray, w: np.ndarray, radius: float = 0.5, cell: float = 0.25
) -> tuple[np.ndarray, np.ndarray, float]:
    """(mean, cov, weight) of the heaviest cluster of a weighted particle cloud.

    The x–y plane is binned (``cell`` m, coarser if the cloud is wide); from the heaviest bin's
    weighted centroid a mean shift with a flat kernel of ``radius`` (tapered to 0 at 1.5×,
    :func:`_taper1`) runs to convergence, and the mode is the particles under the kernel,
    weighted by it.  A cloud with one mode gives its mean; one split in two gives the heavier
    part, not the empty middle.  Converging (rather than a fixed number of steps) makes the
    result depend on the start bin only through which basin it lies in.
    """
    x, y = poses[:, 0], poses[:, 1]
    x0, x1, y0, y1 = float(x.min()), float(x.max()), float(y.min()), float(y.max())
    c = max(cell, (x1 - x0) / MODE_MAX_BINS, (y1 - y0) / MODE_MAX_BINS, 1e-9)
    nx = int((x1 - x0) / c) + 1
    ny = int((y1 - y0) / c) + 1
    ix = np.minimum(((x - x0) / c).astype(np.int64), nx - 1)
    iy = np.minimum(((y - y0) / c).astype(np.int64), ny - 1)
    mass = np.bincount(iy * nx + ix, weights=w, minlength=nx * ny)
    k = int(np.argmax(mass))
    sel = (iy * nx + ix) == k
    r = max(radius, c)
    w0 = w[sel].sum()
    cx, cy = float(np.dot(w[sel], x[sel]) / w0), float(np.dot(w[sel], y[sel]) / w0)
    xs, ys, ws_ = (np.ascontiguousarray(v, dtype=np.float64) for v in (x, y, w))
    cx, cy = _mean_shift(xs, ys, ws_, cx, cy, r)
    kw = w * _taper(np.ascontiguousarray((x - cx) ** 2 + (y - cy) ** 2), float(r))
    ws = float(kw.sum())
    if ws <= 0.0:
        return weighted_stats(poses, w) + (1.0,)
    mean, cov = weighted_stats(poses, kw / ws)
    return mean, cov, ws


def make_estimate(
    poses,
    w,
    ess,
    timing,
    use_mode: bool = False,
    mode_radius: float = 0.5,
    lost_mode_weight: float = 0.6,
    lost_spread_m: float = 1.0,
) -> Estimate:
    cloud_mean, cloud_cov = weighted_stats(poses, w)
    mode_mean, mode_cov, mode_w = dominant_mode(poses, w, mode_radius)
    mean, cov = (mode_mean, mode_cov) if use_mode else (cloud_mean, cloud_cov)
    spread = math.sqrt(max(0.0, float(cov[0, 0] + cov[1, 1])))
    mode_spread = math.sqrt(max(0.0, float(mode_cov[0, 0] + mode_cov[1, 1])))
    cloud_spread = math.sqrt(max(0.0, float(cloud_cov[0, 0] + cloud_cov[1, 1])))
    lost, why = False, ""
    if mode_w < lost_mode_weight:
        lost, why = True, f"cloud split: the main mode holds {mode_w:.2f} of the weight"
    elif max(mode_spread, cloud_spread if not use_mode else mode_spread) > lost_spread_m:
        lost, why = True, f"cloud spread: {max(mode_spread, cloud_spread):.2f} m RMS"
    return Estimate(
        mean, cov, float(ess), spread, poses, w, int(len(w)), dict(timing),
        cloud_mean, cloud_cov, mode_mean, mode_cov, float(mode_w), lost, why,
    )  # fmt: skip
