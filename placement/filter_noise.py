"""The default localization filter's noise figures, as the placement side needs them.

``placement`` never imports ``runtime``, so the few numbers the EKF scorer
(:mod:`placement.scorers.ekf`) propagates are copied here, each next to the file it comes from.
``tests/placement/test_ekf_scorer.py`` checks that they still agree with the runtime's, so a
refit of the noise (``python -m runtime.sim.sighting_noise``) or a new filter default fails a
test instead of silently drifting apart.

Sources (paths inside the repository):

* ``runtime/localization/data/sighting_noise.json`` (``pooled``): the bearing σ and the range
  σ terms fitted from rendered frames through the real detector;
* ``runtime/localization/models/bearing.py`` (``BearingConfig``): the mount-yaw and marker
  position σ added to the fit, the outlier fraction;
* ``runtime/localization/models/range_bearing.py`` (``RangeBearingModel._range``): how the range
  σ is built from those terms;
* ``runtime/localization/config.py`` (``FilterConfig``): the motion noise law of eq. 3.3 and the
  start σ;
* ``runtime/navigation/procedure.py`` (``NavParams``): observe every 1 m, the 36° observation
  turn, the 4 m rule;
* ``runtime/localization/config.py`` (``robot_radius``): the Create's radius.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class FilterNoise:
    """Noise of the ``range-bearing`` filter and the waypoint procedure (SI units, radians)."""

    # sighting_noise.json, pooled fit (bearing_sigma_deg; BearingConfig floors it at 1e-3°)
    bearing_sigma_deg: float = 0.0056
    # BearingConfig defaults: how well a camera's mount yaw and a sheet's position are known
    camera_yaw_sigma_deg: float = 0.5
    marker_sigma_m: float = 0.03
    outlier: float = 0.05
    # sighting_noise.json, pooled: σ_rel(ρ)² = floor² + (per_m·ρ)² (range_bearing.py)
    range_rel_sigma_floor: float = 0.0004
    range_rel_sigma_per_m: float = 0.00042
    # FilterConfig: variances linear in the motion (eq. 3.3, runtime/localization/motion.py)
    lin_var_per_m: float = 1.25e-3  # m² of along-track error per m driven
    ang_var_per_rad: float = 2.5e-4  # rad² of turn error per rad turned
    drift_var_per_m: float = 4.6e-4  # rad² of heading random walk per m driven
    start_sigma: tuple[float, float, float] = (0.1, 0.1, 0.05)  # x, y (m), θ (rad)
    # NavParams: the thesis procedure (§5.4)
    observe_every_m: float = 1.0
    observe_turn_deg: float = 36.0
    max_distance_m: float = 4.0
    # FilterConfig.robot_radius: the Create's bumper radius
    robot_radius_m: float = 0.17

    def bearing_var(self, rho: float) -> float:
        """σ_b² (rad²) of one sighting at range ``rho`` (bearing.py ``_row``)."""
        return (
            math.radians(max(self.bearing_sigma_deg, 1e-3)) ** 2
            + math.radians(self.camera_yaw_sigma_deg) ** 2
            + (self.marker_sigma_m / max(rho, 0.1)) ** 2
        )

    def range_var(self, rho: float) -> float:
        """σ_r² (m²) of one sighting at range ``rho`` (range_bearing.py ``_range``)."""
        rel = math.hypot(max(self.range_rel_sigma_floor, 1e-4), self.range_rel_sigma_per_m * rho)
        return (rho * rel) ** 2 + self.marker_sigma_m**2


DEFAULT_NOISE = FilterNoise()

__all__ = ["DEFAULT_NOISE", "FilterNoise"]
