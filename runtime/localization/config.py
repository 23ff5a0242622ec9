"""Filter configuration: a small pydantic model, the named configs, and YAML/dict loading.

A config is a flat mapping. A dict or YAML file may start from a named base and override fields::

    base: thesis            # any name in NAMED_CONFIGS
    resampler: stratified
    resample_when: ess
    ess_threshold: 0.5

Every field, its meaning and the choice made where the thesis is open is documented on
:class:`FilterConfig`. Bad values raise :class:`plumbing.errors.InputError` naming the field.
"""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

from placement.occupancy import read_yaml
from placement.validation import validate
from plumbing.errors import InputError
from runtime.localization.estimate import ModeSearch

MAX_PARTICLES = 2_000_000


class FilterConfig(BaseModel):
    """All knobs of the localization filters (defaults = the thesis filter, §3.1).

    Motion noise law (our choice; the thesis only asks that σ grow with the motion, §3.1.1).
    Each predict(d_lin, d_ang) is an in-place turn then a straight move (eq. 3.3) with
    independent zero-mean Gaussian errors whose *variances grow linearly* with the motion size:

    * turn error         ψ ~ N(0, ang_var_per_rad·|d_ang| + ang_var_per_m·0)          [rad²]
    * along-track error  φ ~ N(0, lin_var_per_m·|d_lin|)                              [m²]
    * heading drift while driving straight: a random walk in heading with variance
      drift_var_per_m per metre; its exact Gaussian discretization over one move of length
      d gives a heading change ~N(0, k d) *and* the correlated lateral offset it causes
      (Var k d³/3, Cov k d²/2).

    Variances linear in the motion make the law partition-invariant: one predict over 2 m
    gives the same first and second moments (to first order in the noise) as ten predicts
    over 0.2 m, so the runtime may call predict at any granularity.

    Defaults roughly reproduce the thesis robot (Create distance + ITG-3200 gyro yaw): with
    no markers, ~0.1 m along-track and ~0.28 m cross-track 1σ after 8 m of straight travel,
    i.e. ~0.3 m RMS, matching Table E.1 (errors ≈ 0.05–0.4 m at waypoint 3, ≈ 8 m).
    ``angle_source='create'`` (the Create's own angle, "quite inaccurate", §5.2) multiplies the
    turn and drift variances by ``create_angle_var_scale``.
    """

    # allow_inf_nan=False: NaN passes every ge/le bound (comparisons with NaN are false).
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)

    kind: Literal["particle", "histogram", "oracle"] = "particle"
    n_particles: int = Field(5000, ge=1, le=MAX_PARTICLES, strict=True)  # `true` is not 1

    # --- start (§3.1.1: Gaussian around the start pose; uniform for global localization) ---
    start: Literal["gaussian", "uniform"] = "gaussian"
    start_sigma: tuple[float, float, float] = (0.1, 0.1, 0.05)  # σ of x, y (m), θ (rad)

    # --- motion model, eq. 3.3 ----------------------------------------------------------
    motion_order: Literal["turn-move", "move-turn"] = "turn-move"
    lin_var_per_m: float = Field(1.25e-3, ge=0.0)  # m² per m driven
    ang_var_per_rad: float = Field(2.5e-4, ge=0.0)  # rad² per rad turned
    drift_var_per_m: float = Field(4.6e-4, ge=0.0)  # rad² of heading per m driven
    create_angle_var_scale: float = Field(10.0, ge=1.0)

    # --- models, by name from the registry (models/registry.py; entry points) -------------
    # observation_model: the marker model ("sector" = the thesis's, §3.1.2-3.1.3; "bearing",
    # "range-bearing": the tag's geometry); observation_params: its own typed config.
    observation_model: str = Field("sector", min_length=1, max_length=64)
    observation_params: dict = Field(default_factory=dict)
    motion_model: str = Field("odometry", min_length=1, max_length=64)

    # --- observation model, §3.1.2 (values of the thesis table; they need not sum to 1) ---
    p_z1_v1: float = Field(0.85, ge=0.0, le=1.0)
    p_z1_v0: float = Field(0.15, ge=0.0, le=1.0)
    p_z0_v1: float = Field(0.15, ge=0.0, le=1.0)
    p_z0_v0: float = Field(0.85, ge=0.0, le=1.0)
    use_markers: bool = True

    # --- visibility model, §3.1.3 / App. A ---------------------------------------------
    visibility: Literal["uniform", "binary", "gradient"] = "uniform"
    gradient_beta_rmin: float = Field(10.0, gt=0.0, le=1e4)  # 1/m
    gradient_beta_rmax: float = Field(5.0, gt=0.0, le=1e4)  # 1/m
    gradient_beta_theta: float = Field(20.0, gt=0.0, le=1e4)  # 1/rad
    gradient_normalize: bool = True  # A.6 as written (divide by ν_r ν_θ); False: peak ≈ 1
    line_of_sight: bool = True

    # --- which undetected markers count as z=0 (§5.2 blind spots) -------------------------
    undetected_rule: Literal["fov", "always", "never"] = "fov"
    # with "fov": an undetected marker that cannot be seen is neutral (models/sector.py)
    undetected_relative: bool = True

    # --- bump model ------------------------------------------------------------------------
    use_bump: bool = True
    robot_radius: float = Field(0.17, gt=0.0, le=5.0)  # bumper radius of the Create, m
    bumper_angle_deg: float = Field(35.0, ge=0.0, le=90.0)  # bumper points at ±35° of heading
    bump_sigma: float = Field(0.08, gt=0.0, le=10.0)  # m, spread of the wall distance
    bump_floor: float = Field(0.01, ge=0.0, le=1.0)  # outlier floor of the bump likelihood

    # --- map prior (not in the thesis: default 1.0 = off) -----------------------------------
    occupied_weight: float = Field(1.0, ge=0.0, le=1.0)  # weight factor in non-free cells

    # --- resampling, §3.1.4 -----------------------------------------------------------------
    resampler: Literal["low-variance", "multinomial", "stratified", "residual"] = "low-variance"
    resample_when: Literal["always", "ess"] = "always"
    ess_threshold: float = Field(0.5, gt=0.0, le=1.0)  # fraction of N

    # --- KLD-adaptive particle count (Fox 2003) ---------------------------------------------
    kld: bool = False
    kld_epsilon: float = Field(0.05, gt=0.0, lt=1.0)
    kld_delta: float = Field(0.01, gt=0.0, lt=1.0)  # z_{1-δ} quantile
    kld_bin_xy: float = Field(0.25, gt=0.0)  # m
    kld_bin_theta_deg: float = Field(10.0, gt=0.0, le=360.0)
    kld_n_min: int = Field(300, ge=1)
    kld_n_max: int = Field(20000, ge=1, le=MAX_PARTICLES)

    # --- augmented MCL recovery (Thrun et al. 2005, Table 8.3) ------------------------------
    # Our robot updates about once a metre (thesis §5.4), not at laser rates, so the averages
    # must react within a few updates: α_slow = 0.05, α_fast = 0.5 here, 0.3 in the
    # ``amcl-recovery`` config (Thrun's examples use 0.001 / 0.1 at tens of updates a second).
    # Each resampled particle is replaced by a uniform free-space pose with probability
    # min(max_fraction, max(0, 1 − (w_fast/w_slow) / recovery_ratio)); the averages are of the
    # log of the model's fit (models/base.py: about 1 while tracking), so the factor 0.18 that
    # the sector model costs each detection outside its ±α sector on most snapshots does not
    # read as a drop.  (The defaults stay as they were, so a recording's full config dump still
    # names the same filter; the named config carries the values chosen on seeds 150-152 and
    # the synthetic patrol of tests/runtime/test_localization_global.py, docs/localization.md.)
    recovery: bool = False
    recovery_alpha_slow: float = Field(0.05, gt=0.0, lt=1.0)
    recovery_alpha_fast: float = Field(0.5, gt=0.0, le=1.0)
    recovery_max_fraction: float = Field(0.25, ge=0.0, le=1.0)
    # inject only when w_fast/w_slow falls below this (1.0 = Thrun's rule, no dead band)
    recovery_ratio: float = Field(0.5, gt=0.0, le=1.0)
    recovery_reset: bool = False  # ROS amcl zeroes w_slow, w_fast after injecting; Thrun doesn't

    # --- the published estimate (estimate.py) ---------------------------------------------
    # "mode": the dominant mode's mean (default; the thesis does not say how it reads a pose off
    # the cloud, and the weighted mean of a split cloud lies between its modes, often in a
    # wall: docs/localization.md); "mean": the whole cloud's weighted mean
    estimate: Literal["mean", "mode"] = "mode"
    mode_radius_m: float = Field(0.5, gt=0.0, le=10.0)
    # how the mode is found (estimate.dominant_mode): "converged" (default), the mean shift
    # run to its fixed point, Anderson-accelerated; "capped", stopped after 50 steps, as before
    # 2026-12-25 (on the thesis filter's wide clouds the cap left ~4 % of the estimates >1 cm
    # off the mode, and cost ~3x as much; while the default filter sees markers its searches
    # end before the two differ, so those runs are the same with both; long without a marker
    # its cloud grows wide, and its runs change too)
    mode_search: ModeSearch = "converged"
    lost_mode_weight: float = Field(0.6, ge=0.0, le=1.0)  # "lost": the mode holds less
    lost_spread_m: float = Field(1.0, gt=0.0, le=100.0)  # "lost": the mode is wider (RMS, m)

    # --- all weights zero -------------------------------------------------------------------
    on_zero_weights: Literal["keep", "reinit"] = "keep"  # keep the prior, or uniform restart

    # --- histogram filter (exact grid reference) --------------------------------------------
    hist_n_theta: int = Field(36, ge=4, le=720)
    hist_max_states: int = Field(3_000_000, ge=1, le=20_000_000)  # ~100 bytes a state
    hist_quadrature: int = Field(5, ge=1, le=15)  # Gauss–Hermite nodes per noise dimension
    # the state grid (histogram.py): cell size (None: the map's; else a multiple of it), which
    # cells carry states ("all"; "free": those with some free map cell), an optional band
    # around the route (only cells within hist_band_m of the polyline site.waypoints), and
    # the probability under which a state is zeroed and skipped (1e-30: no denormals)
    hist_cell_m: float | None = Field(None, gt=0.0, le=5.0)
    hist_states: Literal["all", "free"] = "all"
    hist_band_m: float | None = Field(None, gt=0.0, le=1000.0)
    hist_prune: float = Field(1e-30, ge=0.0, le=1e-12)  # < 1 / hist_max_states: never all
    # geometric models (observation_params with marker_sigma_m / camera_yaw_sigma_deg): add
    # the spread of a pose uniform in its cell and heading bin to those noises
    hist_cell_noise: bool = True

    @model_validator(mode="after")
    def _check(self):
        if self.kld and self.kld_n_min > self.kld_n_max:
            raise ValueError("kld_n_min must not exceed kld_n_max")
        if self.p_z1_v1 < self.p_z1_v0:
            raise ValueError("p_z1_v1 < p_z1_v0: a detection would be evidence of invisibility")
        if any(not (s >= 0.0 and s < 1e3) for s in self.start_sigma):
            raise ValueError("start_sigma must be three non-negative numbers")
        return self


# The filter robot-run uses unless told otherwise: the best by the accuracy benchmark
# (python -m runtime.localization.accuracy; docs/localization.md).  --filter thesis reproduces
# the thesis.
DEFAULT_FILTER = "range-bearing"

_THESIS: dict = {}
NAMED_CONFIGS: dict[str, dict] = {
    # the thesis filter: uniform visibility 1/ν, low-variance resampling every update
    "thesis": _THESIS,
    "binary": {"visibility": "binary"},
    "gradient": {"visibility": "gradient"},
    "kld": {"visibility": "binary", "kld": True},
    "amcl-recovery": {
        "visibility": "binary",
        "recovery": True,
        "recovery_alpha_fast": 0.3,
        "recovery_ratio": 0.25,
    },
    "dead-reckoning": {"use_markers": False, "use_bump": False},
    # the exact reference on a full site: states in free cells only (histogram.py)
    "histogram": {"kind": "histogram", "visibility": "binary", "hist_states": "free"},
    # the tag's geometry (models/bearing.py, models/range_bearing.py): what the cameras measure
    "range-bearing": {"observation_model": "range-bearing", "resample_when": "ess"},
    "bearing": {"observation_model": "bearing", "resample_when": "ess"},
    # the ceiling of the accuracy benchmark: the simulator's true pose (simulation only)
    "oracle": {"kind": "oracle"},
}


def _resolve(data: dict, source: str, depth: int = 0) -> dict:
    data = dict(data)
    base = data.pop("base", None)
    if base is None:
        return data
    if not isinstance(base, str) or base not in NAMED_CONFIGS:
        names = ", ".join(NAMED_CONFIGS)
        raise InputError(source, f"unknown base config {base!r} (known: {names})", "base")
    if depth > 0:
        raise InputError(source, "a named base cannot itself have a base", "base")
    merged = copy.deepcopy(NAMED_CONFIGS[base])
    merged.update(data)
    return merged


def load_filter_config(config: str | dict | Path | FilterConfig) -> FilterConfig:
    """A config by name (``'thesis'``), dict (optionally with ``base``) or YAML file path."""
    if isinstance(config, FilterConfig):
        return config
    if isinstance(config, str) and config in NAMED_CONFIGS:
        return FilterConfig.model_validate(NAMED_CONFIGS[config])
    if isinstance(config, str | Path):
        path = Path(config)
        if not path.is_file():
            names = ", ".join(NAMED_CONFIGS)
            raise InputError(config, f"not a named filter config ({names}) nor a YAML file")
        data = read_yaml(path, "filter config")
        return validate(FilterConfig, _resolve(data, str(path)), path)
    if isinstance(config, dict):
        return validate(FilterConfig, _resolve(config, "<filter config>"), "<filter config>")
    raise InputError("<filter config>", f"expected a name, dict or path, got {type(config)}")
