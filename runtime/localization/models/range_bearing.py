"""The range-bearing model: each sighting measures bearing *and* range to the tag centre.

The bearing factor is :mod:`.bearing`'s.  The range ρ (horizontal lens → sheet centre) comes
from the tag's apparent height (:func:`runtime.localization.sighting.measure_sighting`); its
error is relative and grows with distance, as a size-based range does (a fixed error in pixels
of an edge that shrinks as 1/d):

    σ_rel(ρ)² = a² + (b·ρ)²,   σ_r² = (ρ·σ_rel(ρ))² + σ_marker²,

with a, b and the relative bias fitted from rendered frames through the real detector
(``runtime/localization/data/sighting_noise.json``, ``python -m runtime.sim.sighting_noise``)
and the measured range divided by (1 + bias).  Per sighting

    p(β, ρ | s) = (1 − ε) · N(r_β; 0, σ_b²) · N(ρ − d(s); 0, σ_r²) + ε · u,

with u uniform over bearing and [0, ``max_range_m``] of range.  One sighting then fixes the
robot to a small arc of a circle around the tag, two tags fix the pose.
"""

from __future__ import annotations

import math
from typing import ClassVar

import numpy as np
from pydantic import Field

from plumbing.kernel_cache import njit

from .base import ModelConfig
from .bearing import _FIT, BearingConfig, BearingModel


class RangeBearingConfig(BearingConfig):
    range_rel_bias: float = Field(_FIT["range_rel_bias"], gt=-0.5, lt=0.5)
    range_rel_sigma_floor: float = Field(max(_FIT["range_rel_sigma_floor"], 1e-4), gt=0.0, le=1.0)
    range_rel_sigma_per_m: float = Field(_FIT["range_rel_sigma_per_m"], ge=0.0, le=1.0)
    range_sigma_scale: float = Field(1.0, gt=0.0, le=100.0)  # inflate the fitted range noise


class RangeBearingModel(BearingModel):
    name: ClassVar[str] = "range-bearing"
    Config: ClassVar[type[ModelConfig]] = RangeBearingConfig
    use_range: ClassVar[bool] = True

    def _range_rows(self, rows: np.ndarray) -> None:
        cfg = self.config
        _range_columns(
            rows, cfg.range_rel_bias, cfg.range_rel_sigma_floor, cfg.range_rel_sigma_per_m,
            cfg.range_sigma_scale, cfg.marker_sigma_m,
        )  # fmt: skip


@njit(cache=True)
def _range_columns(rows, bias, rel_floor, rel_per_m, scale, marker_sigma):
    """Columns 6 and 8 of the kernel rows from the measured range in column 6 (module doc)."""
    for k in range(rows.shape[0]):
        rho_c = rows[k, 6] / (1.0 + bias)
        rel = math.hypot(rel_floor, rel_per_m * rho_c)
        rows[k, 6] = rho_c
        rows[k, 8] = math.hypot(scale * rho_c * rel, marker_sigma)
