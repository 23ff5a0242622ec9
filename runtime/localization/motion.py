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

from plumbing.kernel_cache import njit

from .config import FilterConfig
from .vector_math import SINCOS_MAX, sincos

INV_2SQRT3 = 1.0 / (2.0 * math.sqrt(3.0))
TWO_PI = 2.0 * math.pi


@njit(cache=True, inline="always")
def _rotate_taylor(c, s, e):
    """(cos, sin) of θ + e from (cos θ, sin θ) for |e| < 0.4 (error < 1e-8)."""
    e2 = e * e
    ce = 1.0 - e2 * (0.5 - e2 * (1.0 / 24.0 - e2 / 720.0))
    se = e * (1.0 - e2 * (1.0 / 6.0 - e2 * (1.0 / 120.0 - e2 / 5040.0)))
    return c * ce - s * se, s * ce + c * se


@njit(cache=True, inline="always")
def _rotate_small(c, s, e):
    """(cos, sin) of θ + e from (cos θ, sin θ): Taylor series for small e, trig otherwise."""
    if abs(e) < 0.4:
        return _rotate_taylor(c, s, e)
    ce = math.cos(e)
    se = math.sin(e)
    return c * ce - s * se, s * ce + c * se


@njit(cache=True, inline="always")
def _step(x, y, th, g0, g1, g2, g3, d_lin, d_ang, s_ang, s_lin, s_drift, turn_first, fast):
    """One particle moved by the noisy motion: its new x, y, θ, cos θ, sin θ.  ``fast``: the
    vectorizable trigonometry (:func:`runtime.localization.vector_math.sincos`, the Taylor
    rotation), else libm's."""
    turn = d_ang + s_ang * g0
    if turn_first:
        th += turn
    dist = d_lin + s_lin * g1
    lat = abs(d_lin) * s_drift * (0.5 * g2 + INV_2SQRT3 * g3)
    if fast:
        s, c = sincos(th)
    else:
        c = math.cos(th)
        s = math.sin(th)
    x += dist * c - lat * s
    y += dist * s + lat * c
    e = s_drift * g2
    th += e
    if turn_first:
        c, s = _rotate_taylor(c, s, e) if fast else _rotate_small(c, s, e)
    else:
        th += turn
        if fast:
            s, c = sincos(th)
        else:
            c = math.cos(th)
            s = math.sin(th)
    # wrap to [-π, π) (a select, not a branch: the loop stays vectorizable)
    wrapped = th - TWO_PI * np.floor((th + math.pi) / TWO_PI)
    th = wrapped if ((th >= math.pi) | (th < -math.pi)) else th
    return x, y, th, c, s


BLOCK = 256  # particles per block of contiguous columns


@njit(cache=True)
def _apply_motion_drawing(
    parts, cs, d_lin, d_ang, s_ang, s_lin, s_drift, turn_first, rng, draw0, draw1, draw2, draw3
):
    """Move (n, 3) particles in place, drawing their standard normals from ``rng`` (a numpy
    Generator) one block at a time: column q of a particle is drawn when ``drawq``, else 0.

    ``cs`` (n, 2) receives cos and sin of each particle's new heading, so that the
    observation kernel needs no trigonometry of its own.

    The particles go in blocks, copied into contiguous columns, through a loop that LLVM
    vectorizes, with :mod:`runtime.localization.vector_math`'s sine and cosine; unless some
    particle of the block has a heading out of their range or a drift step too large for the
    Taylor rotation (noise of tens of σ: never in practice), then the block goes through
    libm.  Not ``fastmath``: it would let LLVM undo the rounding tricks of ``sincos``.

    Why the kernel draws: numba's Generator runs numpy's own ziggurat on the same bit
    generator, so the draws are the very numbers, in the same order, that
    ``rng.standard_normal((n, k))`` gives for the k drawn columns (replay stays exact); it is
    faster (a predict of N = 5000 with cold caches: 0.58 → 0.42 ms on the development
    machine), and the (n, 4) noise array never goes through memory.
    """
    n = parts.shape[0]
    x = np.empty(BLOCK)
    y = np.empty(BLOCK)
    h = np.empty(BLOCK)
    c = np.empty(BLOCK)
    s = np.empty(BLOCK)
    g = np.zeros((4, BLOCK))
    for i0 in range(0, n, BLOCK):
        m = min(BLOCK, n - i0)
        rare = 0
        for t in range(m):
            if draw0:
                g[0, t] = rng.standard_normal()
            if draw1:
                g[1, t] = rng.standard_normal()
            if draw2:
                g[2, t] = rng.standard_normal()
            if draw3:
                g[3, t] = rng.standard_normal()
            x[t] = parts[i0 + t, 0]
            y[t] = parts[i0 + t, 1]
            h[t] = parts[i0 + t, 2]
            e = abs(s_drift * g[2, t])
            big = abs(h[t]) + abs(d_ang + s_ang * g[0, t]) + e
            rare += (big > SINCOS_MAX) | (e >= 0.4)
        if rare == 0:
            for t in range(m):
                x[t], y[t], h[t], c[t], s[t] = _step(
                    x[t], y[t], h[t], g[0, t], g[1, t], g[2, t], g[3, t],
                    d_lin, d_ang, s_ang, s_lin, s_drift, turn_first, True,
                )  # fmt: skip
        else:
            for t in range(m):
                x[t], y[t], h[t], c[t], s[t] = _step(
                    x[t], y[t], h[t], g[0, t], g[1, t], g[2, t], g[3, t],
                    d_lin, d_ang, s_ang, s_lin, s_drift, turn_first, False,
                )  # fmt: skip
        for t in range(m):
            parts[i0 + t, 0] = x[t]
            parts[i0 + t, 1] = y[t]
            parts[i0 + t, 2] = h[t]
            cs[i0 + t, 0] = c[t]
            cs[i0 + t, 1] = s[t]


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
    """Apply eq. 3.3 with noise to ``parts`` in place (numba kernel); refresh ``cs``.

    The kernel draws the normals itself from ``rng`` (:func:`_apply_motion_drawing`): the same
    numbers in the same order as ``rng.standard_normal((n, k))`` for the k columns a motion
    needs."""
    s_ang, s_lin, s_drift = noise_sigmas(cfg, d_lin, d_ang, angle_scale)
    k = math.sqrt(noise_scale)
    # draw only the noise a motion needs (normal draws are most of predict's cost): a pure
    # turn needs one column, a pure straight move three
    _apply_motion_drawing(
        parts,
        cs,
        float(d_lin),
        float(d_ang),
        s_ang * k,
        s_lin * k,
        s_drift * k,
        cfg.motion_order == "turn-move",
        rng,
        s_ang > 0,
        s_lin > 0,
        s_drift > 0,
        s_drift > 0,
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
