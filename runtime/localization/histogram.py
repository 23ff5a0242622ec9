"""Exact histogram Bayes filter over an (x, y, θ) grid: the reference posterior for tests.

States: every map cell × ``hist_n_theta`` heading bins (cell centres, bin centres). Exact up to
the discretization:

* predict: the motion model of :mod:`.motion` integrated by Gauss–Hermite quadrature over each
  noise variable (``hist_quadrature`` nodes; 3 for the two drift variables), each node's mass
  split bilinearly over the 4 cells around its destination and linearly over the 2 nearest
  heading bins (mass carried off the map is dropped and the belief renormalized);
* updates: the very same likelihoods as the particle filter (same rasters, same FOV rule,
  same bump model), evaluated at the state centres.

Only for small maps: the number of states is bounded by ``hist_max_states``.
"""

from __future__ import annotations

import math
import time

import numpy as np
from numba import njit
from numpy.polynomial.hermite_e import hermegauss

from codec.errors import InputError
from placement.site import Site

from . import motion
from .config import FilterConfig
from .estimate import Estimate, UpdateInfo, make_estimate
from .fov import CameraFov
from .inputs import check_markers, check_odometry, check_pose, log, parse_detections
from .model_set import ModelSet
from .models.base import BumpObservation
from .sighting import Observation
from .visibility import wrap


def _nodes(n: int, sigma: float) -> tuple[np.ndarray, np.ndarray]:
    if sigma <= 0.0 or n == 1:
        return np.zeros(1), np.ones(1)
    x, w = hermegauss(n)
    return x * sigma, w / w.sum()


@njit(cache=True)
def _move_kernel(b, out, thetas, xp, qp, xg, qg, d_lin, s_drift, res, dtheta, k23):
    """Straight-move step: each node's mass split over 4 cells × 2 heading bins."""
    nt, rows, cols = b.shape
    ad = abs(d_lin)
    for kt in range(nt):
        c = math.cos(thetas[kt])
        s = math.sin(thetas[kt])
        for ip in range(xp.shape[0]):
            dist = d_lin + xp[ip]
            for i1 in range(xg.shape[0]):
                g1 = xg[i1]
                for i2 in range(xg.shape[0]):
                    q = qp[ip] * qg[i1] * qg[i2]
                    lat = ad * s_drift * (0.5 * g1 + k23 * xg[i2])
                    fc = (dist * c - lat * s) / res
                    fr = (dist * s + lat * c) / res
                    ft = kt + s_drift * g1 / dtheta
                    c0 = int(math.floor(fc))
                    r0 = int(math.floor(fr))
                    t0 = int(math.floor(ft))
                    ac = fc - c0
                    ar = fr - r0
                    at = ft - t0
                    for dt_ in range(2):
                        wt = (1.0 - at) if dt_ == 0 else at
                        if wt == 0.0:
                            continue
                        kd = (t0 + dt_) % nt
                        for dr in range(2):
                            wr = (1.0 - ar) if dr == 0 else ar
                            for dc in range(2):
                                wc = (1.0 - ac) if dc == 0 else ac
                                wgt = q * wt * wr * wc
                                if wgt == 0.0:
                                    continue
                                sr = r0 + dr
                                sc = c0 + dc
                                for r in range(max(0, -sr), min(rows, rows - sr)):
                                    for cc in range(max(0, -sc), min(cols, cols - sc)):
                                        out[kd, r + sr, cc + sc] += wgt * b[kt, r, cc]


class HistogramFilter:
    """Grid Bayes filter with the particle filter's interface (``kind: histogram``)."""

    def __init__(self, cfg: FilterConfig, site: Site, markers, seed: int = 0):
        self.cfg = cfg
        self.site = site
        self.markers = check_markers(markers)
        self.rng = np.random.default_rng(seed)  # unused: the filter is deterministic
        occ = site.map
        rows, cols = occ.shape
        self.nt = cfg.hist_n_theta
        if rows * cols * self.nt > cfg.hist_max_states:
            raise InputError(
                "<filter config>",
                f"map of {rows}x{cols} cells x {self.nt} headings exceeds "
                f"{cfg.hist_max_states} states; use a smaller map",
                "hist_max_states",
            )
        self.id_index = {m.id: j for j, m in enumerate(self.markers)}
        self.models = ModelSet(cfg, site, self.markers, self.id_index)
        self.dtheta = 2.0 * math.pi / self.nt
        self.thetas = -math.pi + (np.arange(self.nt) + 0.5) * self.dtheta
        cx = occ.origin[0] + (np.arange(cols) + 0.5) * occ.resolution
        cy = occ.origin[1] + (np.arange(rows) + 0.5) * occ.resolution
        T, Y, X = np.meshgrid(self.thetas, cy, cx, indexing="ij")
        self.poses = np.column_stack([X.ravel(), Y.ravel(), T.ravel()])
        self.cs = np.column_stack([np.cos(self.poses[:, 2]), np.sin(self.poses[:, 2])])
        self.shape = (self.nt, rows, cols)
        self.free = np.broadcast_to(occ.free[None], self.shape).ravel()
        self.timing: dict[str, float] = {}
        self.reset()

    @property
    def n(self) -> int:
        return self.p.size

    def state_index(self, poses: np.ndarray) -> np.ndarray:
        """Flat state index of each (x, y, θ) pose (−1 off the map)."""
        occ = self.site.map
        row, col = occ.world_to_cell(poses[:, 0], poses[:, 1])
        k = np.floor((wrap(poses[:, 2]) + math.pi) / self.dtheta).astype(np.int64) % self.nt
        ok = occ.in_bounds(row, col)
        idx = (k * self.shape[1] + row) * self.shape[2] + col
        return np.where(ok, idx, -1)

    def reset(self, pose=None, cov=None) -> None:
        if self.cfg.start == "uniform":
            p = self.free.astype(np.float64)
        else:
            mu, c = check_pose(self.site.start if pose is None else pose, cov, self.cfg.start_sigma)
            d = self.poses - mu
            d[:, 2] = wrap(d[:, 2])
            # a tiny floor on the variances turns an exactly known pose into its nearest state
            res = self.site.map.resolution
            c = c + np.diag([1e-4 * res * res, 1e-4 * res * res, 1e-4 * self.dtheta**2])
            q = np.einsum("ni,ij,nj->n", d, np.linalg.inv(c), d)
            p = np.exp(-0.5 * (q - q.min()))
        self.p = p / p.sum()
        self._ess = 1.0 / float(np.dot(self.p, self.p))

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
        total = b.sum()
        if total <= 0.0:
            log.warning("localization: histogram belief left the map; keeping the prior")
        else:
            self.p = (b / total).ravel()
        self.timing["predict"] = (time.perf_counter() - t0) * 1e3

    def _turn(self, b: np.ndarray, d_ang: float, sigma: float) -> np.ndarray:
        out = np.zeros_like(b)
        for x, q in zip(*_nodes(self.cfg.hist_quadrature, sigma)):
            f = (d_ang + x) / self.dtheta
            lo = math.floor(f)
            fr = f - lo
            out += q * (1.0 - fr) * np.roll(b, lo, axis=0)
            if fr > 0.0:
                out += q * fr * np.roll(b, lo + 1, axis=0)
        return out

    def _move(self, b: np.ndarray, d_lin: float, s_lin: float, s_drift: float) -> np.ndarray:
        out = np.zeros_like(b)
        nq = self.cfg.hist_quadrature
        xp, qp = _nodes(nq, s_lin)
        xg, qg = _nodes(min(nq, 3), 1.0 if s_drift > 0.0 else 0.0)
        _move_kernel(
            b, out, self.thetas, xp, qp, xg, qg, d_lin, s_drift, self.site.map.resolution,
            self.dtheta, motion.INV_2SQRT3,
        )  # fmt: skip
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
        lik = None if model is None else model.likelihood(self.poses, observation, self.cs)
        if lik is None:
            return info
        return self._apply(info, lik, t0)

    def update_markers(self, detected_ids, fov: CameraFov | None = None) -> UpdateInfo:
        parse_detections(detected_ids, self.id_index)  # refuses non-integer IDs
        ids = tuple(sorted({int(i) for i in (detected_ids or ())}))
        return self.update(Observation(ids_only=ids, fov_value=fov or CameraFov.omnidirectional()))

    def update_bump(self, left: bool, right: bool) -> UpdateInfo:
        return self.update(BumpObservation(bool(left), bool(right)))

    def _apply(self, info: UpdateInfo, lik: np.ndarray, t0: float) -> UpdateInfo:
        if self.cfg.occupied_weight < 1.0:
            lik = lik * np.where(self.free, 1.0, self.cfg.occupied_weight)
        info.mean_likelihood = float(np.dot(self.p, lik))
        post = self.p * lik
        total = float(post.sum())
        if not (total > 0.0 and math.isfinite(total)):
            info.zero_weights = self.cfg.on_zero_weights
            if self.cfg.on_zero_weights == "keep":
                log.warning("localization: all histogram states impossible; prior kept")
            else:
                log.warning("localization: all histogram states impossible; uniform restart")
                f = self.free.astype(np.float64)
                self.p = f / f.sum()
        else:
            self.p = post / total
        self._ess = 1.0 / float(np.dot(self.p, self.p))
        info.ess = self._ess
        self.timing["update"] = (time.perf_counter() - t0) * 1e3
        info.timing = {"update": self.timing["update"]}
        return info

    def estimate(self) -> Estimate:
        t0 = time.perf_counter()
        c = self.cfg
        est = make_estimate(
            self.poses.copy(), self.p.copy(), self._ess, self.timing, c.estimate == "mode",
            c.mode_radius_m, c.lost_mode_weight, c.lost_spread_m,
        )  # fmt: skip
        est.timing["estimate"] = (time.perf_counter() - t0) * 1e3
        return est
