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

from plumbing.kernel_cache import njit

from ..marker_geometry import SNAP_RAYS, tag_centres
from ..sighting import REFUSALS, Observation, _measure_kernel, camera_table, corner_arrays
from .base import LikelihoodInfo, ModelConfig, ModelContext, ObservationModel
from .sighting_kernel import sighting_likelihood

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
    # points across a sheet's width searched for its wall face (marker_geometry.tag_centres)
    sheet_rays: int = Field(SNAP_RAYS, ge=1, le=64)
    # a sheet whose edge is inside a wall comes forward out of it (marker_geometry.tag_centres)
    sheet_clear: bool = True


FAR = len(REFUSALS)  # the refusal code of a sighting beyond max_range_m


@njit(cache=True)
def _bearing_rows(
    corners, norm, cam, j, cams, centres, tag_size, bias, sb2, marker_sigma, outlier, log_u,
    max_range, rows, meas, codes,
):  # fmt: skip
    """Measure the sightings (:func:`runtime.localization.sighting._measure_kernel`) into
    ``meas`` and ``codes``, and write the kernel rows of the usable ones, in order, into
    ``rows`` (columns 6 and 8: the measured range and 1); returns how many are usable.

    The row of a sighting of marker j (centre m_j) by camera c with bearing β and range ρ:
    m_j, the camera's yaw and lens offset, cos and sin of β − bias, ρ,
    σ_b = sqrt(sb2 + (marker_sigma / max(ρ, 0.1))²) (see the module doc), 1, ε, log u.
    """
    codes[:] = _measure_kernel(corners, norm, cam, cams, tag_size, meas)
    n_ok = 0
    for k in range(corners.shape[0]):
        if codes[k] == 0 and meas[k, 1] > max_range:
            codes[k] = FAR
        if codes[k] != 0:
            continue
        rho = meas[k, 1]
        beta = meas[k, 0] - bias
        c = cam[k]
        rows[n_ok, 0] = centres[j[k], 0]
        rows[n_ok, 1] = centres[j[k], 1]
        rows[n_ok, 2] = cams[c, 7]
        rows[n_ok, 3] = cams[c, 8]
        rows[n_ok, 4] = math.cos(beta)
        rows[n_ok, 5] = math.sin(beta)
        rows[n_ok, 6] = rho
        rows[n_ok, 7] = math.sqrt(sb2 + (marker_sigma / max(rho, 0.1)) ** 2)
        rows[n_ok, 8] = 1.0
        rows[n_ok, 9] = outlier
        rows[n_ok, 10] = log_u
        n_ok += 1
    return n_ok


class BearingModel(ObservationModel):
    name: ClassVar[str] = "bearing"
    Config: ClassVar[type[ModelConfig]] = BearingConfig
    use_range: ClassVar[bool] = False

    def __init__(self, config: BearingConfig, context: ModelContext) -> None:
        super().__init__(config, context)
        site = context.site
        self.tag_size = float(site.marker_model.tag_size)
        self.centres = tag_centres(
            site.map,
            context.markers,
            tag_size=self.tag_size,
            rays=config.sheet_rays,
            clear=config.sheet_clear,
        )
        self.refused_total = 0
        self._last_rows = None
        self.last_log_scale = 0.0  # log of the largest likelihood of the last call
        self._cam_key = None
        self._cam_table = None
        # per-snapshot constants of the rows (_bearing_rows): bias, σ² of the fit and the mount
        # yaw, σ of the sheet's position, ε, log u, the largest usable range
        self._consts = (
            math.radians(config.bearing_bias_deg),
            math.radians(config.bearing_sigma_deg) ** 2
            + math.radians(config.camera_yaw_sigma_deg) ** 2,
            config.marker_sigma_m,
            config.outlier,
            -math.log(2.0 * math.pi) - (math.log(config.max_range_m) if self.use_range else 0.0),
            config.max_range_m,
        )

    def measurement_rows(self, observation: Observation) -> np.ndarray:
        """(K, 11) kernel rows of the usable sightings; fills ``last_info``.

        The whole snapshot goes through one numba call (:func:`_bearing_rows`): per-sighting
        Python was most of an update's cost with a dozen sightings."""
        idx = self.context.marker_index
        views = observation.views
        sightings = observation.sightings[:MAX_SIGHTINGS]
        unknown, kept, js, slot = [], [], [], []
        for s in sightings:
            j = idx.get(s.tag_id)
            if j is None:
                unknown.append(s.tag_id)
                slot.append(-1)
            elif not 0 <= s.camera < len(views):
                slot.append(-2)
            else:
                slot.append(len(kept))
                kept.append(s)
                js.append(j)
        if self._cam_key is not views:  # the runtime passes the same rig every snapshot
            self._cam_table = camera_table(views)
            self._cam_key = views
        corners, norm, cam = corner_arrays(kept, views, self._cam_table)
        rows = np.empty((len(kept), 11))
        meas = np.empty((len(kept), 3))
        codes = np.empty(len(kept), np.int64)
        n_ok = _bearing_rows(
            corners, norm, cam, np.asarray(js, np.int64), self._cam_table, self.centres,
            self.tag_size, *self._consts, rows, meas, codes,
        )  # fmt: skip
        rows = rows[:n_ok]
        self._range_rows(rows)
        reasons = []
        if n_ok < len(sightings):  # in the order of the snapshot
            for s, k in zip(sightings, slot):
                if k == -2:
                    reasons.append(f"camera {s.camera} not in the rig")
                elif k >= 0 and codes[k] == FAR:
                    reasons.append(f"range {meas[k, 1]:.1f} m beyond max_range_m")
                elif k >= 0 and codes[k]:
                    reasons.append(REFUSALS[codes[k]])
        if len(observation.sightings) > MAX_SIGHTINGS:
            reasons.append(f"{len(observation.sightings) - MAX_SIGHTINGS} sightings over the cap")
        self.refused_total += len(reasons)
        if reasons:
            log.info("localization: %d sighting(s) refused: %s", len(reasons), "; ".join(reasons))
        self.last_info = LikelihoodInfo(n_ok, len(reasons), tuple(unknown), tuple(reasons))
        return rows

    def _range_rows(self, rows: np.ndarray) -> None:
        """Columns 6 (the range the model uses) and 8 (its σ) of ``rows``, in place; the bearing
        model has no range factor and leaves the measured range and σ = 1."""

    def _log_reference(self) -> float:
        # per sighting the mixture at a typical inlier residual: half the Gaussian's peak
        # (E exp(-χ²/2) over the residuals' χ²; 1/sqrt(2) for bearing only) plus the floor
        rows = self._last_rows
        if rows is None or len(rows) == 0:
            return 0.0
        sb, sr, eps, lu = rows[:, 7], rows[:, 8], rows[:, 9], rows[:, 10]
        if self.use_range:
            peak, typ = (1.0 - eps) / (2.0 * math.pi * sb * sr), 0.5
        else:
            peak, typ = (1.0 - eps) / (math.sqrt(2.0 * math.pi) * sb), 1.0 / math.sqrt(2.0)
        return float(np.sum(np.log(typ * peak + eps * np.exp(lu))))

    def reference_likelihood(self, observation) -> float:
        return math.exp(min(self._log_reference(), 700.0))

    def fit(self, weights, lik, observation, particles, cs) -> float:
        # ``lik`` is relative to the best particle (its scale is last_log_scale): the ratio
        # to the reference is taken in logs, where a few dozen sightings cannot overflow
        mean = float(np.dot(weights, lik) / weights.sum())
        if not mean > 0.0:
            return 0.0
        return math.exp(min(math.log(mean) + self.last_log_scale - self._log_reference(), 700.0))

    def likelihood(self, particles, observation: Observation, cs=None):
        rows = self.measurement_rows(observation)
        self._last_rows = rows
        if len(rows) == 0:
            return None
        if cs is None:
            cs = np.column_stack([np.cos(particles[:, 2]), np.sin(particles[:, 2])])
        lik = np.empty(particles.shape[0])
        self.last_log_scale = sighting_likelihood(particles, cs, rows, self.use_range, lik)
        return lik
