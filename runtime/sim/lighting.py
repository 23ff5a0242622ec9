"""Lighting of the simulated building: zones of light and dark, window glare, auto-exposure.

Thesis §5.1: "some areas being artificially lit and others being lit naturally by windows. This
can lead to stark contrasts in lighting" (fig. 5.1c), and §3.3.5: too dark or too bright images
make RCTag fail (fig. 3.17a–b).  We model:

* a *light field* over the floor plan: value noise on a 2 m lattice, bilinearly upsampled to a
  0.25 m grid.  Most of it is ordinary office light (gain 0.7–1.3); a share of lattice points are
  *dark stretches* (gain 0.2–0.35) and a share are *window-lit* (gain 1.3–1.7, where the renderer
  may put windows in the walls).  It depends only on the site seed, so the same spot of the same
  site is always lit the same way, whatever the run's seed.
* *glare*: saturated window pixels scatter light into the lens; a veil is added over the columns
  near them (a wide horizontal box filter of the per-column window count).
* *auto-exposure*: webcams meter the mean brightness, so a window in view darkens everything
  else.  ``auto_exposure`` returns the gain that brings the mean to ``target``.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

LIGHT_CELL = 0.25  # m per light-grid cell
LATTICE = 2.0  # m between value-noise lattice points
WINDOW_GAIN = 1.3  # windows only appear where the light field is at least this bright


@dataclass(frozen=True)
class LightingConfig:
    dark_fraction: float = 0.15
    window_fraction: float = 0.15
    normal_range: tuple[float, float] = (0.7, 1.3)
    dark_range: tuple[float, float] = (0.2, 0.35)
    window_range: tuple[float, float] = (1.3, 1.7)
    glare_strength: float = 0.6  # veil radiance per window pixel fraction of a column, ×255
    target_mean: float = 105.0  # auto-exposure target (grey levels)
    exposure_limits: tuple[float, float] = (0.35, 3.0)
    uniform: bool = False  # True: gain 1 everywhere (calibration, clean tests)


def light_field(
    width_m: float, height_m: float, origin: tuple[float, float], seed: int, cfg: LightingConfig
) -> tuple[np.ndarray, tuple[float, float], float]:
    """(rows, cols) float32 gain grid with row 0 at the bottom, its origin and cell size."""
    nx = int(np.ceil(width_m / LIGHT_CELL)) + 2
    ny = int(np.ceil(height_m / LIGHT_CELL)) + 2
    if cfg.uniform:
        return np.ones((ny, nx), np.float32), origin, LIGHT_CELL
    lx = int(np.ceil(width_m / LATTICE)) + 2
    ly = int(np.ceil(height_m / LATTICE)) + 2
    rng = np.random.default_rng([seed, 11])
    kind = rng.random((ly, lx))
    lat = rng.uniform(*cfg.normal_range, (ly, lx))
    dark = kind < cfg.dark_fraction
    win = kind > 1.0 - cfg.window_fraction
    lat[dark] = rng.uniform(*cfg.dark_range, int(dark.sum()))
    lat[win] = rng.uniform(*cfg.window_range, int(win.sum()))
    # Bilinear upsampling: lattice point k sits at origin + k * LATTICE.
    up = cv2.resize(
        lat.astype(np.float32),
        (int(lx * LATTICE / LIGHT_CELL), int(ly * LATTICE / LIGHT_CELL)),
        interpolation=cv2.INTER_LINEAR,
    )
    return np.ascontiguousarray(up[:ny, :nx]), origin, LIGHT_CELL


def glare_veil(win_count: np.ndarray, height: int, strength: float) -> np.ndarray:
    """Per-column veil radiance from the per-column count of window pixels."""
    w = win_count.shape[0]
    frac = win_count.astype(np.float32) / float(height)
    k = max(3, w // 4) | 1
    veil = cv2.blur(frac.reshape(1, -1), (k, 1), borderType=cv2.BORDER_REPLICATE).ravel()
    return (strength * 255.0 * veil).astype(np.float32)


def auto_exposure(radiance: np.ndarray, cfg: LightingConfig) -> float:
    """Gain that brings the (subsampled) mean radiance to the target, within the limits."""
    return exposure_from_mean(float(np.mean(radiance[::8, ::8])), cfg)


def exposure_from_mean(m: float, cfg: LightingConfig) -> float:
    lo, hi = cfg.exposure_limits
    if m <= 1e-3:
        return hi
    return float(np.clip(cfg.target_mean / m, lo, hi))
