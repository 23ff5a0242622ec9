"""Models of the localization filters behind one interface (:mod:`.base`), found by name
(:mod:`.registry`): the thesis's ``sector`` model, ``bearing``, ``range-bearing``, ``bump``
(observation models) and ``odometry`` (motion model)."""

from .base import (
    BumpObservation,
    Filter,
    LikelihoodInfo,
    ModelConfig,
    ModelContext,
    MotionModel,
    ObservationModel,
)
from .registry import MOTION_GROUP, OBSERVATION_GROUP, available, model_class

__all__ = [
    "MOTION_GROUP",
    "OBSERVATION_GROUP",
    "BumpObservation",
    "Filter",
    "LikelihoodInfo",
    "ModelConfig",
    "ModelContext",
    "MotionModel",
    "ObservationModel",
    "available",
    "model_class",
]
