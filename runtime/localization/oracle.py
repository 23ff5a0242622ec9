"""The oracle "filter": it reports the simulator's true pose (simulation only).

It is the ceiling row of the accuracy benchmark (``python -m runtime.localization.accuracy``):
driven by its estimate, the waypoint procedure shows what the navigation itself achieves, so a
failure with the oracle is a defect of the navigation, not of localization.  It ignores every
prediction and observation.  Never a default; refused on hardware (no true pose).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from .config import FilterConfig
from .estimate import Estimate, UpdateInfo


class OracleFilter:
    def __init__(self, cfg: FilterConfig, truth: Callable[[], tuple[float, float, float]]):
        self.cfg = cfg
        self.truth = truth
        self.n = 1

    def reset(self, pose=None, cov=None) -> None:
        pass

    def predict(self, d_lin, d_ang, angle_source: str = "gyro", noise_scale: float = 1.0) -> None:
        pass

    def update(self, observation) -> UpdateInfo:
        return UpdateInfo("oracle", n_particles=1)

    def update_markers(self, detected_ids, fov=None) -> UpdateInfo:
        return UpdateInfo("markers", len(set(detected_ids or ())), n_particles=1)

    def update_bump(self, left: bool, right: bool) -> UpdateInfo:
        return UpdateInfo("bump", n_particles=1)

    def estimate(self) -> Estimate:
        m = np.asarray(self.truth(), dtype=float).reshape(3)
        cov = np.zeros((3, 3))
        return Estimate(m, cov, 1.0, 0.0, m[None, :].copy(), np.ones(1), 1, {}, m, cov, m, cov)
