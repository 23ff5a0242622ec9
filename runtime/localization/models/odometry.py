"""The motion model of eq. 3.3 as a plug-in (:mod:`runtime.localization.motion`: turn, then
move, variances linear in the motion).  Its parameters are the filter config's
``motion_order``, ``lin_var_per_m``, ``ang_var_per_rad``, ``drift_var_per_m`` and
``create_angle_var_scale``."""

from __future__ import annotations

from typing import ClassVar

from .. import motion
from .base import ModelConfig, MotionModel


class OdometryMotionModel(MotionModel):
    name: ClassVar[str] = "odometry"
    Config: ClassVar[type[ModelConfig]] = ModelConfig

    def sample(self, particles, cs, d_lin, d_ang, rng, angle_source="gyro", noise_scale=1.0):
        cfg = self.context.filter_config
        scale = motion.angle_scale_for(cfg, angle_source, 1.0)
        motion.sample_motion(particles, cs, d_lin, d_ang, cfg, rng, scale, noise_scale)
