"""The vectorizable exp and sincos of runtime.localization.vector_math against libm, and the
motion kernel that uses them against its plain-numpy twin."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numba import njit

from runtime.localization import motion
from runtime.localization.config import load_filter_config
from runtime.localization.vector_math import EXP_NEG_MAX, SINCOS_MAX, exp_neg, sincos


@njit
def _exp_all(q, out):
    for i in range(q.shape[0]):
        out[i] = exp_neg(q[i])


@njit
def _sincos_all(x, s, c):
    for i in range(x.shape[0]):
        s[i], c[i] = sincos(x[i])


def test_exp_neg_is_within_two_ulp_of_libm():
    rng = np.random.default_rng(0)
    q = np.concatenate(
        [rng.uniform(0.0, 50.0, 200_000), rng.uniform(0.0, EXP_NEG_MAX, 50_000),
         [0.0, 1e-300, math.log(2.0) / 2, math.log(2.0), 49.999, EXP_NEG_MAX]]
    )  # fmt: skip
    out = np.empty_like(q)
    _exp_all(q, out)
    ref = np.array([math.exp(-v) for v in q])
    ulps = np.abs(out - ref) / np.spacing(ref)
    assert ulps.max() <= 2.0
    assert np.mean(out == ref) > 0.5  # mostly the very same double


def test_sincos_is_within_two_tenths_of_a_femto_of_libm():
    rng = np.random.default_rng(1)
    x = np.concatenate(
        [rng.uniform(-4.0, 4.0, 200_000), rng.uniform(-SINCOS_MAX, SINCOS_MAX, 100_000),
         np.arange(-600, 601) * (math.pi / 2), np.arange(-600, 601) * (math.pi / 4),
         [0.0, -0.0, 1e-300, -1e-300, math.pi, -math.pi]]
    )  # fmt: skip
    s, c = np.empty_like(x), np.empty_like(x)
    _sincos_all(x, s, c)
    rs = np.array([math.sin(v) for v in x])
    rc = np.array([math.cos(v) for v in x])
    assert np.abs(s - rs).max() <= 2.3e-16
    assert np.abs(c - rc).max() <= 2.3e-16
    assert np.all(np.abs(s) <= 1.0) and np.all(np.abs(c) <= 1.0)


@pytest.mark.parametrize("order", ["turn-move", "move-turn"])
@pytest.mark.parametrize(
    "d_lin,d_ang", [(0.1, 0.05), (0.05, 0.63), (1.0, 1e-3), (-0.3, -2.5), (0.2, 3000.0)]
)
def test_motion_kernel_matches_the_numpy_version(order, d_lin, d_ang):
    # same seed, same draws (both take (n, 4) normals when the move both turns and drives):
    # same particles up to rounding,
    # through the vectorized path and (d_ang = 3000 rad: beyond sincos's range) libm's
    cfg = load_filter_config({"base": "thesis", "motion_order": order})
    rng0 = np.random.default_rng(7)
    parts = np.column_stack(
        [rng0.normal(0, 5, 3000), rng0.normal(0, 5, 3000), rng0.uniform(-math.pi, math.pi, 3000)]
    )
    ours, base = parts.copy(), parts.copy()
    cs = motion.heading_cs(ours)
    motion.sample_motion(ours, cs, d_lin, d_ang, cfg, np.random.default_rng(3))
    motion.sample_motion_numpy(base, d_lin, d_ang, cfg, np.random.default_rng(3))
    assert np.abs(ours[:, :2] - base[:, :2]).max() < 1e-12
    dth = (ours[:, 2] - base[:, 2] + math.pi) % (2 * math.pi) - math.pi
    assert np.abs(dth).max() < 1e-9  # a reduction of 3000 rad loses a few digits
    assert np.all((ours[:, 2] >= -math.pi) & (ours[:, 2] < math.pi))
    # cs is cos, sin of the new heading (to the 1e-8 of the drift's Taylor rotation)
    assert np.abs(cs - motion.heading_cs(ours)).max() < 1e-8


@pytest.mark.parametrize(
    "d_lin,d_ang,k", [(0.1, 0.05, 4), (0.0, 0.3, 1), (0.2, 0.0, 3), (0.0, 0.0, 0)]
)
def test_motion_kernel_draws_numpys_stream(d_lin, d_ang, k):
    # the kernel draws inside numba from the filter's Generator: the same numbers, in the same
    # order, as rng.standard_normal((n, k)) for the k columns the motion needs (what replay of
    # recordings made before the kernel drew for itself relies on), and the generator's state
    # advances by exactly those draws
    cfg = load_filter_config({"base": "range-bearing"})
    n = 1000
    rng0 = np.random.default_rng(5)
    parts = np.column_stack(
        [rng0.normal(0, 5, n), rng0.normal(0, 5, n), rng0.uniform(-math.pi, math.pi, n)]
    )
    ours = parts.copy()
    cs = motion.heading_cs(ours)
    rng = np.random.Generator(np.random.SFC64(11))
    motion.sample_motion(ours, cs, d_lin, d_ang, cfg, rng)
    ref = np.random.Generator(np.random.SFC64(11))
    g = np.zeros((n, 4))
    s_ang, s_lin, s_drift = motion.noise_sigmas(cfg, d_lin, d_ang, 1.0)
    cols = [q for q, on in enumerate((s_ang > 0, s_lin > 0, s_drift > 0, s_drift > 0)) if on]
    assert len(cols) == k
    if cols:
        g[:, cols] = ref.standard_normal((n, k))
    assert rng.random() == ref.random()
    turn = d_ang + s_ang * g[:, 0]
    th = parts[:, 2] + turn
    dist = d_lin + s_lin * g[:, 1]
    lat = abs(d_lin) * s_drift * (0.5 * g[:, 2] + motion.INV_2SQRT3 * g[:, 3])
    assert np.abs(ours[:, 0] - (parts[:, 0] + dist * np.cos(th) - lat * np.sin(th))).max() < 1e-12
    assert np.abs(ours[:, 1] - (parts[:, 1] + dist * np.sin(th) + lat * np.cos(th))).max() < 1e-12
