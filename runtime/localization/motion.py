"""Motion model, eq. 3.3: an in-place turn, then a straight move, each with Gaussian error.

Thesis slip: eq. 3.3 (and the noise-free matrix before it) translates along θ_{t−1}, the
heading *before* the turn, i.e. move-then-turn, while the text says the robot turns in place and
then drives straight. We default to turn-then-move (``motion_order: turn-move``); ``move-turn``
reproduces the matrix as printed.

Noise law (see :class:`~runtime.localization.config.FilterConfig`): variances linear in |motion|,

    ψ  ~ N(0, q_a |d_ang|)            turn error
    φ  ~ N(0, q_l |d_lin|)            along-track error
    heading random walk of q_d per metre while driving, discretized exactly over the move:
        Δθ = sqrt(q_d d) g1,   lateral L = d sqrt(q_d d) (g1/2 + g2/(2√3))
        (Var Δθ = q_d d, Var L = q_d d³/3, Cov = q_d d²/2, g1, g2 ~ N(0, 1) independent)

so the moments of a long move equal those of the same move split into pieces (to first order),
whatever the runtime's predict granularity.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .config import FilterConfig

INV_2SQRT3 = 1.0 / (2.0 * math.sqrt(3.0))
TWO_PI = 2.0 * math.pi


@njit(cache=True, inline="always")
def _rotate_small(c, s, e):
    """(cos, sin) of θ + e from (cos θ, sin θ): Taylor series for small e, trig otherwise."""
    if abs(e) < 0.4:
        e2 = e * e
        ce = 1.0 - e2 * (0.5 - e2 * (1.0 / 24.0 - e2 / 720.0))  # error < 1e-8 for |e| < 0.4
        se = e * (1.0 - e2 * (1.0 / 6.0 - e2 * (1.0 / 120.0 - e2 / 5040.0)))
    else:
        ce = math.cos(e)
        se = math.sin(e)
    return c * ce - s * se, s * ce + c * se


@njit(cache=True, fastmath=True)
def _apply_motion(parts, cs, d_lin, d_ang, s_ang, s_lin, s_drift, turn_first, noise):
    """Move (n, 3) particles in place; ``noise`` is (n, 4) standard normals.

    ``cs`` (n, 2) receives cos and sin of each particle's new heading, so that the
    observation kernel needs no trigonometry of its own.
    """
    n = parts.shape[0]
    ad = abs(d_lin)
    for i in range(n):
        th = parts[i, 2]
        turn = d_ang + s_ang * noise[i, 0]
        if turn_first:
            th += turn
        g1 = noise[i, 2]
        dist = d_lin + s_lin * noise[i, 1]
        lat = ad * s_drift * (0.5 * g1 + INV_2SQRT3 * noise[i, 3])
        c = math.cos(th)
        s = math.sin(th)
        parts[i, 0] += dist * c - lat * s
        parts[i, 1] += dist * s + lat * c
        e = s_drift * g1
        th += e
        if turn_first:
            c, s = _rotate_small(c, s, e)
        else:
            th += turn
            c = math.cos(th)
            s = math.sin(th)
        # wrap to [-π, π); a branch is cheaper than fmod for the usual small overshoot
        if th >= math.pi or th < -math.pi:
            th -= TWO_PI * math.floor((th + math.pi) / TWO_PI)
        parts[i, 2] = th
        cs[i, 0] = c
        cs[i, 1] = s


def heading_cs(parts: np.ndarray) -> np.ndarray:
    """(n, 2) cos and sin of the headings."""
    return np.column_stack([np.cos(parts[:, 2]), np.sin(parts[:, 2])])


def noise_sigmas(
    cfg: FilterConfig, d_lin: float, d_ang: float, angle_scale: float
) -> tuple[float, float, float]:
    """σ of the turn, the along-track error and the heading drift (rad, m, rad)."""
    s_ang = math.sqrt(cfg.ang_var_per_rad * angle_scale * abs(d_ang))
    s_lin = math.sqrt(cfg.lin_var_per_m * abs(d_lin))
    s_drift = math.sqrt(cfg.drift_var_per_m * angle_scale * abs(d_lin))
    return s_ang, s_lin, s_drift


def angle_scale_for(cfg: FilterConfig, angle_source: str, noise_scale: float) -> float:
    if angle_source == "gyro":
        a = 1.0
    elif angle_source == "create":
        a = cfg.create_angle_var_scale
    else:
        raise ValueError(f"angle_source must be 'gyro' or 'create', got {angle_source!r}")
    return a * noise_scale


def sample_motion(
    parts: np.ndarray,
    cs: np.ndarray,
    d_lin: float,
    d_ang: float,
    cfg: FilterConfig,
    rng: np.random.Generator,
    angle_scale: float = 1.0,
    noise_scale: float = 1.0,
) -> None:
    """Apply eq. 3.3 with noise to ``parts`` in place (numba kernel); refresh ``cs``."""
    s_ang, s_lin, s_drift = noise_sigmas(cfg, d_lin, d_ang, angle_scale)
    k = math.sqrt(noise_scale)
    n = parts.shape[0]
    # draw only the noise a motion needs (normal draws are most of predict's cost): a pure
    # turn needs one column, a pure straight move three
    cols = [q for q, on in enumerate((s_ang > 0, s_lin > 0, s_drift > 0, s_drift > 0)) if on]
    if len(cols) == 4:
        noise = rng.standard_normal((n, 4))
    else:
        noise = np.zeros((n, 4))
        if cols:
            noise[:, cols] = rng.standard_normal((n, len(cols)))
    _apply_motion(
        parts,
        cs,
        float(d_lin),
        float(d_ang),
        s_ang * k,
        s_lin * k,
        s_drift * k,
        cfg.motion_order == "turn-move",
        noise,
    )


def sample_motion_numpy(parts, d_lin, d_ang, cfg, rng, angle_scale=1.0):
    """Plain vectorized numpy version of :func:`sample_motion` (benchmark baseline)."""
    s_ang, s_lin, s_drift = noise_sigmas(cfg, d_lin, d_ang, angle_scale)
    g = rng.standard_normal((parts.shape[0], 4))
    turn = d_ang + s_ang * g[:, 0]
    th = parts[:, 2] + turn if cfg.motion_order == "turn-move" else parts[:, 2].copy()
    dist = d_lin + s_lin * g[:, 1]
    lat = abs(d_lin) * s_drift * (0.5 * g[:, 2] + INV_2SQRT3 * g[:, 3])
    c, s = np.cos(th), np.sin(th)
    parts[:, 0] += dist * c - lat * s
    parts[:, 1] += dist * s + lat * c
    th = th + s_drift * g[:, 2]
    if cfg.motion_order != "turn-move":
        th = th + turn
    parts[:, 2] = (th + math.pi) % (2.0 * math.pi) - math.pi
