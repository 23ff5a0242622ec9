"""The models one filter uses, built by name from the registry with their own typed configs.

``observation_model`` names the marker model (``sector``: the thesis's, ``bearing``,
``range-bearing``; or a plug-in's), ``observation_params`` its parameters (validated by the
model's ``Config``); ``motion_model`` the motion model (``odometry``); ``use_bump`` adds the
``bump`` model.  ``use_markers: false`` means no marker model at all (dead reckoning).
"""

from __future__ import annotations

from plumbing.errors import InputError

from .config import FilterConfig
from .models.base import ModelContext
from .models.registry import MOTION_GROUP, OBSERVATION_GROUP, model_class


def _validated(cls, params: dict, field: str):
    try:
        return cls.Config.model_validate(params or {})
    except Exception as err:  # pydantic ValidationError: name the first bad field
        errs = getattr(err, "errors", lambda: [])()
        where = ".".join(str(v) for v in errs[0]["loc"]) if errs else ""
        msg = errs[0]["msg"] if errs else str(err)
        raise InputError("<filter config>", msg, f"{field}.{where}" if where else field) from None


def _build(name: str, group: str, params: dict, ctx: ModelContext, field: str):
    cls = model_class(name, group, field)
    return cls(_validated(cls, params, field), ctx)


class ModelSet:
    """``motion``, ``markers`` (or None) and ``bump`` (or None) of one filter."""

    def __init__(self, cfg: FilterConfig, site, markers, id_index: dict) -> None:
        ctx = ModelContext(site, tuple(markers), dict(id_index), cfg)
        self.motion = _build(cfg.motion_model, MOTION_GROUP, {}, ctx, "motion_model")
        self.markers = None
        if cfg.use_markers and len(markers):
            self.markers = _build(
                cfg.observation_model, OBSERVATION_GROUP, cfg.observation_params, ctx,
                "observation_params",
            )  # fmt: skip
        self.bump = _build("bump", OBSERVATION_GROUP, {}, ctx, "use_bump") if cfg.use_bump else None


def with_resolved_params(cfg: FilterConfig) -> FilterConfig:
    """``cfg`` with its marker model's parameters filled in (defaults included), validated.

    A recording attaches this, so a replay uses the parameters the live run used even after
    the defaults change (the fitted noise of ``data/sighting_noise.json`` is refitted whenever
    the detector changes); a bad ``observation_params`` is refused up front, naming the field.
    """
    if cfg.kind != "particle" and cfg.kind != "histogram":
        return cfg
    cls = model_class(cfg.observation_model, OBSERVATION_GROUP, "observation_model")
    params = _validated(cls, cfg.observation_params, "observation_params").model_dump(mode="json")
    return cfg.model_copy(update={"observation_params": params})
