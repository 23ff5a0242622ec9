"""The model interfaces of the localization filters, in the shape nav2_amcl uses.

* :class:`MotionModel` moves a particle set by one odometry increment (``sample``).
* :class:`ObservationModel` weighs a particle set by one observation:
  ``likelihood(particles, observation) -> weights`` (non-negative, one per particle; only their
  ratios matter).  Marker models take a :class:`~runtime.localization.sighting.Observation`; the
  bump model takes a :class:`BumpObservation`.
* :class:`Filter` is what the particle filter and the histogram filter both implement, and all
  the runtime, replay and the simulation scorer rely on.

Models are plug-ins: each is a class with a ``name``, a pydantic ``Config`` of its own
parameters, and ``build(config, context)``; they are found by name through the entry-point
groups of :mod:`.registry`.  Adding one is one file, one registration line in ``pyproject.toml``
and a test (see the README's "Adding an observation model").
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar, Protocol, runtime_checkable

import numpy as np
from pydantic import BaseModel, ConfigDict


class ModelConfig(BaseModel):
    """Base of every model's typed config: unknown keys and NaN/inf are errors."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)


@dataclass(frozen=True)
class ModelContext:
    """What a model may need from its filter when it is built: the site, the markers (with
    their indices in ``marker_index``) and the filter's top-level config."""

    site: Any
    markers: tuple
    marker_index: dict
    filter_config: Any


@dataclass(frozen=True)
class BumpObservation:
    """The Create's front bumper: left and/or right switch closed."""

    left: bool
    right: bool


@dataclass
class LikelihoodInfo:
    """What a model reports about one weighting (for the filter's ``UpdateInfo`` and logs)."""

    used: int = 0  # measurements that entered the likelihood
    refused: int = 0  # measurements the model could not use (degenerate corners, ...)
    unknown_ids: tuple[int, ...] = ()
    reasons: tuple[str, ...] = ()


class ObservationModel:
    """p(z | s) for every particle s.  Subclasses set ``name`` and ``Config``."""

    name: ClassVar[str] = ""
    Config: ClassVar[type[ModelConfig]] = ModelConfig
    observation_kind: ClassVar[str] = "markers"  # or "bump"

    def __init__(self, config: ModelConfig, context: ModelContext) -> None:
        self.config = config
        self.context = context
        self.last_info = LikelihoodInfo()

    def likelihood(self, particles: np.ndarray, observation, cs: np.ndarray | None = None):
        """Weights (n,) for ``particles`` (n, 3); ``cs`` (n, 2) is cos, sin of their headings
        when the filter has them (so a model needs no trigonometry of its own), else None.
        Returns None when the observation carries no evidence for this model (no update)."""
        raise NotImplementedError

    def reference_likelihood(self, observation) -> float:
        """The likelihood a particle at the true pose would typically get for the observation
        of the last :meth:`likelihood` call, so that a snapshot that simply contains more or
        fewer sightings does not look like a drop in :meth:`fit`.  Default 1."""
        return 1.0

    def fit(
        self, weights: np.ndarray, lik: np.ndarray, observation, particles, cs
    ) -> float | None:
        """How well the observation of the last :meth:`likelihood` call (which returned
        ``lik``) fits the cloud ``particles`` with the weights it had before, on a scale where
        a cloud that tracks gets about 1 whatever the observation holds.  Augmented MCL's
        averages (``amcl-recovery``) follow it and inject random particles when it drops;
        None: the observation says nothing about the fit (the averages stay).
        Default: the weighted mean of ``lik`` ÷ :meth:`reference_likelihood`."""
        mean = float(np.dot(weights, lik) / weights.sum())
        return mean / max(self.reference_likelihood(observation), 1e-300)


class MotionModel:
    """Moves particles by an odometry increment (d_lin m, d_ang rad), in place."""

    name: ClassVar[str] = ""
    Config: ClassVar[type[ModelConfig]] = ModelConfig

    def __init__(self, config: ModelConfig, context: ModelContext) -> None:
        self.config = config
        self.context = context

    def sample(
        self,
        particles: np.ndarray,
        cs: np.ndarray,
        d_lin: float,
        d_ang: float,
        rng: np.random.Generator,
        angle_source: str = "gyro",
        noise_scale: float = 1.0,
    ) -> None:
        raise NotImplementedError


@runtime_checkable
class Filter(Protocol):
    """The filter interface (particle and histogram filters alike)."""

    def reset(self, pose=None, cov=None) -> None: ...

    def predict(
        self, d_lin: float, d_ang: float, angle_source: str = "gyro", noise_scale: float = 1.0
    ) -> None: ...

    def update(self, observation) -> Any: ...

    def update_markers(self, detected_ids, fov=None) -> Any: ...

    def update_bump(self, left: bool, right: bool) -> Any: ...

    def estimate(self) -> Any: ...
