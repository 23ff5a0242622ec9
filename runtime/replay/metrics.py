"""Trajectory and outcome metrics shared by ``robot-replay`` and ``robot-place compare``.

* ATE: absolute trajectory error, the RMSE of the position difference between an estimated and a
  reference trajectory after associating timestamps.  No alignment is applied: the filter and
  the ground truth live in the same map frame (the markers fix it), so an SE(2)/Umeyama alignment
  as in visual odometry would hide exactly the error we want to see.  ``evo_ape tum`` without
  ``--align`` computes the same number from the TUM files that :func:`write_tum` writes.
* Box-and-whisker statistics as defined in the thesis's Appendix C, which differ from
  numpy's percentiles: Q1 is the median of the data points lower than *and including* Q2, Q3 the
  median of those higher than and including Q2; the whiskers are the most extreme data points
  within 1.5 IQR of the box.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from plumbing.atomic import write_atomic


def associate(t_est: np.ndarray, t_ref: np.ndarray, max_dt: float = 0.05) -> tuple:
    """Indices (i_est, i_ref) pairing each estimate with the nearest reference time (<= max_dt)."""
    t_est = np.asarray(t_est, dtype=float)
    t_ref = np.asarray(t_ref, dtype=float)
    if len(t_est) == 0 or len(t_ref) == 0:
        return np.zeros(0, dtype=int), np.zeros(0, dtype=int)
    order = np.argsort(t_ref)
    ts = t_ref[order]
    j = (
        np.clip(np.searchsorted(ts, t_est), 1, len(ts) - 1)
        if len(ts) > 1
        else np.zeros(len(t_est), dtype=int)
    )
    if len(ts) > 1:
        left_closer = np.abs(t_est - ts[j - 1]) <= np.abs(ts[j] - t_est)
        j = np.where(left_closer, j - 1, j)
    ok = np.abs(ts[j] - t_est) <= max_dt
    return np.flatnonzero(ok), order[j[ok]]


def ate_rmse(est_xy: np.ndarray, ref_xy: np.ndarray) -> float:
    """RMSE of the Euclidean position error over already associated pairs (NaN if empty)."""
    est_xy = np.asarray(est_xy, dtype=float).reshape(-1, 2)
    ref_xy = np.asarray(ref_xy, dtype=float).reshape(-1, 2)
    if len(est_xy) == 0:
        return math.nan
    return float(np.sqrt(np.mean(np.sum((est_xy - ref_xy) ** 2, axis=1))))


def write_tum(path: str | Path, t, x, y, theta) -> Path:
    """Write a planar trajectory in TUM format: ``t tx ty tz qx qy qz qw`` (z = 0, yaw only)."""
    path = Path(path)
    t, x, y, theta = (np.asarray(v, dtype=float) for v in (t, x, y, theta))
    qz, qw = np.sin(theta / 2.0), np.cos(theta / 2.0)
    rows = np.column_stack([t, x, y, np.zeros_like(t), np.zeros_like(t), np.zeros_like(t), qz, qw])
    return write_atomic(
        path, lambda tmp: np.savetxt(tmp, rows, fmt="%.9f", header="timestamp tx ty tz qx qy qz qw")
    )


def read_tum(path: str | Path) -> np.ndarray:
    """Read a TUM file back as (K, 4): t, x, y, yaw."""
    data = np.loadtxt(path, comments="#", ndmin=2)
    yaw = 2.0 * np.arctan2(data[:, 6], data[:, 7])
    return np.column_stack([data[:, 0], data[:, 1], data[:, 2], yaw])


@dataclass(frozen=True)
class WhiskerStats:
    q1: float
    median: float
    q3: float
    low_whisker: float
    high_whisker: float
    outliers: tuple[float, ...]


def whisker_stats(values) -> WhiskerStats:
    """Box-and-whisker figures exactly as thesis Appendix C defines them."""
    v = np.sort(np.asarray(values, dtype=float))
    if len(v) == 0:
        raise ValueError("no data")
    q2 = float(np.median(v))
    q1 = float(np.median(v[v <= q2]))
    q3 = float(np.median(v[v >= q2]))
    iqr = q3 - q1
    lo_lim, hi_lim = q1 - 1.5 * iqr, q3 + 1.5 * iqr
    inside = v[(v >= lo_lim) & (v <= hi_lim)]
    outliers = tuple(float(a) for a in v[(v < lo_lim) | (v > hi_lim)])
    return WhiskerStats(q1, q2, q3, float(inside.min()), float(inside.max()), outliers)
