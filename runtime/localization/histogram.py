"""Exact histogram Bayes filter over an (x, y, θ) grid: the reference posterior.

States: the cells of a state grid × ``hist_n_theta`` heading bins, each state standing for its
cell centre and bin centre.  The state grid is the site's map, or a coarser grid of
``hist_cell_m`` (a multiple k of the map's cell: k × k map cells per state cell), and only some
of its cells may carry states:

* ``hist_states: all``: every cell (inside walls too, as the particle filter allows unless
  ``occupied_weight`` < 1);
* ``hist_states: free``: cells holding at least one free map cell.  Mass that the motion would
  carry into any other cell is dropped, i.e. the belief is conditioned at every predict on
  the robot being in free space (a map prior the particle filter applies only at updates,
  with ``occupied_weight: 0``).  On the ECS site this keeps 22 % of the cells;
* ``hist_band_m``: in addition, only cells whose centre lies within that distance of the route
  polyline (``site.waypoints``).  The posterior is then conditioned on the robot being in the
  band: exact only while the robot really is, and a belief that leaves it is dropped (the
  filter warns when nothing is left and keeps its prior).

The number of states is capped by ``hist_max_states`` before anything is allocated.  The
belief is one float per state (active cell × heading bin); cell centres are kept per cell and
the (x, y, θ) of a state are built only for the states of non-zero probability when a model or
the estimate needs them: about 16 bytes a state at the peak of a predict, up to about 100 in
an update whose support is every state (a ``uniform`` start).

Heading bins rotate with the odometry: bin k is centred on ``phase + k Δθ``, a reset to a
Gaussian centres bin 0 on the start heading and a turn of d_ang adds d_ang to ``phase``.  The
grid of headings is a valid discretization whatever its phase, so the turn itself is exact;
only the turn's noise moves mass between bins.  (Shifting mass by a fractional number of bins
instead would add up to (Δθ/2)² of heading variance per turn: 5° σ at 36 bins, more than the
gyro's turn noise, and on the ECS sample it put the posterior mean 0.14 m from a 200 000-particle
filter with the same model; with rotating bins it is 0.04 m.)

Predict: the motion model of :mod:`.motion` integrated by Gauss–Hermite quadrature over each
noise variable (``hist_quadrature`` nodes; 3 for the two drift variables).  Each node's mass is
split bilinearly over the 4 cells around its destination and linearly over the 2 nearest
heading bins; mass carried off the state set is dropped and the belief renormalized.  The
displacement of a node depends only on the heading bin, so for each bin the (cell offset,
destination bin, weight) triples of all nodes are merged once per predict into a table, and a
numba kernel scatters each state's mass through its bin's table (the dense version shifted and
added the whole grid once per node and corner).  States of probability zero are skipped, which
is exact; states under ``hist_prune`` (1e-30 by default) are set to zero after each step, which
keeps the support compact (a few ten thousand states on the ECS sample) and the arithmetic
clear of denormals, and loses at most ``n_states × hist_prune`` of the mass per step (3e-24 at
the cap; the running total is ``pruned_mass``).

Updates: the likelihoods of the filter's own models (``self.models``, as the particle filter's:
same rasters, FOV rule, bump model, geometric models), evaluated at the centres of the states of
non-zero probability.  ``hist_cell_noise`` (on by default) widens the geometric models
(``range-bearing``, ``bearing``, any model whose ``observation_params`` have ``marker_sigma_m``
and ``camera_yaw_sigma_deg``) by the spread of a pose uniform within its cell and heading bin:
``marker_sigma_m² += h²/12`` (h the cell size; the position error along and across the line of
sight, which the models already propagate into range and bearing) and
``camera_yaw_sigma_deg² += Δθ²/12`` (Δθ the bin width).  Without it a 10° bin against a
sub-degree bearing σ leaves the posterior on the few states that happen to fit best (on the
sample its spread fell to 0.3–0.6 of the particle filter's): the centre value is a poor stand-in
for the likelihood's integral over the state.  With it the update is the moment-matched
(Gaussian) approximation of that integral.  The sector model's rasters (map cells) and the bump
model (σ 0.08 m from the wall) vary little within a cell of 0.05–0.10 m and are not widened.
The map prior (``occupied_weight``) and a
``uniform`` start use each cell's free fraction, the exact integral of the prior over the cell.

What discretization error remains (so what "exact" means here): the posterior is exact for the
discretized model, and the discretized model differs from the continuous one by

* the cell and bin: a state is a point; the true pose is anywhere within h/2 and Δθ/2 of it
  (σ = h/√12, Δθ/√12: 1.4 cm and 2.9° for 0.05 m cells and 36 bins);
* numerical diffusion of the predict: the bilinear split adds up to (h/2)² per axis to the
  variance of each move, the linear split of the drift and turn noise up to about
  0.8 σ Δθ of heading variance (σ that noise's) per predict;
* the quadrature of the motion noise (exact for polynomial moments up to order 2n − 1);
* a Gaussian start evaluated at state centres (with a variance floor of 1e-4 cell², so that an
  exactly known pose is its nearest state).

Measured on ``recordings/sample/ecs-cd-s0.mcap`` as it was before its regeneration of
2026-12-24 night (30 s of run; now 35 s, with a correction leg) (370 × 460 cells of 0.05 m:
6.1 M states with every cell, over the cap; 1.32 M in free cells; ``python -m
runtime.localization.histogram_bench``, medians of 3 on the shared 2-core machine under load):

=================================  =======  ========  =========  ===========
config (36 bins unless said)        states   filter s  to truth   to PF 20 k
=================================  =======  ========  =========  ===========
``histogram`` (free, 0.05 m)        1.32 M     7.5     0.23 max   0.044 max
same, ``hist_cell_m: 0.1``          0.34 M     1.9     0.23       0.051
same, ``hist_n_theta: 72``          2.65 M     7.4     0.24       0.035
range-bearing model                 1.32 M     1.7     0.09       0.023
range-bearing, no cell noise        1.32 M     3.4     0.11       0.030
=================================  =======  ========  =========  ===========

("filter s": time in the filter's calls for the 30 s run, which varied by 2x between runs of
the benchmark on this machine; "to truth": largest error of the posterior mean over the run, m;
"to PF": its largest distance to the posterior mean of a 20 000-particle filter with the same
model, seed 1.)  The sector model's 0.23 m is the model's own error on this run (the particle
filter with that model is within 0.05 m of it), not the grid's.  The predict's scatter took
30 ms for a 1 m move where the dense shift-and-add took 2.3 s on the same 1.53 M-state belief
(0.10 m cells, every cell a state; x77, x109 in another run; results equal to 1e-16).
``robot-replay recordings/sample/ecs-cd-s0.mcap --filter histogram --filter range-bearing
--filter thesis`` took 36 s of wall time in all but 10.4 s of CPU (load 13 on the 2 cores),
21 s of the wall time in the histogram's first run (numba's cache, the rasters).
"""

from __future__ import annotations

import math
import time

import numpy as np
from numpy.polynomial.hermite_e import hermegauss

from placement.occupancy import OccupancyMap
from placement.problem import resample_map
from placement.site import Site
from plumbing.errors import InputError
from plumbing.kernel_cache import njit

from . import motion
from .config import FilterConfig
from .estimate import Estimate, UpdateInfo, make_estimate
from .fov import CameraFov
from .inputs import check_markers, check_odometry, check_pose, log, parse_detections
from .model_set import ModelSet
from .models.base import BumpObservation
from .models.registry import OBSERVATION_GROUP, model_class
from .sighting import Observation
from .visibility import wrap

CELL_NOISE_FIELDS = ("marker_sigma_m", "camera_yaw_sigma_deg")
BAND_WORK_MAX = 500_000_000  # cells x route segments for the band's distances (~ seconds)


def _nodes(n: int, sigma: float) -> tuple[np.ndarray, np.ndarray]:
    if sigma <= 0.0 or n == 1:
        return np.zeros(1), np.ones(1)
    x, w = hermegauss(n)
    return x * sigma, w / w.sum()


# --- the state grid ------------------------------------------------------------------------
def _cell_factor(occ: OccupancyMap, cell_m: float | None) -> int:
    if cell_m is None:
        return 1
    ratio = cell_m / occ.resolution
    k = int(round(ratio))
    if k < 1 or abs(ratio - k) > 1e-6 * ratio:
        raise InputError(
            "<filter config>",
            f"{cell_m} m is not a whole multiple of the map's {occ.resolution} m cells",
            "hist_cell_m",
        )
    return min(k, max(occ.shape))  # a factor larger than the map gives one cell, as resample_map


def _free_fraction(occ: OccupancyMap, k: int) -> np.ndarray:
    """Share of free map cells in each k × k block (map cells past the edge count as not free)."""
    rows, cols = occ.shape
    r0, c0 = np.arange(0, rows, k), np.arange(0, cols, k)
    counts = np.add.reduceat(np.add.reduceat(occ.free.astype(np.int32), r0, axis=0), c0, axis=1)
    return counts / float(k * k)


def _polyline_distance(x: np.ndarray, y: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """Distance of each point (x, y) to the polyline through ``pts`` (W, 2)."""
    best = np.hypot(x - pts[0, 0], y - pts[0, 1])
    for (ax, ay), (bx, by) in zip(pts[:-1], pts[1:]):
        dx, dy = bx - ax, by - ay
        l2 = dx * dx + dy * dy
        t = 0.0 if l2 == 0.0 else np.clip(((x - ax) * dx + (y - ay) * dy) / l2, 0.0, 1.0)
        np.minimum(best, np.hypot(x - (ax + t * dx), y - (ay + t * dy)), out=best)
    return best


def _cell_noise_params(cfg: FilterConfig, cell: float, dtheta: float) -> FilterConfig:
    """``cfg`` with the geometric model's noises widened by a state's extent (module doc)."""
    if not (cfg.hist_cell_noise and cfg.use_markers):
        return cfg
    cls = model_class(cfg.observation_model, OBSERVATION_GROUP, "observation_model")
    if not all(f in cls.Config.model_fields for f in CELL_NOISE_FIELDS):
        return cfg
    try:
        base = cls.Config.model_validate(cfg.observation_params or {})
    except Exception:  # noqa: BLE001 - ModelSet reports it with the field's name
        return cfg
    ms = math.hypot(base.marker_sigma_m, cell / math.sqrt(12.0))
    yaw = math.hypot(base.camera_yaw_sigma_deg, math.degrees(dtheta) / math.sqrt(12.0))
    bounds = {f: cls.Config.model_fields[f].metadata for f in CELL_NOISE_FIELDS}
    caps = {f: min((getattr(m, "le", math.inf) for m in bounds[f]), default=math.inf)
            for f in CELL_NOISE_FIELDS}  # fmt: skip
    params = dict(cfg.observation_params or {})
    params["marker_sigma_m"] = min(ms, caps["marker_sigma_m"])
    params["camera_yaw_sigma_deg"] = min(yaw, caps["camera_yaw_sigma_deg"])
    return cfg.model_copy(update={"observation_params": params})


# --- predict kernels -------------------------------------------------------------------------
def _move_table(thetas, xp, qp, xg, qg, d_lin, s_drift, cell, dtheta, k23):
    """Per heading bin, the merged (destination bin, row offset, column offset, weight) of
    every quadrature node's 4 cells × 2 bins; returned sorted by bin with start offsets."""
    nt = thetas.size
    ad = abs(d_lin)
    c = np.cos(thetas)[:, None, None, None]
    s = np.sin(thetas)[:, None, None, None]
    dist = (d_lin + xp)[None, :, None, None]
    g1 = xg[None, None, :, None]
    lat = ad * s_drift * (0.5 * g1 + k23 * xg[None, None, None, :])
    q = qp[None, :, None, None] * qg[None, None, :, None] * qg[None, None, None, :]
    shape = (nt, xp.size, xg.size, xg.size)
    fc = np.broadcast_to((dist * c - lat * s) / cell, shape)
    fr = np.broadcast_to((dist * s + lat * c) / cell, shape)
    ft = np.broadcast_to(np.arange(nt)[:, None, None, None] + s_drift * g1 / dtheta, shape)
    kt = np.broadcast_to(np.arange(nt)[:, None, None, None], shape)
    c0, r0, t0 = np.floor(fc), np.floor(fr), np.floor(ft)
    ac, ar, at = fc - c0, fr - r0, ft - t0
    keys, ws = [], []
    for dt_ in (0, 1):
        wt = (1.0 - at) if dt_ == 0 else at
        kd = (t0.astype(np.int64) + dt_) % nt
        for dr in (0, 1):
            wr = (1.0 - ar) if dr == 0 else ar
            for dc in (0, 1):
                wc = (1.0 - ac) if dc == 0 else ac
                w = (q * wt * wr * wc).ravel()
                rows = (r0.astype(np.int64) + dr).ravel()
                cols = (c0.astype(np.int64) + dc).ravel()
                keys.append(np.stack([kt.ravel(), kd.ravel(), rows, cols], axis=1)[w > 0.0])
                ws.append(w[w > 0.0])
    key = np.concatenate(keys)
    lo = key.min(axis=0)
    span = key.max(axis=0) - lo + 1
    if float(np.prod(span.astype(np.float64))) < 2.0**62:  # one integer per key: fast unique
        code = np.ravel_multi_index(tuple((key - lo).T), tuple(span))  # sorted by bin first
        uniq_code, inv = np.unique(code, return_inverse=True)
        uniq = np.column_stack(np.unravel_index(uniq_code, tuple(span))) + lo
    else:  # a move of absurd length (the mass leaves the map anyway)
        uniq, inv = np.unique(key, axis=0, return_inverse=True)
    w = np.bincount(inv.ravel(), weights=np.concatenate(ws), minlength=len(uniq))
    start = np.searchsorted(uniq[:, 0], np.arange(nt + 1)).astype(np.int64)
    return start, uniq[:, 1].copy(), uniq[:, 2].copy(), uniq[:, 3].copy(), w


@njit(cache=True)
def _scatter_kernel(p, out, cell_r, cell_c, cell_id, start, t_dest, t_dr, t_dc, t_w):
    """out[j, k'] += p[i, k] · w for each table entry of bin k; states of zero mass skipped."""
    n_cells, nt = p.shape
    rows, cols = cell_id.shape
    for i in range(n_cells):
        r = cell_r[i]
        c = cell_c[i]
        for kt in range(nt):
            m = p[i, kt]
            if m == 0.0:
                continue
            for e in range(start[kt], start[kt + 1]):
                rr = r + t_dr[e]
                cc = c + t_dc[e]
                if rr < 0 or rr >= rows or cc < 0 or cc >= cols:
                    continue
                j = cell_id[rr, cc]
                if j >= 0:
                    out[j, t_dest[e]] += m * t_w[e]


@njit(cache=True)
def _turn_kernel(p, out, shifts, weights):
    """out[i, k + shift] += p[i, k] · weight for each merged whole-bin shift (zeros skipped)."""
    n_cells, nt = p.shape
    for i in range(n_cells):
        for kt in range(nt):
            m = p[i, kt]
            if m == 0.0:
                continue
            for e in range(shifts.size):
                out[i, (kt + shifts[e]) % nt] += m * weights[e]


@njit(cache=True)
def _normalize_prune(p, total, thr):
    """p /= total in place, zeroing what falls under ``thr``; returns (mass pruned, Σ p²)."""
    inv = 1.0 / total
    pruned = 0.0
    sq = 0.0
    for i in range(p.size):
        v = p[i]
        if v == 0.0:
            continue
        v *= inv
        if v < thr:
            pruned += v
            v = 0.0
        p[i] = v
        sq += v * v
    return pruned, sq


@njit(cache=True)
def _support(p):
    """Indices of the states of non-zero probability (np.flatnonzero in one pass)."""
    out = np.empty(p.size, np.int64)
    n = 0
    for i in range(p.size):
        if p[i] != 0.0:
            out[n] = i
            n += 1
    return out[:n].copy()


@njit(cache=True)
def _gaussian_exponent(cell_x, cell_y, thetas, mu, a, out):
    """out = dᵀ A d per state, d = centre − μ with the heading wrapped; returns its minimum."""
    lo = np.inf
    nt = thetas.size
    for i in range(cell_x.size):
        d0 = cell_x[i] - mu[0]
        d1 = cell_y[i] - mu[1]
        for k in range(nt):
            d2 = thetas[k] - mu[2]
            d2 = (d2 + math.pi) % (2.0 * math.pi) - math.pi
            q = (a[0, 0] * d0 * d0 + a[1, 1] * d1 * d1 + a[2, 2] * d2 * d2
                 + 2.0 * (a[0, 1] * d0 * d1 + a[0, 2] * d0 * d2 + a[1, 2] * d1 * d2))  # fmt: skip
            out[i * nt + k] = q
            if q < lo:
                lo = q
    return lo


class HistogramFilter:
    """Grid Bayes filter with the particle filter's interface (``kind: histogram``)."""

    def __init__(self, cfg: FilterConfig, site: Site, markers, seed: int = 0):
        self.cfg = cfg
        self.site = site
        self.markers = check_markers(markers)
        self.rng = np.random.default_rng(seed)  # unused: the filter is deterministic
        occ = site.map
        self.nt = cfg.hist_n_theta
        k = _cell_factor(occ, cfg.hist_cell_m)
        self.grid = resample_map(occ, k * occ.resolution) if k > 1 else occ
        self.cell = self.grid.resolution
        free_frac = _free_fraction(occ, k)
        active = np.ones(free_frac.shape, bool) if cfg.hist_states == "all" else free_frac > 0.0
        rows, cols = free_frac.shape
        cx = occ.origin[0] + (np.arange(cols) + 0.5) * self.cell
        cy = occ.origin[1] + (np.arange(rows) + 0.5) * self.cell
        if cfg.hist_band_m is not None:
            wps = np.asarray(site.waypoints, dtype=np.float64).reshape(-1, 2)
            if len(wps) == 0:  # no route: the band is around the start
                wps = np.asarray(site.start[:2], dtype=np.float64).reshape(1, 2)
            rr, cc = np.nonzero(active)
            if rr.size * len(wps) > BAND_WORK_MAX:  # the distance costs cells x segments
                raise InputError(
                    "<filter config>",
                    f"a band around {len(wps)} waypoints over {rr.size} cells is over "
                    f"{BAND_WORK_MAX:.0e} distance evaluations; use coarser cells (hist_cell_m) "
                    "or free cells only (hist_states: free)",
                    "hist_band_m",
                )
            near = _polyline_distance(cx[cc], cy[rr], wps) <= cfg.hist_band_m
            active[rr[~near], cc[~near]] = False
        n_cells = int(active.sum())
        if n_cells == 0:
            field = "hist_band_m" if cfg.hist_band_m is not None else "hist_states"
            raise InputError("<filter config>", "no cell of the map carries a state", field)
        if n_cells * self.nt > cfg.hist_max_states:
            hints = ["coarser cells (hist_cell_m)", "fewer headings (hist_n_theta)"]
            if cfg.hist_states == "all":
                hints.append("free cells only (hist_states: free)")
            hints.append("a band around the route (hist_band_m)")
            raise InputError(
                "<filter config>",
                f"{n_cells} cells of {self.cell:g} m x {self.nt} headings = "
                f"{n_cells * self.nt} states exceeds {cfg.hist_max_states}; use "
                + ", ".join(hints[:-1])
                + " or "
                + hints[-1],
                "hist_max_states",
            )
        self.cell_r, self.cell_c = (a.astype(np.int64) for a in np.nonzero(active))
        self.cell_id = np.full(active.shape, -1, np.int64)
        self.cell_id[self.cell_r, self.cell_c] = np.arange(n_cells)
        self.cell_free = free_frac[self.cell_r, self.cell_c]
        self.dtheta = 2.0 * math.pi / self.nt
        self.phase = -math.pi + 0.5 * self.dtheta  # heading of bin 0; turns rotate the bins
        self.cell_x = cx[self.cell_c]
        self.cell_y = cy[self.cell_r]
        self.shape = (n_cells, self.nt)
        self.id_index = {m.id: j for j, m in enumerate(self.markers)}
        model_cfg = _cell_noise_params(cfg, self.cell, self.dtheta)
        self.models = ModelSet(model_cfg, site, self.markers, self.id_index)
        self.timing: dict[str, float] = {}
        self.pruned_mass = 0.0
        self.reset()

    @property
    def n(self) -> int:
        return self.p.size

    @property
    def thetas(self) -> np.ndarray:
        """Heading of each bin's centre (bin k: ``phase + k Δθ``, wrapped)."""
        return wrap(self.phase + np.arange(self.nt) * self.dtheta)

    def centres(self, states: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(x, y, θ) of the given flat states, and cos, sin of θ."""
        cell, k = np.divmod(states, self.nt)
        th = self.thetas
        poses = np.column_stack([self.cell_x[cell], self.cell_y[cell], th[k]])
        return poses, np.column_stack([np.cos(th)[k], np.sin(th)[k]])

    def state_index(self, poses: np.ndarray) -> np.ndarray:
        """Flat state index of each (x, y, θ) pose (−1 where no state: off the map or sparse)."""
        poses = np.asarray(poses, dtype=np.float64).reshape(-1, 3)
        row, col = self.grid.world_to_cell(poses[:, 0], poses[:, 1])
        ok = self.grid.in_bounds(row, col)
        cell = np.where(ok, self.cell_id[np.where(ok, row, 0), np.where(ok, col, 0)], -1)
        k = np.floor(wrap(poses[:, 2] - self.phase) / self.dtheta + 0.5).astype(np.int64) % self.nt
        return np.where(cell >= 0, cell * self.nt + k, -1)

    def _uniform(self) -> np.ndarray:
        p = np.repeat(self.cell_free, self.nt)
        return p / p.sum() if p.sum() > 0.0 else np.full(p.size, 1.0 / p.size)

    def reset(self, pose=None, cov=None) -> None:
        if self.cfg.start == "uniform":
            p = self._uniform()
        else:
            mu, c = check_pose(self.site.start if pose is None else pose, cov, self.cfg.start_sigma)
            # a tiny floor on the variances turns an exactly known pose into its nearest state
            h = self.cell
            c = c + np.diag([1e-4 * h * h, 1e-4 * h * h, 1e-4 * self.dtheta**2])
            a = np.linalg.inv(c)
            a = 0.5 * (a + a.T)
            self.phase = float(mu[2])  # a bin centred on the start heading
            p = np.empty(self.cell_x.size * self.nt)
            q_min = _gaussian_exponent(self.cell_x, self.cell_y, self.thetas, mu, a, p)
            p = np.exp(-0.5 * (p - q_min), out=p)
        self.p = p
        self._normalize(float(p.sum()))

    def _normalize(self, total: float) -> float:
        """Divide the belief by ``total`` and prune it (module doc); returns Σ p²."""
        pruned, sq = _normalize_prune(self.p, total, self.cfg.hist_prune)
        self.pruned_mass += pruned
        self._ess = 1.0 / sq
        return sq

    # --- predict -----------------------------------------------------------------------------
    def predict(self, d_lin, d_ang, angle_source: str = "gyro", noise_scale: float = 1.0) -> None:
        d_lin, d_ang, noise_scale = check_odometry(d_lin, d_ang, noise_scale)
        scale = motion.angle_scale_for(self.cfg, angle_source, 1.0)
        t0 = time.perf_counter()
        s_ang, s_lin, s_drift = motion.noise_sigmas(self.cfg, d_lin, d_ang, scale)
        k = math.sqrt(noise_scale)
        b = self.p.reshape(self.shape)
        if self.cfg.motion_order == "turn-move":
            b = self._move(self._turn(b, d_ang, s_ang * k), d_lin, s_lin * k, s_drift * k)
        else:
            b = self._turn(self._move(b, d_lin, s_lin * k, s_drift * k), d_ang, s_ang * k)
        total = float(b.sum())
        if total <= 0.0:
            log.warning("localization: histogram belief left the state set; keeping the prior")
        else:
            self.p = b.reshape(-1)
            self._normalize(total)
        self.timing["predict"] = (time.perf_counter() - t0) * 1e3

    def _turn(self, b: np.ndarray, d_ang: float, sigma: float) -> np.ndarray:
        # the turn itself rotates the bins (exact, no diffusion); only its noise moves mass
        self.phase = float(wrap(self.phase + d_ang))
        shifts: dict[int, float] = {}  # whole-bin shift -> weight, merged over the nodes
        for x, q in zip(*_nodes(self.cfg.hist_quadrature, sigma)):
            f = x / self.dtheta
            lo = math.floor(f)
            fr = f - lo
            shifts[lo] = shifts.get(lo, 0.0) + q * (1.0 - fr)
            if fr > 0.0:
                shifts[lo + 1] = shifts.get(lo + 1, 0.0) + q * fr
        if len(shifts) == 1 and 0 in shifts:
            return b
        out = np.zeros_like(b)
        keys = np.array(list(shifts), dtype=np.int64) % self.nt
        _turn_kernel(b, out, keys, np.array(list(shifts.values())))
        return out

    def _move(self, b: np.ndarray, d_lin: float, s_lin: float, s_drift: float) -> np.ndarray:
        if d_lin == 0.0 and s_lin == 0.0 and s_drift == 0.0:
            return b
        nq = self.cfg.hist_quadrature
        xp, qp = _nodes(nq, s_lin)
        xg, qg = _nodes(min(nq, 3), 1.0 if s_drift > 0.0 else 0.0)
        table = _move_table(
            self.thetas, xp, qp, xg, qg, d_lin, s_drift, self.cell, self.dtheta,
            motion.INV_2SQRT3,
        )  # fmt: skip
        out = np.zeros_like(b)
        _scatter_kernel(b, out, self.cell_r, self.cell_c, self.cell_id, *table)
        return out

    # --- updates -----------------------------------------------------------------------------
    def update(self, observation) -> UpdateInfo:
        """Weight every state by one observation, with the same models as the particle filter
        (the likelihood of a state is the model's at the state's centre)."""
        t0 = time.perf_counter()
        bump = isinstance(observation, BumpObservation)
        model = self.models.bump if bump else self.models.markers
        info = UpdateInfo("bump" if bump else "markers", n_particles=self.n)
        if not bump:
            ids = observation.ids
            info.n_detected = len([i for i in ids if i in self.id_index])
            info.unknown_ids = sorted({i for i in ids if i not in self.id_index})
        if model is None:
            return info
        sup = _support(self.p)  # states of zero probability stay zero: skip them
        poses, cs = self.centres(sup)
        lik = model.likelihood(poses, observation, cs)
        if lik is None:
            return info
        return self._apply(info, np.asarray(lik, dtype=np.float64), sup, t0)

    def update_markers(self, detected_ids, fov: CameraFov | None = None) -> UpdateInfo:
        parse_detections(detected_ids, self.id_index)  # refuses non-integer IDs
        ids = tuple(sorted({int(i) for i in (detected_ids or ())}))
        return self.update(Observation(ids_only=ids, fov_value=fov or CameraFov.omnidirectional()))

    def update_bump(self, left: bool, right: bool) -> UpdateInfo:
        return self.update(BumpObservation(bool(left), bool(right)))

    def _apply(self, info: UpdateInfo, lik: np.ndarray, sup: np.ndarray, t0: float) -> UpdateInfo:
        if self.cfg.occupied_weight < 1.0:  # the map prior, integrated over each cell
            f = self.cell_free[sup // self.nt]
            lik = lik * (f + (1.0 - f) * self.cfg.occupied_weight)
        prior = self.p[sup]
        info.mean_likelihood = float(np.dot(prior, lik))
        post = prior * lik
        total = float(post.sum())
        if not (total > 0.0 and math.isfinite(total)):
            info.zero_weights = self.cfg.on_zero_weights
            if self.cfg.on_zero_weights == "keep":
                log.warning("localization: all histogram states impossible; prior kept")
            else:
                log.warning("localization: all histogram states impossible; uniform restart")
                self.p = self._uniform()
                self._ess = 1.0 / float(np.dot(self.p, self.p))
        else:
            self.p[sup] = post
            self._normalize(total)
        info.ess = self._ess
        self.timing["update"] = (time.perf_counter() - t0) * 1e3
        info.timing = {"update": self.timing["update"]}
        return info

    def estimate(self) -> Estimate:
        """Summary over the states of non-zero probability (``particles``: their centres)."""
        t0 = time.perf_counter()
        c = self.cfg
        sup = _support(self.p)
        est = make_estimate(
            self.centres(sup)[0], self.p[sup], self._ess, self.timing, c.estimate == "mode",
            c.mode_radius_m, c.lost_mode_weight, c.lost_spread_m, c.mode_search,
        )  # fmt: skip
        est.timing["estimate"] = (time.perf_counter() - t0) * 1e3
        return est
