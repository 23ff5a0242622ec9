"""The filter's output after each step: pose estimate, covariance, ESS, spread, particles."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal, get_args

import numpy as np
from numpy.typing import ArrayLike

from plumbing.kernel_cache import njit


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
    p = np.ascontiguousarray(poses, dtype=np.float64)
    sin, cos = _sincos(p[:, 2])
    return _stats(p, sin, cos, np.ascontiguousarray(w, dtype=np.float64))


def _stats(p: np.ndarray, sin: np.ndarray, cos: np.ndarray, w: np.ndarray):
    mean = np.empty(3)
    cov = np.empty((3, 3))
    _weighted_stats(p[:, 0], p[:, 1], p[:, 2], sin, cos, w, mean, cov)
    return mean, cov


@njit(cache=True)
def _sincos(th):
    """sin and cos of each heading (libm's, the same on every CPU), computed once for both
    statistics of an estimate."""
    s = np.empty_like(th)
    c = np.empty_like(th)
    for i in range(th.shape[0]):
        s[i] = math.sin(th[i])
        c[i] = math.cos(th[i])
    return s, c


@njit(cache=True)
def _weighted_stats(x, y, th, sin, cos, w, mean, cov):
    """:func:`weighted_stats` in two passes over the particles, into ``mean`` and ``cov``.

    Compiled because an estimate runs it twice per filter update (the cloud and its mode),
    and in numpy its temporaries (sin, cos, deviations, a weighted copy) cost 0.8 ms of
    5000 particles, more than the likelihood of a sighting (measured on this machine).  The
    sums run in particle order, where numpy's dot splits them: the results differ in the
    last bits only, inside replay's tolerance.  Not ``fastmath``: replay reproduces it."""
    n = x.shape[0]
    mx = 0.0
    my = 0.0
    s = 0.0
    c = 0.0
    for i in range(n):
        wi = w[i]
        if wi == 0.0:
            continue  # adds exactly nothing: the mode's weights are 0 outside its kernel
        mx += wi * x[i]
        my += wi * y[i]
        s += wi * sin[i]
        c += wi * cos[i]
    mth = math.atan2(s, c) if (s * s + c * c) > 1e-24 else 0.0
    cxx = cxy = cxt = cyy = cyt = ctt = 0.0
    two_pi = 2.0 * math.pi
    for i in range(n):
        wi = w[i]
        if wi == 0.0:
            continue
        dx = x[i] - mx
        dy = y[i] - my
        # wrap_angle, as (a + π) % 2π - π: for 0 ≤ a + π < 2π (nearly every particle) the
        # modulo is a + π exactly, so it is only computed (a libm fmod) outside that range
        a = th[i] - mth + math.pi
        if not 0.0 <= a < two_pi:
            a = a % two_pi
        dt = a - math.pi
        cxx += wi * dx * dx
        cxy += wi * dx * dy
        cxt += wi * dx * dt
        cyy += wi * dy * dy
        cyt += wi * dy * dt
        ctt += wi * dt * dt
    mean[0] = mx
    mean[1] = my
    mean[2] = mth
    cov[0, 0] = cxx
    cov[0, 1] = cov[1, 0] = cxy
    cov[0, 2] = cov[2, 0] = cxt
    cov[1, 1] = cyy
    cov[1, 2] = cov[2, 1] = cyt
    cov[2, 2] = ctt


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


MODE_STEPS_CAPPED = 50  # the "capped" search's steps (the search before 2026-12-25)
MODE_STEPS_CONVERGED = 500  # a bound on the "converged" search (observed: at most ~60)
MODE_TOLERANCE_M = 1e-12  # a step shorter than this (|dx| + |dy|) ends the search
# plain steps before the "converged" search extrapolates: a search that ends within them
# gives the capped search's centre bit for bit (the default filter's end in 1-5 steps while
# it sees markers: 5815 searches of 18 runs with placements, 2026-12-25; with no markers its
# cloud grows wide and the searches take longer)
MODE_PLAIN_STEPS = 8


@njit(cache=True, inline="always")
def _shift_sums(x, y, w, cx, cy, r):
    """One mean-shift step's sums at (cx, cy): the kernel's weight, and its x and y moments."""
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
    return ws, sx, sy


@njit(cache=True)
def _mean_shift(x, y, w, cx, cy, r, max_steps=MODE_STEPS_CAPPED):
    """Mean shift of the tapered flat kernel (:func:`_taper1`) from (cx, cy), at most
    ``max_steps`` steps: the ``capped`` search.

    The cap is a slip of the first version, whose docstring said "to convergence": the kernel
    converges linearly, and on a thesis filter's wide, flat clouds by 0.9 a step or slower, so
    46 % to 76 % of that filter's estimates stop at the cap, and about 4 % of them more than
    1 cm from the mode they mean (at most 0.33 m; measured on the clouds of two runs,
    2026-12-25).  The default filter's end in 1-5 steps while it sees markers.  Kept as
    ``mode_search: capped``, to make runs of the earlier code again;
    :func:`_mean_shift_converged`, the default, is the search its docstring meant.

    One pass over the particles per step, with no temporaries: in numpy each step allocated
    five arrays of N, and the search cost more than the filter update it follows (measured:
    ~40 ms of a 5000-particle estimate under load).  Not ``fastmath``: replay reproduces it."""
    for _ in range(max_steps):
        ws, sx, sy = _shift_sums(x, y, w, cx, cy, r)
        if ws <= 0.0:
            break
        nxt = sx / ws
        nyt = sy / ws
        done = abs(nxt - cx) + abs(nyt - cy) < MODE_TOLERANCE_M
        cx = nxt
        cy = nyt
        if done:
            break
    return cx, cy


@njit(cache=True)
def _mean_shift_converged(
    x, y, w, cx, cy, r, max_steps=MODE_STEPS_CONVERGED, plain_steps=MODE_PLAIN_STEPS
):
    """The mean shift of :func:`_mean_shift` run to its fixed point (a step shorter than
    ``MODE_TOLERANCE_M``), with Anderson acceleration; returns (cx, cy, steps, converged).

    The mean-shift map T is a fixed-point iteration that converges linearly, and slowly where
    the cloud is flat.  After ``plain_steps`` plain steps each step extrapolates from the
    last three residuals g = T(c) − c (Anderson, depth 2: in the plane, two differences of
    residuals fix the local linear map), which reaches the fixed point in about 12 steps where
    plain steps took 50-400.  Guards, so the search stays in the start's basin: a jump of
    more than half the kernel radius, or against the plain step, is not taken (the plain
    step is), and a residual that grew forgets the history.  The result is a plain step's
    image T(c), a weighted mean of particles; only if the kernel holds no particle at some
    point is it that point (``dominant_mode`` then takes the whole cloud, as for the capped
    search).  On the
    725 clouds of two thesis-filter runs it ends within 2e-11 m of where 5000 plain steps
    end, in 11-13 steps on average (at most 49), 2.7-3.1 times cheaper than the capped
    search (measured 2026-12-25)."""
    hx = np.zeros(3)
    hy = np.zeros(3)
    fx = np.zeros(3)
    fy = np.zeros(3)
    m = 0
    prev_res = math.inf
    tx = cx
    ty = cy
    for step in range(1, max_steps + 1):
        ws, sx, sy = _shift_sums(x, y, w, cx, cy, r)
        if ws <= 0.0:
            return cx, cy, step, False
        tx = sx / ws
        ty = sy / ws
        gx = tx - cx
        gy = ty - cy
        res = abs(gx) + abs(gy)
        if res < MODE_TOLERANCE_M:
            return tx, ty, step, True
        if res > prev_res:
            m = 0  # the last extrapolation made it worse: start the history again
        prev_res = res
        for j in range(2, 0, -1):
            hx[j] = hx[j - 1]
            hy[j] = hy[j - 1]
            fx[j] = fx[j - 1]
            fy[j] = fy[j - 1]
        hx[0] = cx
        hy[0] = cy
        fx[0] = gx
        fy[0] = gy
        m = min(m + 1, 3)
        nx = tx
        ny = ty
        if step >= plain_steps and m >= 2:
            ok = False
            ax = tx
            ay = ty
            a1x = fx[0] - fx[1]
            a1y = fy[0] - fy[1]
            if m == 3:
                # min |g - G γ| over γ with G's columns the residuals' differences: square here
                a2x = fx[1] - fx[2]
                a2y = fy[1] - fy[2]
                det = a1x * a2y - a2x * a1y
                scale = (abs(a1x) + abs(a1y)) * (abs(a2x) + abs(a2y))
                if scale > 0.0 and abs(det) > 1e-10 * scale:
                    g1 = (gx * a2y - a2x * gy) / det
                    g2 = (a1x * gy - gx * a1y) / det
                    ax = tx - g1 * (hx[0] - hx[1] + a1x) - g2 * (hx[1] - hx[2] + a2x)
                    ay = ty - g1 * (hy[0] - hy[1] + a1y) - g2 * (hy[1] - hy[2] + a2y)
                    ok = True
            if not ok:
                den = a1x * a1x + a1y * a1y
                if den > 0.0:
                    g1 = (a1x * gx + a1y * gy) / den
                    ax = tx - g1 * (hx[0] - hx[1] + a1x)
                    ay = ty - g1 * (hy[0] - hy[1] + a1y)
                    ok = True
            # forward and short: an extrapolation against the plain step, or beyond half
            # the kernel, can land in the next basin.  Of 300 random multimodal clouds
            # (tests/runtime/test_mode_search.py), 13 searches ended at another mode than plain
            # steps reach without these guards, 1 with the length's alone, 7 with the
            # direction's alone, none with both.
            jx = ax - cx
            jy = ay - cy
            if ok and abs(jx) + abs(jy) < 0.5 * r and jx * gx + jy * gy > 0.0:
                nx = ax
                ny = ay
        cx = nx
        cy = ny
    return tx, ty, max_steps, False


# the one list of searches: FilterConfig.mode_search takes its type from here
ModeSearch = Literal["capped", "converged"]
MODE_SEARCHES: tuple[str, ...] = get_args(ModeSearch)


def dominant_mode(
    poses: np.ndarray,
    w: np.ndarray,
    radius: float = 0.5,
    cell: float = 0.25,
    sincos: tuple[np.ndarray, np.ndarray] | None = None,
    search: ModeSearch = "converged",
) -> tuple[np.ndarray, np.ndarray, float]:
    """(mean, cov, weight) of the heaviest cluster of a weighted particle cloud.

    The x–y plane is binned (``cell`` m, coarser if the cloud is wide); from the heaviest bin's
    weighted centroid a mean shift with a flat kernel of ``radius`` (tapered to 0 at 1.5×,
    :func:`_taper1`) runs to convergence, and the mode is the particles under the kernel,
    weighted by it.  A cloud with one mode gives its mean; one split in two gives the heavier
    part, not the empty middle.

    ``search``: ``"converged"`` runs to the fixed point (:func:`_mean_shift_converged`), so the
    result depends on the start bin only through which basin it lies in; ``"capped"`` stops
    after 50 steps (:func:`_mean_shift`, the search before 2026-12-25).
    """
    p = np.ascontiguousarray(poses, dtype=np.float64)
    ww = np.ascontiguousarray(w, dtype=np.float64)
    sin, cos = _sincos(p[:, 2]) if sincos is None else sincos
    x, y = p[:, 0], p[:, 1]
    x0, x1, y0, y1 = _bounds(x, y)
    c = max(cell, (x1 - x0) / MODE_MAX_BINS, (y1 - y0) / MODE_MAX_BINS, 1e-9)
    nx = int((x1 - x0) / c) + 1
    ny = int((y1 - y0) / c) + 1
    r = max(radius, c)
    cx, cy = _heaviest_bin_centroid(x, y, ww, x0, y0, c, nx, ny)
    if search == "capped":
        cx, cy = _mean_shift(x, y, ww, cx, cy, r)
    elif search == "converged":
        cx, cy, _steps, _ok = _mean_shift_converged(x, y, ww, cx, cy, r)
    else:
        raise ValueError(f"mode search must be one of {MODE_SEARCHES}, not {search!r}")
    kw = _kernel_weights(x, y, ww, cx, cy, float(r))
    ws = float(kw.sum())  # numpy's pairwise sum, as before: the mode's weight to the last bit
    if ws <= 0.0:
        return _stats(p, sin, cos, ww) + (1.0,)
    mean, cov = _stats(p, sin, cos, kw / ws)
    return mean, cov, ws


@njit(cache=True, inline="always")
def _widen(v, lo, hi):
    """(lo, hi) widened to ``v``; a NaN, once seen, stays (numpy's min and max propagate it)."""
    if v != v or lo != lo:
        return math.nan, math.nan
    if v < lo:
        return v, hi
    if v > hi:
        return lo, v
    return lo, hi


@njit(cache=True)
def _bounds(x, y):
    """(min x, max x, min y, max y) in one pass (four numpy reductions cost more than the
    pass, at an estimate after every motion).  A NaN makes its axis NaN, and an empty cloud
    raises, as numpy's would."""
    if x.shape[0] == 0:
        raise ValueError("an estimate of no particles")
    x0 = x1 = x[0]
    y0 = y1 = y[0]
    for i in range(1, x.shape[0]):
        x0, x1 = _widen(x[i], x0, x1)
        y0, y1 = _widen(y[i], y0, y1)
    return x0, x1, y0, y1


@njit(cache=True)
def _kernel_weights(x, y, w, cx, cy, r):
    """``w`` times the mode kernel (:func:`_taper1`) at each particle's distance from
    (cx, cy): the product numpy formed from four temporaries, element for element."""
    out = np.empty_like(w)
    for i in range(x.shape[0]):
        dx = x[i] - cx
        dy = y[i] - cy
        out[i] = w[i] * _taper1(dx * dx + dy * dy, r)
    return out


@njit(cache=True)
def _heaviest_bin_centroid(x, y, w, x0, y0, c, nx, ny):
    """The weighted centroid of the heaviest of the nx × ny bins of side ``c`` from (x0, y0):
    the mean shift's start.  Ties go to the lowest bin index, as ``np.argmax`` would."""
    n = x.shape[0]
    mass = np.zeros(nx * ny)
    cell = np.empty(n, dtype=np.int64)
    for i in range(n):
        # clamped both ways: a non-finite coordinate must not index outside ``mass``
        ix = max(0, min(int((x[i] - x0) / c), nx - 1))
        iy = max(0, min(int((y[i] - y0) / c), ny - 1))
        k = iy * nx + ix
        cell[i] = k
        mass[k] += w[i]
    best = int(np.argmax(mass))
    w0 = 0.0
    sx = 0.0
    sy = 0.0
    m = 0
    ux = 0.0
    uy = 0.0
    for i in range(n):
        if cell[i] == best:
            w0 += w[i]
            sx += w[i] * x[i]
            sy += w[i] * y[i]
            m += 1
            ux += x[i]
            uy += y[i]
    if w0 > 0.0:
        return sx / w0, sy / w0
    return ux / max(m, 1), uy / max(m, 1)  # no weight at all: the bin's plain centroid


def make_estimate(
    poses,
    w,
    ess,
    timing,
    use_mode: bool = False,
    mode_radius: float = 0.5,
    lost_mode_weight: float = 0.6,
    lost_spread_m: float = 1.0,
    mode_search: ModeSearch = "converged",
) -> Estimate:
    p = np.ascontiguousarray(poses, dtype=np.float64)
    ww = np.ascontiguousarray(w, dtype=np.float64)
    sincos = _sincos(p[:, 2])
    cloud_mean, cloud_cov = _stats(p, *sincos, ww)
    mode_mean, mode_cov, mode_w = dominant_mode(
        p, ww, mode_radius, sincos=sincos, search=mode_search
    )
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
