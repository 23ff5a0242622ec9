# Simulator config (runtime.sim.config.SimConfig).  Every field is optional; the values shown
# are the defaults unless marked.  Load with `robot-sim create --config FILE`, or
# `robot-run --sim-config FILE`; a run config may hold this under a `sim:` key.
tick_s: 0.005                 # physics base tick, s
robot_radius_m: 0.17          # the Create's disk
max_speed_m_s: 0.5
wheel_base_m: 0.258
start_heading_sigma_deg: 1.5  # the robot is put down by hand
wheels:
  radius_scale_sigma: 0.03    # per run: ground mm per encoder mm = 1 + N(0, 0.03)
  radius_diff_sigma: 0.004    # per run: left/right radius mismatch
  wheel_base_sigma: 0.03      # per run: effective wheel base (the Create's angle packet)
  slip_sigma: 0.01            # wandering slip, fraction of travel ...
  slip_corr_m: 0.5            # ... correlated over this distance
  accel_limit: 1.5            # m/s^2 per wheel
  wall_spin_fraction: 1.0     # encoders keep counting when pushing on a wall
bumper:
  center_deg: 12.0            # contacts this close to straight ahead press both switches
  extent_deg: 90.0            # no switch for contacts behind this (no rear bumper)
create:
  angle_keep_remainder: false # Create 1: the angle's fraction is lost on every request
  distance_keep_remainder: true
  battery_initial_mah: 2500.0
gyro:
  rate_hz: 100
  boot_delay_s: 1.5           # the Nano's bootloader after the port is opened (DTR reset)
  scale_sigma: 0.02
  bias_sigma_dps: 1.5
  bias_walk_dps_per_sqrt_s: 0.002
  noise_dps: 0.38             # ITG-3200 datasheet
  temp_rise_c: 8.0            # die warm-up after power-on ...
  temp_tau_s: 400.0
  temp_coeff_dps_per_c: 0.015 # ... and what it does to the bias
faults:                       # NOT defaults below: an example of fault injection
  create:
    garbage_prob: 0.01        # per tick with output: insert 1..8 random bytes
    drop_prob: 0.0005         # per byte
    bad_checksum_prob: 0.01   # per stream frame
    disconnect_at_s: 30.0     # unplug the USB-serial cable at t = 30 s ...
    reconnect_after_s: 2.0    # ... and plug it back 2 s later (same symlink path)
  gyro:
    corrupt_line_prob: 0.01
events:
  - {t: 60.0, wheel_drop: [left]}   # lift the left wheel (Safe mode stops, goes Passive)
  - {t: 61.0, wheel_drop: []}       # and put it down again
