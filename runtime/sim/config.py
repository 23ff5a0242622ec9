"""Configuration of the simulated robot: physics, error model, emulators and fault injection.

Everything random in the simulator is drawn from one ``numpy.random.Generator`` seeded by the
run's seed, so the same seed and the same config give the same world, byte for byte.

Error model (all "per run" quantities are drawn once when the robot is built)
---------------------------------------------------------------------------
Start (:class:`SimConfig`)
    * ``start_heading_sigma_deg`` / ``start_position_sigma_m`` -- the robot is put down by hand,
      so its true start pose differs from the site's nominal start (the runtime starts from the
      nominal one).
Wheels (:class:`WheelConfig`)
    * ``radius_scale_sigma`` -- common wheel-radius error: the ground distance per encoder mm is
      ``1 + e`` with ``e ~ N(0, sigma)`` for both wheels (carpet pile, tyre wear).  This is the
      distance-scale bias of dead reckoning.
    * ``radius_diff_sigma`` -- left/right radius mismatch (``+-d/2``): the robot curves when
      told to drive straight; the encoders don't see it, the gyro does.
    * ``wheel_base_sigma`` -- effective wheel-base error (tyre scrub on carpet): the Create's
      encoder-derived angle is off by this fraction.
    * ``slip_sigma`` / ``slip_corr_m`` -- slip: each wheel's ground/encoder ratio gets an extra
      term that wanders (Ornstein-Uhlenbeck over distance) with standard deviation
      ``slip_sigma`` and correlation length ``slip_corr_m``.
Gyro (:class:`GyroConfig`) -- ITG-3200 figures from its datasheet where it gives one
    * ``scale_sigma`` -- per-run sensitivity error (datasheet: +-6 % untrimmed; 2 % default,
      which is what a room-temperature calibration leaves).
    * ``bias_sigma_dps`` -- per-run zero-rate offset (datasheet: +-40 deg/s; the driver must
      estimate it while the robot stands still).
    * ``bias_walk_dps_per_sqrt_s`` -- random-walk drift of the bias after start-up.
    * ``noise_dps`` -- white noise per sample (datasheet: 0.38 deg/s rms).
    * temperature: the die warms from ``temp_start_c`` by ``temp_rise_c`` with time constant
      ``temp_tau_s``; the bias moves by ``temp_coeff_dps_per_c`` per degree, so a bias
      estimated at start-up goes stale (thermal drift, the main slow error of a cheap MEMS gyro).

The defaults make a Create-distance + gyro-heading dead reckoning drift roughly like Table E.1 of
the thesis (no markers): about 0.3 m after the first 3 waypoints (~7 m) and more than 2 m by
waypoint 14 (~45 m).  ``robot-sim drift`` / :func:`runtime.sim.drift.measure_drift` measures it.
"""

from __future__ import annotations

from pathlib import Path
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

from runtime.protocols.create_oi import WHEEL_BASE_M

# NaN passes every ge/le bound (all comparisons are false), so it is refused outright.
_STRICT = ConfigDict(extra="forbid", allow_inf_nan=False)


class WheelConfig(BaseModel):
    model_config = _STRICT
    radius_scale_sigma: float = Field(0.03, ge=0.0, le=0.5)
    radius_diff_sigma: float = Field(0.004, ge=0.0, le=0.2)
    wheel_base_sigma: float = Field(0.03, ge=0.0, le=0.5)
    slip_sigma: float = Field(0.01, ge=0.0, le=0.5, description="fraction of travel")
    slip_corr_m: float = Field(0.5, gt=0.0, le=1000.0)
    accel_limit: float = Field(1.5, gt=0.0, le=100.0, description="m/s^2 per wheel")
    # When pushed against a wall the Create's wheels spin on carpet, so the encoders keep
    # counting: the fraction of the commanded wheel travel the encoders still see.
    wall_spin_fraction: float = Field(1.0, ge=0.0, le=1.0)


class BumperConfig(BaseModel):
    model_config = _STRICT
    # Contacts within +-center_deg of straight ahead press both switches.
    center_deg: float = Field(12.0, ge=0.0, le=90.0)
    # The bumper covers the front half: contacts further than this from ahead press nothing.
    extent_deg: float = Field(90.0, gt=0.0, le=180.0)
    # Bumper travel: the switch closes when the body is within this distance of the wall.
    contact_m: float = Field(0.004, gt=0.0, le=0.05)


class CreateConfig(BaseModel):
    model_config = _STRICT
    # Create 1 firmware: on a request the reported angle is truncated and the fraction is lost,
    # so frequent polling during a slow turn reports too little (often 0) -- the reason the
    # thesis added a gyro.  Distance keeps its remainder by default (configurable).
    angle_keep_remainder: bool = False
    distance_keep_remainder: bool = True
    battery_capacity_mah: float = Field(2700.0, gt=0.0, le=65535.0)
    battery_initial_mah: float = Field(2500.0, ge=0.0, le=65535.0)
    idle_current_ma: float = Field(180.0, ge=0.0, le=5000.0)
    drive_current_ma_per_m_s: float = Field(900.0, ge=0.0, le=20000.0)
    voltage_full_mv: float = Field(16800.0, gt=0.0, le=65535.0)
    voltage_empty_mv: float = Field(12000.0, gt=0.0, le=65535.0)
    battery_temp_c: float = Field(24.0, ge=-40.0, le=100.0)
    stream_period_s: float = Field(0.015, gt=0.0, le=1.0)

    @model_validator(mode="after")
    def _battery(self) -> CreateConfig:
        if self.battery_initial_mah > self.battery_capacity_mah:
            raise ValueError("battery_initial_mah is above battery_capacity_mah")
        if self.voltage_empty_mv >= self.voltage_full_mv:
            raise ValueError("voltage_empty_mv must be below voltage_full_mv")
        return self


class GyroConfig(BaseModel):
    model_config = _STRICT
    rate_hz: int = Field(100, ge=1, le=1000)
    boot_delay_s: float = Field(1.5, ge=0.0, le=10.0)
    scale_sigma: float = Field(0.02, ge=0.0, le=0.5)
    bias_sigma_dps: float = Field(1.5, ge=0.0, le=100.0)
    bias_walk_dps_per_sqrt_s: float = Field(0.002, ge=0.0, le=10.0)
    noise_dps: float = Field(0.38, ge=0.0, le=100.0)
    temp_start_c: float = Field(24.0, ge=-40.0, le=85.0)
    temp_rise_c: float = Field(8.0, ge=-50.0, le=50.0)
    temp_tau_s: float = Field(400.0, gt=0.0, le=1e6)
    temp_coeff_dps_per_c: float = Field(0.015, ge=-10.0, le=10.0)
    temp_noise_c: float = Field(0.05, ge=0.0, le=10.0)


class PortFaults(BaseModel):
    """Fault injection on one serial port (applied to the bytes the device sends)."""

    model_config = _STRICT
    garbage_prob: float = Field(0.0, ge=0.0, le=1.0, description="per write, insert garbage")
    garbage_max_bytes: int = Field(8, ge=1, le=256)
    drop_prob: float = Field(0.0, ge=0.0, le=1.0, description="per byte")
    bad_checksum_prob: float = Field(0.0, ge=0.0, le=1.0, description="per stream frame")
    corrupt_line_prob: float = Field(0.0, ge=0.0, le=1.0, description="per gyro line")
    disconnect_at_s: float | None = Field(None, ge=0.0)
    reconnect_after_s: float | None = Field(None, ge=0.0)


class FaultConfig(BaseModel):
    model_config = _STRICT
    create: PortFaults = PortFaults()
    gyro: PortFaults = PortFaults()


class WorldEvent(BaseModel):
    """A scripted change of the world at sim time ``t`` (e.g. lifting a wheel)."""

    model_config = _STRICT
    t: float = Field(ge=0.0)
    wheel_drop: list[Literal["left", "right", "caster"]] = Field(default_factory=list)


class SimConfig(BaseModel):
    model_config = _STRICT
    tick_s: float = Field(0.005, gt=0.0, le=0.1, description="base physics tick")
    robot_radius_m: float = Field(0.17, gt=0.0, le=2.0)
    max_speed_m_s: float = Field(0.5, gt=0.0, le=5.0)
    wheel_base_m: float = Field(WHEEL_BASE_M, gt=0.0, le=2.0)
    # Hand placement of the robot at the start pose (drawn once per run).
    start_heading_sigma_deg: float = Field(1.5, ge=0.0, le=180.0)
    start_position_sigma_m: float = Field(0.0, ge=0.0, le=10.0)
    wheels: WheelConfig = WheelConfig()
    bumper: BumperConfig = BumperConfig()
    create: CreateConfig = CreateConfig()
    gyro: GyroConfig = GyroConfig()
    faults: FaultConfig = FaultConfig()
    events: list[WorldEvent] = Field(default_factory=list, max_length=10_000)


def load_sim_config(path: str | Path | None) -> SimConfig:
    """A SimConfig from YAML (bounded read_yaml; errors name file and field); None -> defaults.

    The YAML may hold the config at the top level or under a ``sim:`` key (a run config).
    """
    if path is None:
        return SimConfig()
    from placement.occupancy import read_yaml
    from placement.validation import validate

    data = read_yaml(Path(path), "sim config")
    if "sim" in data:
        if not isinstance(data["sim"], dict):
            from plumbing.errors import InputError

            raise InputError(path, "must be a mapping of simulator settings", "sim")
        data = data["sim"]
    return validate(SimConfig, data, path)


__all__ = [
    "BumperConfig",
    "CreateConfig",
    "FaultConfig",
    "GyroConfig",
    "PortFaults",
    "SimConfig",
    "WheelConfig",
    "WorldEvent",
    "load_sim_config",
]
