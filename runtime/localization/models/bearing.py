"""The bearing model: each sighting measures the direction from the camera to the tag centre.

For a particle s = (x, y, θ), camera c (mount yaw ψ_c, lens offset o_c) and a sighting of
marker j with measured bearing β (:func:`runtime.localization.sighting.measure_sighting`), the
predicted direction is the one from the lens, (x, y) + o_c·(cos(θ+ψ_c), sin(θ+ψ_c)), to the
tag's sheet centre m_j (:mod:`runtime.localization.marker_geometry`), and the residual r is
the angle between it and the measured direction θ + ψ_c + β.  Per sighting

    p(β | s) = (1 − ε) · N(r; 0, σ_b²) + ε · u,

a Gaussian with a uniform outlier term (u = 1 / (2π) for the bearing; a wrong ID or a
reflection then costs a factor ε instead of collapsing the cloud).  r enters through its chord,
2(1 − cos r) = r² + O(r⁴), which needs no arctangent per particle and stays bounded for a
particle that faces away.  Sightings of one snapshot are independent: their log-likelihoods add.

Noise: σ_b² = σ_fit² + σ_yaw² + (σ_marker / ρ)², where σ_fit is fitted from rendered frames
through the real detector (``python -m runtime.sim.sighting_noise``; the committed fit
``runtime/localization/data/sighting_noise.json`` sets the default), σ_yaw is how well a
camera's mount yaw is known and σ_marker how well a sheet's position on the map is known (tags
stuck by hand, a map's walls at 5 cm cells): both are our choices, configurable.  Without them
the fitted σ (hundredths of a degree on rendered frames) would make every particle but one
impossible after a single sighting.
"""

from __future__ import annotations

import json
import logging
import math
from pathlib import Path
from typing import ClassVar

import numpy as np
from pydantic import Field

from ..marker_geometry import tag_centres
from ..sighting import Observation, measure_sighting
from .base import LikelihoodInfo, ModelConfig, ModelContext, ObservationModel
from .sighting_kernel import sighting_loglik, weights_from_loglik

log = logging.getLogger("runtime.localization")
FIT_FILE = Path(__file__).resolve().parents[1] / "data" / "sighting_noise.json"
MAX_SIGHTINGS = 256  # per snapshot: five cameras see a few tags each; more is hostile input


def fitted_noise() -> dict:
    """The pooled fit of ``sighting_noise.json`` (bearing σ in degrees, range σ terms)."""
    return json.loads(FIT_FILE.read_text())["pooled"]


_FIT = fitted_noise()


class BearingConfig(ModelConfig):
    bearing_sigma_deg: float = Field(max(_FIT["bearing_sigma_deg"], 1e-3), gt=0.0, le=90.0)
    bearing_bias_deg: float = Field(_FIT["bearing_bias_deg"], ge=-10.0, le=10.0)
    camera_yaw_sigma_deg: float = Field(0.5, ge=0.0, le=45.0)
    marker_sigma_m: float = Field(0.03, ge=0.0, le=5.0)
    outlier: float = Field(0.05, gt=0.0, lt=1.0)
    max_range_m: float = Field(8.0, gt=0.0, le=100.0)  # sightings farther than this: refused


class BearingModel(ObservationModel):
    name: ClassVar[str] = "bearing"
    Config: ClassVar[type[ModelConfig]] = BearingConfig
    use_range: ClassVar[bool] = False

    def __init__(self, config: BearingConfig, context: ModelContext) -> None:
        super().__init__(config, context)
        site = context.site
        self.tag_size = float(site.marker_model.tag_size)
        self.centres = tag_centres(site.map, context.markers)
        self.refused_total = 0
        self._last_rows = None

    def measurement_rows(self, observation: Observation) -> np.ndarray:
        """(K, 11) kernel rows of the usable sightings; fills ``last_info``."""
        cfg = self.config
        idx = self.context.marker_index
        rows, unknown, reasons = [], [], []
        for s in observation.sightings[:MAX_SIGHTINGS]:
            j = idx.get(s.tag_id)
            if j is None:
                unknown.append(s.tag_id)
                continue
            if not 0 <= s.camera < len(observation.views):
                reasons.append(f"camera {s.camera} not in the rig")
                continue
            view = observation.views[s.camera]
            m, why = measure_sighting(s, view, self.tag_size)
            if m is None or m.range_m > cfg.max_range_m:
                reasons.append(why or f"range {m.range_m:.1f} m beyond max_range_m")
                continue
            rows.append(self._row(j, view, m))
        if len(observation.sightings) > MAX_SIGHTINGS:
            reasons.append(f"{len(observation.sightings) - MAX_SIGHTINGS} sightings over the cap")
        self.refused_total += len(reasons)
        if reasons:
            log.info("localization: %d sighting(s) refused: %s", len(reasons), "; ".join(reasons))
        self.last_info = LikelihoodInfo(len(rows), len(reasons), tuple(unknown), tuple(reasons))
        return np.asarray(rows, dtype=np.float64).reshape(-1, 11)

    def _row(self, j: int, view, m) -> list[float]:
        cfg = self.config
        rho = m.range_m
        beta = m.bearing - math.radians(cfg.bearing_bias_deg)
        sb = math.sqrt(
            math.radians(cfg.bearing_sigma_deg) ** 2
            + math.radians(cfg.camera_yaw_sigma_deg) ** 2
            + (cfg.marker_sigma_m / max(rho, 0.1)) ** 2
        )
        rho_c, sr = self._range(rho)
        log_u = -math.log(2.0 * math.pi) - (math.log(cfg.max_range_m) if self.use_range else 0.0)
        mx, my = self.centres[j]
        return [mx, my, view.yaw, view.offset, math.cos(beta), math.sin(beta), rho_c, sb, sr,
                cfg.outlier, log_u]  # fmt: skip

    def _range(self, rho: float) -> tuple[float, float]:
        return rho, 1.0  # unused without the range factor

    def reference_likelihood(self, observation) -> float:
        # per sighting the mixture at a typical inlier residual: half the Gaussian's peak
        # (E exp(-χ²/2) over the residuals' χ²; 1/sqrt(2) for bearing only) plus the floor
        rows = self._last_rows
        if rows is None or len(rows) == 0:
            return 1.0
        sb, sr, eps, lu = rows[:, 7], rows[:, 8], rows[:, 9], rows[:, 10]
        if self.use_range:
            peak, typ = (1.0 - eps) / (2.0 * math.pi * sb * sr), 0.5
        else:
            peak, typ = (1.0 - eps) / (math.sqrt(2.0 * math.pi) * sb), 1.0 / math.sqrt(2.0)
        return float(np.exp(np.sum(np.log(typ * peak + eps * np.exp(lu)))))

    def likelihood(self, particles, observation: Observation, cs=None):
        rows = self.measurement_rows(observation)
        self._last_rows = rows
        if len(rows) == 0:
            return None
        if cs is None:
            cs = np.column_stack([np.cos(particles[:, 2]), np.sin(particles[:, 2])])
        ll = np.empty(particles.shape[0])
        sighting_loglik(particles, cs, rows, self.use_range, ll)
        return weights_from_loglik(ll)
