"""The bump model as a plug-in (:class:`runtime.localization.bump.BumpModel`: a bump says the
robot's left or right front touches a wall).  Its parameters are the filter config's
``robot_radius``, ``bumper_angle_deg``, ``bump_sigma`` and ``bump_floor``."""

from __future__ import annotations

from typing import ClassVar

from ..bump import BumpModel
from .base import BumpObservation, LikelihoodInfo, ModelConfig, ModelContext, ObservationModel


class BumpContactModel(ObservationModel):
    name: ClassVar[str] = "bump"
    Config: ClassVar[type[ModelConfig]] = ModelConfig
    observation_kind: ClassVar[str] = "bump"

    def __init__(self, config: ModelConfig, context: ModelContext) -> None:
        super().__init__(config, context)
        self.model = BumpModel(context.site.map, context.filter_config)

    def likelihood(self, particles, observation: BumpObservation, cs=None):
        if not (observation.left or observation.right):
            return None
        self.last_info = LikelihoodInfo(used=1)
        return self.model.likelihood(particles, bool(observation.left), bool(observation.right))
