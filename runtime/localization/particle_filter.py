"""The particle filter of thesis §3.1 (Algorithm 2) and its particle-based alternatives.

One step is predict (eq. 3.3) → weight (eq. 3.9 per marker, or the bump model) → normalize →
resample (Algorithm 1 by default, after every update, weights reset to 1/N). Options: other
resamplers, resampling only when ESS < threshold·N, KLD-adaptive N, augmented-MCL recovery
(random particles when the short-term likelihood average falls below the long-term one), and
no updates at all (dead reckoning).

All weights zero (every particle impossible, e.g. with a zero entry in the observation table):
``on_zero_weights: keep`` drops that update and keeps the prior; ``reinit`` restarts uniformly
over free space. Either way it is logged and reported in ``UpdateInfo.zero_weights``; the pose
is never NaN.
"""

from __future__ import annotations

import math
import time

import numpy as np

from placement.site import Site

from . import motion, resample
from .config import FilterConfig
from .estimate import Estimate, UpdateInfo, make_estimate
from .fov import CameraFov, fov_arrays
from .inputs import check_markers, check_odometry, check_pose, log, parse_detections
from .kld import KldSampler
from .model_set import ModelSet
from .models.base import BumpObservation
from .sampling import FreeSpaceSampler, gaussian_poses
from .sighting import Observation

__all__ = ["ParticleFilter", "fov_arrays"]


def _ms(t0: float) -> float:
    return (time.perf_counter() - t0) * 1e3


class ParticleFilter:
    """Monte Carlo localization over a site's map and markers (see the module docstring)."""

    def __init__(self, cfg: FilterConfig, site: Site, markers, seed: int = 0):
        self.cfg = cfg
        self.site = site
        self.markers = check_markers(markers)
        # SFC64: ~20% faster normal draws than the default PCG64, and statistically sound
        self.rng = np.random.Generator(np.random.SFC64(seed))
        self.id_index = {m.id: j for j, m in enumerate(self.markers)}
        occ = site.map
        # the motion, marker and bump models, by name from the registry (models/registry.py)
        self.models = ModelSet(cfg, site, self.markers, self.id_index)
        self.free_sampler = FreeSpaceSampler(occ)
        self.kld = None
        if cfg.kld:
            ox, oy = occ.origin
            bounds = (ox, oy, ox + occ.width_m, oy + occ.height_m)
            self.kld = KldSampler(
                bounds,
                cfg.kld_bin_xy,
                math.radians(cfg.kld_bin_theta_deg),
                cfg.kld_epsilon,
                cfg.kld_delta,
                cfg.kld_n_min,
                cfg.kld_n_max,
            )
        self._free_u8 = occ.free.astype(np.uint8) if cfg.occupied_weight < 1.0 else None
        # augmented MCL's long- and short-term averages of the log fit (None: no update yet)
        self.log_w_slow: float | None = None
        self.log_w_fast: float | None = None
        self._fit = 1.0
        self.timing: dict[str, float] = {}
        self.reset()

    # --- state -----------------------------------------------------------------------------
    @property
    def n(self) -> int:
        return self.parts.shape[0]

    @property
    def particles(self) -> np.ndarray:
        return self.parts

    @property
    def weights(self) -> np.ndarray:
        return self.w

    def reset(self, pose=None, cov=None) -> None:
        """Start again: Gaussian around ``pose`` (default: the site's start), or uniform."""
        n = self.cfg.n_particles
        if self.cfg.start == "uniform":
            self.parts = self.free_sampler.sample(n, self.rng)
        else:
            p, c = check_pose(self.site.start if pose is None else pose, cov, self.cfg.start_sigma)
            self.parts = gaussian_poses(p, c, n, self.rng)
        self.cs = motion.heading_cs(self.parts)
        self.w = np.full(n, 1.0 / n)
        self._ess = float(n)
        self.log_w_slow = self.log_w_fast = None

    # --- predict ---------------------------------------------------------------------------
    def predict(
        self, d_lin: float, d_ang: float, angle_source: str = "gyro", noise_scale: float = 1.0
    ) -> None:
        """Move every particle by an odometry increment (m, rad) since the last predict."""
        d_lin, d_ang, noise_scale = check_odometry(d_lin, d_ang, noise_scale)
        if angle_source not in ("gyro", "create"):
            raise ValueError(f"angle_source must be 'gyro' or 'create', got {angle_source!r}")
        t0 = time.perf_counter()
        self.models.motion.sample(
            self.parts, self.cs, d_lin, d_ang, self.rng, angle_source, noise_scale
        )
        self.timing["predict"] = _ms(t0)

    # --- updates ---------------------------------------------------------------------------
    def update(self, observation: Observation | BumpObservation) -> UpdateInfo:
        """Weight by one observation: a snapshot's sightings, or a bump (models/base.py)."""
        t0 = time.perf_counter()
        bump = isinstance(observation, BumpObservation)
        model = self.models.bump if bump else self.models.markers
        info = UpdateInfo("bump" if bump else "markers", n_particles=self.n)
        lik = None
        if model is not None:
            lik = model.likelihood(self.parts, observation, self.cs)
            li = model.last_info
            info.n_detected = li.used if not bump else 0
            info.unknown_ids = list(li.unknown_ids)
            info.refused = li.refused
        if not bump:
            ids = observation.ids
            info.n_detected = len([i for i in ids if i in self.id_index])
            info.unknown_ids = sorted({i for i in ids if i not in self.id_index})
        if lik is None:  # no evidence for this model: the weights stay as they are
            info.timing = {"update": _ms(t0)}
            return info
        w_prev = self.w.copy()
        mean_lik = float(np.dot(w_prev, lik) / w_prev.sum())
        if self.cfg.recovery:  # what augmented MCL's averages follow (models/base.py)
            self._fit = model.fit(w_prev, lik, observation, self.parts, self.cs)
        self.w *= lik
        return self._finish(info, w_prev, mean_lik, t0)

    def update_markers(self, detected_ids, fov: CameraFov | None = None) -> UpdateInfo:
        """Weight by the IDs of one snapshot (no corners): z=1 for detected IDs, z=0 per the
        rule.  Only the ``sector`` model has evidence in IDs alone; see :meth:`update`."""
        parse_detections(detected_ids, self.id_index)  # refuses non-integer IDs
        ids = tuple(sorted({int(i) for i in (detected_ids or ())}))
        return self.update(Observation(ids_only=ids, fov_value=fov or CameraFov.omnidirectional()))

    def update_bump(self, left: bool, right: bool) -> UpdateInfo:
        """Weight by a bump of the left and/or right front bumper (no-op if neither)."""
        return self.update(BumpObservation(bool(left), bool(right)))

    def _finish(self, info: UpdateInfo, w_prev: np.ndarray, mean_lik: float, t0) -> UpdateInfo:
        cfg = self.cfg
        if self._free_u8 is not None:
            self.w *= self._map_prior()
        info.mean_likelihood = mean_lik
        total = float(self.w.sum())
        if not (total > 0.0 and math.isfinite(total)):
            info.zero_weights = cfg.on_zero_weights
            if cfg.on_zero_weights == "keep":
                log.warning("localization: all particle weights zero; update dropped, prior kept")
                self.w = w_prev
            else:
                log.warning("localization: all particle weights zero; re-initializing uniformly")
                self.parts = self.free_sampler.sample(cfg.n_particles, self.rng)
                self.cs = motion.heading_cs(self.parts)
                self.w = np.full(cfg.n_particles, 1.0 / cfg.n_particles)
            self._ess = resample.ess(self.w)
            info.ess = self._ess
            info.n_particles = self.n
            self.timing["update"] = _ms(t0)
            info.timing = {"update": self.timing["update"]}
            return info
        self.w /= total
        self._ess = resample.ess(self.w)
        info.ess = self._ess
        if cfg.recovery:
            # the averages follow the model's fit (about 1 while tracking), not the raw
            # likelihood, whose scale changes with how many markers a snapshot holds; and
            # its logarithm, so that the routine dips of a model that misjudges visibility
            # (a factor 0.18 per misjudged marker, on most snapshots) do not read as a drop
            lf = None if self._fit is None else math.log(max(self._fit, 1e-300))
            if lf is None:
                pass  # no evidence about the fit: the averages stay
            elif self.log_w_slow is None:
                self.log_w_slow = self.log_w_fast = lf
            else:
                self.log_w_slow += cfg.recovery_alpha_slow * (lf - self.log_w_slow)
                self.log_w_fast += cfg.recovery_alpha_fast * (lf - self.log_w_fast)
        self.timing["update"] = _ms(t0)
        t1 = time.perf_counter()
        p_inj = self._injection_probability()
        # injecting needs a resampling step: with resample_when 'ess' a kidnapped cloud, every
        # particle equally wrong, keeps a high ESS and would never get one
        if cfg.resample_when == "always" or self._ess < cfg.ess_threshold * self.n or p_inj > 0:
            self._resample(info, p_inj)
        self.timing["resample"] = _ms(t1)
        info.n_particles = self.n
        info.timing = {"update": self.timing["update"], "resample": self.timing["resample"]}
        return info

    def _map_prior(self) -> np.ndarray:
        occ = self.site.map
        row, col = occ.world_to_cell(self.parts[:, 0], self.parts[:, 1])
        ok = occ.in_bounds(row, col)
        free = np.zeros(self.n, bool)
        free[ok] = self._free_u8[row[ok], col[ok]] == 1
        return np.where(free, 1.0, self.cfg.occupied_weight)

    def _injection_probability(self) -> float:
        """Thrun's max(0, 1 − w_fast/w_slow), with a dead band: only a real drop of the fit
        (below recovery_ratio of its long-term level) injects, not the jitter of tracking."""
        cfg = self.cfg
        if not cfg.recovery or self.log_w_slow is None:
            return 0.0
        ratio = math.exp(self.log_w_fast - self.log_w_slow)
        return min(cfg.recovery_max_fraction, max(0.0, 1.0 - ratio / cfg.recovery_ratio))

    def _resample(self, info: UpdateInfo, p_inj: float = 0.0) -> None:
        cfg = self.cfg
        if self.kld is not None:
            idx = self.kld.draw(self.parts, self.w, self.rng)
        else:
            idx = resample.resample(cfg.resampler, self.w, self.rng)
        self.parts, self.cs = resample.gather(self.parts, self.cs, idx)
        n = self.n
        if p_inj > 0.0:
            k = int(self.rng.binomial(n, p_inj))
            if k > 0:
                where = self.rng.choice(n, size=k, replace=False)
                self.parts[where] = self.free_sampler.sample(k, self.rng)
                self.cs[where] = motion.heading_cs(self.parts[where])
                info.injected = k
                log.info("localization: injected %d random particles (recovery)", k)
                if cfg.recovery_reset:  # as ROS amcl does, so injection cannot run away
                    self.log_w_slow = self.log_w_fast = None
        self.w = np.full(n, 1.0 / n)
        info.resampled = True

    # --- output ----------------------------------------------------------------------------
    def estimate(self) -> Estimate:
        t0 = time.perf_counter()
        c = self.cfg
        est = make_estimate(
            self.parts.copy(), self.w.copy(), self._ess, self.timing, c.estimate == "mode",
            c.mode_radius_m, c.lost_mode_weight, c.lost_spread_m, c.mode_search,
        )  # fmt: skip
        est.timing["estimate"] = _ms(t0)
        return est
