"""The filter's output after each step: pose estimate, covariance, ESS, spread, particles."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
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
    """

    mean: np.ndarray
    cov: np.ndarray
    ess: float
    spread: float
    particles: np.ndarray
    weights: np.ndarray
    n: int
    timing: dict[str, float] = field(default_factory=dict)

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


def make_estimate(poses, w, ess, timing) -> Estimate:
    mean, cov = weighted_stats(poses, w)
    spread = math.sqrt(max(0.0, float(cov[0, 0] + cov[1, 1])))
    return Estimate(mean, cov, float(ess), spread, poses, w, int(len(w)), dict(timing))
