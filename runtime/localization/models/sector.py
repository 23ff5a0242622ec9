"""The thesis's observation model (§3.1.2–3.1.3, App. A) as a plug-in: one binary z per marker.

A snapshot says, for every marker of the placement, detected (z = 1) or not (z = 0); the
likelihood is eq. 3.9 with the visibility model ``visibility`` (``uniform`` 1/ν, ``binary``,
``gradient``) read from per-marker rasters, and the undetected markers count only where
``undetected_rule`` says (``fov``: inside some delivering camera's field of view and range).
The parameters are the filter config's top-level fields (``p_z1_v1`` … ``visibility``,
``undetected_rule``, ``undetected_relative``); the kernels are :mod:`..observation`'s.

``undetected_relative`` (default on) fixes a defect of ours, not of the thesis: with the ``fov``
rule an undetected marker in view but invisible (p(v) = 0: occluded, facing away, out of the
sector) weighed a particle by p(z=0|v=0) = 0.85, while the same marker out of view weighed it
by 1, so particles with more markers in their cameras' cones lost weight for no evidence (0.85ᵏ
behind a wall of k markers).  The thesis's own omnidirectional rule applies p(z=0|v=0) to every
marker, a constant that cancels.  Dividing the undetected factor by p(z=0|v=0) restores that: a
marker that cannot be seen is neutral whether or not a camera points at it.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from ..fov import fov_arrays
from ..fov_table import build_fov_table
from ..observation import RULE_CODES, marker_likelihood_csr, marker_likelihood_kernel
from ..sighting import Observation
from ..visibility import build_cell_index, build_rasters
from .base import LikelihoodInfo, ModelConfig, ModelContext, ObservationModel


class SectorModel(ObservationModel):
    name: ClassVar[str] = "sector"
    Config: ClassVar[type[ModelConfig]] = ModelConfig  # its parameters are the filter's fields

    def __init__(self, config: ModelConfig, context: ModelContext) -> None:
        super().__init__(config, context)
        cfg = context.filter_config
        self.cfg = cfg
        site = context.site
        self.rasters = build_rasters(site.map, list(context.markers), site.marker_model, cfg)
        self.cells = build_cell_index(self.rasters, site.map.shape)
        self.default_range = float(site.marker_model.R)
        a, b, c, d = cfg.p_z1_v1, cfg.p_z1_v0, cfg.p_z0_v1, cfg.p_z0_v0
        if cfg.undetected_rule == "fov" and cfg.undetected_relative and d > 0:
            c, d = c / d, 1.0
        self.table = (a, b, c, d)
        self._fov_cache: dict = {}
        self._last_z = None  # z of the last likelihood call, for fit()
        self._no_fov = build_fov_table(np.zeros(1), np.zeros(1))  # unused by the 'never' rule

    def _cameras(self, fov):
        """(yaws, cos half FOVs, range, lookup table), cached per CameraFov value: the runtime
        passes the same rig every snapshot."""
        try:
            hit = self._fov_cache.get(fov)
        except TypeError:  # built with lists: unhashable, so not cached
            hit, cacheable = None, False
        else:
            cacheable = True
        if hit is None:
            yaw, half, max_range = fov_arrays(fov, self.default_range)
            hit = (yaw, np.cos(half), max_range, build_fov_table(yaw, half))
            if cacheable:
                if len(self._fov_cache) > 64:
                    self._fov_cache.clear()
                self._fov_cache[fov] = hit
        return hit

    def reference_likelihood(self, observation) -> float:
        # a well-placed particle sees each detected marker as visible: p(z=1|v=1) each
        return float(self.cfg.p_z1_v1 ** self.last_info.used)

    def fit(self, weights, lik, observation, particles, cs) -> float | None:
        """The detections' part of the likelihood only, ÷ p(z=1|v=1) per detection: whether
        the cloud can explain what was seen.  The undetected markers' factors are left out:
        where the detector's reach is shorter than the visibility model's, a cloud at the
        true pose gets p(z=0|v=1) ÷ p(z=0|v=0) = 0.18 for each of them on most snapshots
        (docs/localization.md, "amcl-recovery"), and augmented MCL read that as a drop."""
        z = self._last_z
        if z is None or self.last_info.used == 0:
            return None  # nothing detected: no evidence either way
        if cs is None:
            cs = np.column_stack([np.cos(particles[:, 2]), np.sin(particles[:, 2])])
        ras, cix = self.rasters, self.cells
        seen = np.array(weights, dtype=np.float64)
        mean = marker_likelihood_csr(
            particles, cs, seen, ras.origin[0], ras.origin[1], 1.0 / ras.resolution,
            cix.shape[0], cix.shape[1], cix.indptr, cix.ent_j, cix.ent_pv, ras.mx, ras.my,
            z, int(z.sum()), RULE_CODES["never"], self._no_fov, np.zeros(1), np.zeros(1), 0.0,
            *self.table,
        )  # fmt: skip
        return float(mean) / self.reference_likelihood(observation)

    def likelihood(self, particles, observation: Observation, cs=None):
        cfg = self.cfg
        idx = self.context.marker_index
        ids = observation.ids
        z = np.zeros(len(self.context.markers), dtype=np.uint8)
        unknown = []
        for i in ids:
            j = idx.get(int(i))
            if j is None:
                unknown.append(int(i))
            else:
                z[j] = 1
        self.last_info = LikelihoodInfo(int(z.sum()), 0, tuple(unknown))
        self._last_z = z
        if not cfg.use_markers or self.rasters.m == 0:
            return None
        fov = observation.fov()
        if fov is None:
            return None  # no camera delivered a frame: no evidence either way
        if cs is None:
            cs = np.column_stack([np.cos(particles[:, 2]), np.sin(particles[:, 2])])
        yaw, cos_half, max_range, fov_tab = self._cameras(fov)
        ras = self.rasters
        lik = np.ones(particles.shape[0])
        rule = RULE_CODES[cfg.undetected_rule]
        if rule != 2 or max_range <= self.cells.radius:
            cix = self.cells
            marker_likelihood_csr(
                particles, cs, lik, ras.origin[0], ras.origin[1], 1.0 / ras.resolution,
                cix.shape[0], cix.shape[1], cix.indptr, cix.ent_j, cix.ent_pv, ras.mx, ras.my,
                z, int(z.sum()), rule, fov_tab, yaw, cos_half, max_range * max_range, *self.table,
            )  # fmt: skip
        else:  # cameras that see farther than the per-cell index reaches: test every marker
            marker_likelihood_kernel(
                particles, cs, lik, ras.origin[0], ras.origin[1], 1.0 / ras.resolution,
                ras.mx, ras.my, ras.row0, ras.col0, ras.nrows, ras.ncols, ras.offset, ras.data,
                z, rule, fov_tab, yaw, cos_half, max_range * max_range, *self.table,
            )  # fmt: skip
        return lik
