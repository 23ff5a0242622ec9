"""make_filter: one entry point for the runtime, the replay tool and the simulation scorer."""

from __future__ import annotations

from pathlib import Path

from placement.site import Site

from .config import FilterConfig, load_filter_config


def make_filter(config: str | dict | Path | FilterConfig, site: Site, markers, seed: int = 0):
    """Build the filter a config names (``'thesis'``, ``'histogram'``, a dict, a YAML path).

    Returns a :class:`~runtime.localization.particle_filter.ParticleFilter` or a
    :class:`~runtime.localization.histogram.HistogramFilter`; both have ``reset``, ``predict``,
    ``update_markers``, ``update_bump`` and ``estimate``.
    """
    cfg = load_filter_config(config)
    if cfg.kind == "histogram":
        from .histogram import HistogramFilter

        return HistogramFilter(cfg, site, markers, seed=seed)
    from .particle_filter import ParticleFilter

    return ParticleFilter(cfg, site, markers, seed=seed)
