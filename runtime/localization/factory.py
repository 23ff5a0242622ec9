"""make_filter: one entry point for the runtime, the replay tool and the simulation scorer."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from placement.site import Site
from plumbing.errors import InputError

from .config import FilterConfig, load_filter_config


def make_filter(
    config: str | dict | Path | FilterConfig,
    site: Site,
    markers,
    seed: int = 0,
    truth: Callable[[], tuple[float, float, float]] | None = None,
):
    """Build the filter a config names (``'thesis'``, ``'histogram'``, a dict, a YAML path).

    Returns a :class:`~runtime.localization.particle_filter.ParticleFilter`, a
    :class:`~runtime.localization.histogram.HistogramFilter` or, for ``kind: oracle`` (the
    simulator's true pose, a reference row and never a default), an
    :class:`~runtime.localization.oracle.OracleFilter`, which needs ``truth``.  All implement
    :class:`~runtime.localization.models.base.Filter`.
    """
    cfg = load_filter_config(config)
    if cfg.kind == "oracle":
        from .oracle import OracleFilter

        if truth is None:
            raise InputError(
                "<filter config>",
                "the oracle reports the simulator's true pose: simulation only",
                "kind",
            )
        return OracleFilter(cfg, truth)
    if cfg.kind == "histogram":
        from .histogram import HistogramFilter

        return HistogramFilter(cfg, site, markers, seed=seed)
    from .particle_filter import ParticleFilter

    return ParticleFilter(cfg, site, markers, seed=seed)
