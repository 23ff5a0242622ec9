"""The default error model drifts like the thesis's robot without markers (Table E.1)."""

import statistics

from runtime.sim.config import SimConfig
from runtime.sim.drift import measure_drift


def test_dead_reckoning_drift_resembles_table_e1():
    r = measure_drift(seeds=range(3))
    med = r["median_error_m"]
    assert r["waypoints"] == 14
    assert 40 < r["travelled_m"][-1] < 50  # the ECS route is ~45 m
    assert 0.15 <= med[2] <= 0.6  # thesis: 0.26-0.54 m at waypoint 3
    assert med[13] >= 3 * med[2]  # it keeps growing ...
    assert max(r["max_error_m"][13], med[13]) > 2.0  # ... past 2 m by waypoint 14 (thesis 2.72)


def test_perfect_sensors_do_not_drift():
    cfg = SimConfig()
    cfg.start_heading_sigma_deg = 0.0
    w, g = cfg.wheels, cfg.gyro
    w.radius_scale_sigma = w.radius_diff_sigma = w.wheel_base_sigma = w.slip_sigma = 0.0
    g.scale_sigma = g.bias_walk_dps_per_sqrt_s = g.noise_dps = g.temp_coeff_dps_per_c = 0.0
    g.bias_sigma_dps = 0.0  # (a noiseless quantised bias could not be calibrated away)
    from runtime.sim.default_world import default_site_and_placement
    from runtime.sim.drift import drift_run

    site, _, _ = default_site_and_placement()
    errs = drift_run(site, cfg, seed=0)["errors_m"]
    # what is left is quantisation (14.375 LSB per deg/s) and 10 ms heading updates
    assert statistics.median(errs) < 0.1 and max(errs) < 0.25
